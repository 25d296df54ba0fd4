//! Named script parameters: `let m = param("mass", 1.0);` reads the value the caller
//! set (CLI `--set mass=2`, Python `params={"mass": 2.0}`, a sweep, an FMU parameter)
//! or else the default, whose type is the parameter's type. One script then serves a
//! whole design study. A value set that the script never reads is an error, not a
//! silent no-op: a misspelt name would otherwise sweep nothing.

use crate::values::{Res, err};
use rhai::{Dynamic, Engine};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::{Arc, Mutex};

/// A parameter's value; the default's variant is the parameter's type.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A real number (finite).
    Number(f64),
    /// An integer.
    Integer(i64),
    /// true or false.
    Bool(bool),
    /// Text.
    Text(String),
}

impl Value {
    /// The type's name, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Number(_) => "a number",
            Value::Integer(_) => "an integer",
            Value::Bool(_) => "true or false",
            Value::Text(_) => "text",
        }
    }

    /// The number, for numeric parameters (integers included).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Number(x) => Some(x),
            Value::Integer(i) => Some(i as f64),
            _ => None,
        }
    }

    /// `self` given for a parameter whose default is `default`: the same type, or an
    /// integer for a number, or an integral number for an integer.
    pub fn coerce(&self, default: &Value) -> Result<Value, String> {
        let bad = || format!("must be {} like its default {default}, got {self}", default.kind());
        Ok(match (default, self) {
            (Value::Number(_), Value::Number(x)) if x.is_finite() => Value::Number(*x),
            (Value::Number(_), Value::Number(x)) => return Err(format!("must be a finite number, got {x}")),
            (Value::Number(_), Value::Integer(i)) => Value::Number(*i as f64),
            (Value::Integer(_), Value::Integer(i)) => Value::Integer(*i),
            (Value::Integer(_), Value::Number(x)) if x.fract() == 0.0 && x.abs() < 9.0e15 => Value::Integer(*x as i64),
            (Value::Bool(_), Value::Bool(b)) => Value::Bool(*b),
            (Value::Text(_), Value::Text(t)) => Value::Text(t.clone()),
            // Text from a command line: read as the default's type.
            (_, Value::Text(t)) => Value::parse_as(t, default)?,
            _ => return Err(bad()),
        })
    }

    /// Text (a command line's `name=value`) read as the type of `default`.
    pub fn parse_as(text: &str, default: &Value) -> Result<Value, String> {
        let t = text.trim();
        let bad = || format!("must be {} like its default {default}, got '{text}'", default.kind());
        match default {
            Value::Number(_) => match t.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(Value::Number(x)),
                _ => Err(bad()),
            },
            Value::Integer(_) => t.parse::<i64>().map(Value::Integer).map_err(|_| bad()),
            Value::Bool(_) => match t {
                "true" => Ok(Value::Bool(true)),
                "false" => Ok(Value::Bool(false)),
                _ => Err(bad()),
            },
            Value::Text(_) => Ok(Value::Text(text.to_string())),
        }
    }

    fn from_dynamic(d: &Dynamic) -> Option<Value> {
        if let Ok(x) = d.as_float() {
            return x.is_finite().then_some(Value::Number(x));
        }
        if let Ok(i) = d.as_int() {
            return Some(Value::Integer(i));
        }
        if let Ok(b) = d.as_bool() {
            return Some(Value::Bool(b));
        }
        d.clone().into_string().ok().map(Value::Text)
    }

    fn to_dynamic(&self) -> Dynamic {
        match self {
            Value::Number(x) => Dynamic::from_float(*x),
            Value::Integer(i) => Dynamic::from_int(*i),
            Value::Bool(b) => Dynamic::from_bool(*b),
            Value::Text(t) => Dynamic::from(t.clone()),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            // Debug keeps a number's decimal point (1.0, not 1): the type shows.
            Value::Number(x) => write!(f, "{x:?}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Text(t) => write!(f, "{t:?}"),
        }
    }
}

/// Parameter values a caller sets, by name.
pub type Params = BTreeMap<String, Value>;

