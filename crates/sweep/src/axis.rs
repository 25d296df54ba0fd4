//! What a sweep varies: one axis per parameter, from `NAME=FROM:TO:STEP` (numbers,
//! both ends included), `NAME=A,B,…` (values read as the parameter's type when the
//! script reads it) or `NAME=VALUE`; the points are every combination.

use crate::{MAX_POINTS, SweepError};
use cotopp_script::params::{Params, Value, valid_name};
use std::str::FromStr;

/// One parameter's values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The parameter.
    pub name: String,
    /// Its values, in order.
    pub values: Vec<Value>,
}

/// Most values one range may make (far above any sweep's cap).
const MAX_RANGE: f64 = MAX_POINTS as f64;

impl FromStr for Axis {
    type Err = SweepError;

    fn from_str(spec: &str) -> Result<Self, SweepError> {
        let bad = |msg: String| SweepError::Axis { spec: spec.to_string(), msg };
        let Some((name, rhs)) = spec.split_once('=') else {
            return Err(bad("expected NAME=FROM:TO:STEP, NAME=A,B,… or NAME=VALUE".into()));
        };
        let name = name.trim();
        if !valid_name(name) {
            return Err(bad(format!("'{name}' is not a parameter name (a letter or _, then letters, digits or _)")));
        }
        let values = if rhs.contains(':') {
            range(rhs).map_err(bad)?
        } else {
            let parts: Vec<&str> = rhs.split(',').map(str::trim).collect();
            if parts.iter().any(|p| p.is_empty()) {
                return Err(bad("an empty value".into()));
            }
            parts.into_iter().map(|p| Value::Text(p.to_string())).collect()
        };
        Ok(Axis { name: name.to_string(), values })
    }
}

/// FROM:TO:STEP: FROM, FROM + STEP, … up to TO (included when a whole number of
/// steps reaches it, to 1e-9 of a step; each value computed, not accumulated).
fn range(rhs: &str) -> Result<Vec<Value>, String> {
    let parts: Vec<&str> = rhs.split(':').collect();
    let [from, to, step] = parts[..] else {
        return Err("a range is FROM:TO:STEP".into());
    };
    let num = |t: &str, what: &str| match t.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("{what} '{t}' is not a finite number")),
    };
    let (from, to, step) = (num(from, "FROM")?, num(to, "TO")?, num(step, "STEP")?);
    if !(step > 0.0) {
        return Err(format!("the step must be > 0, got {step}"));
    }
    if to < from {
        return Err(format!("the range runs backwards ({from} > {to}); give FROM ≤ TO"));
    }
    let steps = ((to - from) / step + 1e-9).floor();
    if !(steps < MAX_RANGE) {
        let steps = if steps.is_finite() { cotopp::math::human(steps) } else { "unboundedly many".into() };
        return Err(format!("{steps} steps is more than a range may have ({MAX_POINTS})"));
    }
    let n = steps as usize + 1;
    Ok((0..n)
        .map(|k| {
            let x = from + k as f64 * step;
            // The last value lands on TO exactly when it is meant to.
            Value::Number(if (x - to).abs() <= 1e-9 * step { to } else { x })
        })
        .collect())
}

/// Every combination of the axes' values (the last axis varies fastest), refused
/// past `cap` points (and always past [`MAX_POINTS`]).
pub fn points(axes: &[Axis], cap: usize) -> Result<Vec<Params>, SweepError> {
    for (k, a) in axes.iter().enumerate() {
        if axes[..k].iter().any(|b| b.name == a.name) {
            return Err(SweepError::Repeated(a.name.clone()));
        }
    }
    let count: u128 = axes.iter().map(|a| a.values.len() as u128).product();
    let cap = cap.min(MAX_POINTS);
    if count > cap as u128 {
        return Err(SweepError::TooLarge { count, cap });
    }
    let mut out = vec![Params::new()];
    for a in axes {
        out = out
            .into_iter()
            .flat_map(|p| {
                a.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.insert(a.name.clone(), v.clone());
                    q
                })
            })
            .collect();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbers(spec: &str) -> Vec<f64> {
        spec.parse::<Axis>().unwrap().values.iter().map(|v| v.as_f64().unwrap()).collect()
    }

    #[test]
    fn ranges_include_both_ends_without_drift() {
        assert_eq!(numbers("m=1:2:0.5"), [1.0, 1.5, 2.0]);
        // 0.1 steps: computed, not accumulated, and TO itself at the end.
        let v = numbers("x=0:1:0.1");
        assert_eq!(v.len(), 11);
        assert_eq!(v[3], 3.0 * 0.1);
        assert_eq!(v[10], 1.0);
        assert_eq!(numbers("x=0:1:0.3"), [0.0, 0.3, 0.6, 0.8999999999999999]);
        assert_eq!(numbers("x=2:2:1"), [2.0]);
    }

    #[test]
    fn bad_axes_say_what_is_wrong() {
        for (spec, says) in [
            ("m", "expected NAME="),
            ("2m=1", "not a parameter name"),
            ("m=1:2:0", "step must be > 0"),
            ("m=1:2:-1", "step must be > 0"),
            ("m=2:1:0.5", "runs backwards"),
            ("m=1:2", "FROM:TO:STEP"),
            ("m=a:2:1", "FROM 'a'"),
            ("m=0:1e300:1e-300", "unboundedly many steps is more than a range may have"),
            ("m=0:1e12:1", "1e12 steps is more than a range may have (10000000)"),
            ("m=1,,2", "empty value"),
        ] {
            let e = spec.parse::<Axis>().unwrap_err().to_string();
            assert!(e.contains(says) && e.contains(spec), "{spec}: {e}");
        }
    }

    #[test]
    fn points_are_every_combination_last_axis_fastest() {
        let axes: Vec<Axis> = ["a=1:2:1", "b=x,y,z"].iter().map(|s| s.parse().unwrap()).collect();
        let p = points(&axes, 100).unwrap();
        assert_eq!(p.len(), 6);
        assert_eq!(p[1]["b"], Value::Text("y".into()));
        assert_eq!(p[3]["a"], Value::Number(2.0));
        assert_eq!(points(&axes, 5), Err(SweepError::TooLarge { count: 6, cap: 5 }));
        let twice: Vec<Axis> = ["a=1", "a=2"].iter().map(|s| s.parse().unwrap()).collect();
        assert_eq!(points(&twice, 100), Err(SweepError::Repeated("a".into())));
        assert_eq!(points(&[], 100).unwrap().len(), 1, "no axes: the script's defaults, once");
    }
}