/// A parameter the script read: its default and the value it got.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Its name.
    pub name: String,
    /// The script's default (its type is the parameter's).
    pub default: Value,
    /// What the script got: the value set, coerced to the default's type, or the default.
    pub value: Value,
}

/// Whether `name` may name a parameter: what an FMU variable, a CSV column and a
/// command line's `name=value` can all carry unquoted.
pub fn valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && name.len() <= 64
}

/// What the script's `param(..)` calls share: the values set and those read.
#[derive(Default)]
pub(crate) struct State {
    pub given: Params,
    pub read: Mutex<Vec<Param>>,
}

impl State {
    /// The values set that no `param(..)` call read, if any, as an error message.
    pub fn unread(&self) -> Option<String> {
        let read = self.read.lock().map(|r| r.clone()).unwrap_or_default();
        let unread: Vec<&str> =
            self.given.keys().filter(|k| !read.iter().any(|p| &p.name == *k)).map(String::as_str).collect();
        if unread.is_empty() {
            return None;
        }
        let known: Vec<String> = read.iter().map(|p| p.name.clone()).collect();
        let known = if known.is_empty() { "none".to_string() } else { known.join(", ") };
        Some(format!(
            "parameter{} {} set but the script does not read {} with param(..) (it reads: {known})",
            if unread.len() > 1 { "s" } else { "" },
            unread.iter().map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", "),
            if unread.len() > 1 { "them" } else { "it" },
        ))
    }
}

/// Registers `param(name, default)`.
pub(crate) fn register(e: &mut Engine, state: Arc<State>) {
    e.register_fn("param", move |name: &str, default: Dynamic| -> Res<Dynamic> {
        if !valid_name(name) {
            return err(format!(
                "param: '{name}' is not a parameter name (a letter or _, then letters, digits or _; at most 64)"
            ));
        }
        let Some(default) = Value::from_dynamic(&default) else {
            return err(format!(
                "param '{name}': the default must be a finite number, an integer, true/false or text, got {default}"
            ));
        };
        let mut read = state.read.lock().map_err(|_| "param: state poisoned".to_string())?;
        if let Some(p) = read.iter().find(|p| p.name == name) {
            if p.default != default {
                return err(format!(
                    "param '{name}' is read with two defaults, {} and {default}: give it one",
                    p.default
                ));
            }
            return Ok(p.value.to_dynamic());
        }
        let value = match state.given.get(name) {
            Some(v) => v.coerce(&default).map_err(|e| format!("parameter '{name}' {e}"))?,
            None => default.clone(),
        };
        read.push(Param { name: name.to_string(), default, value: value.clone() });
        Ok(value.to_dynamic())
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_take_the_type_of_their_default() {
        let n = Value::Number(1.0);
        assert_eq!(Value::Integer(2).coerce(&n), Ok(Value::Number(2.0)));
        assert_eq!(Value::Text(" 2.5".into()).coerce(&n), Ok(Value::Number(2.5)));
        assert!(Value::Text("2,5".into()).coerce(&n).unwrap_err().contains("a number like its default 1.0"));
        assert!(Value::Number(f64::NAN).coerce(&n).is_err());
        assert!(Value::Text("inf".into()).coerce(&n).is_err());
        let i = Value::Integer(3);
        assert_eq!(Value::Number(4.0).coerce(&i), Ok(Value::Integer(4)));
        assert!(Value::Number(4.5).coerce(&i).is_err());
        assert_eq!(Value::Text("true".into()).coerce(&Value::Bool(false)), Ok(Value::Bool(true)));
        assert!(Value::Text("yes".into()).coerce(&Value::Bool(false)).is_err());
        assert!(Value::Number(1.0).coerce(&Value::Text("a".into())).is_err());
    }

    #[test]
    fn names_are_identifiers() {
        for ok in ["mass", "_x", "base_y2"] {
            assert!(valid_name(ok), "{ok}");
        }
        for bad in ["", "2x", "a-b", "a.b", "a b", "é", &"x".repeat(65)] {
            assert!(!valid_name(bad), "{bad}");
        }
    }
}
