//! The script values every part of the Rhai layer shares, and the conversions from
//! script values with their errors. A leaf: it depends on nothing else here.

use cotopp::math::{Mat3, Vec3};
use cotopp::task::jet::Jet;
use rhai::{Array, Dynamic, EvalAltResult, Map};

/// What a registered function returns: a value, or a script error at the caller's line.
pub(crate) type Res<T> = Result<T, Box<EvalAltResult>>;

/// A script error with this message.
pub(crate) fn err<T>(msg: impl Into<String>) -> Res<T> {
    Err(msg.into().into())
}

/// A constant rotation matrix.
#[derive(Clone, Copy, Debug)]
pub struct Rotation(pub Mat3);

/// A number or jet from a script value.
pub(crate) fn as_jet(d: &Dynamic) -> Option<Jet> {
    if let Some(j) = d.clone().try_cast::<Jet>() {
        return Some(j);
    }
    d.as_float().ok().or_else(|| d.as_int().ok().map(|i| i as f64)).map(Jet::constant)
}

pub(crate) fn num(d: &Dynamic, what: &str) -> Res<f64> {
    d.as_float()
        .ok()
        .or_else(|| d.as_int().ok().map(|i| i as f64))
        .filter(|v| v.is_finite())
        .map_or_else(|| err(format!("{what} must be a finite number, got {}", describe_value(d))), Ok)
}

fn describe_value(d: &Dynamic) -> String {
    if d.is_float() || d.is_int() { d.to_string() } else { kind(d) }
}

/// What a value is, in the script's words and with its article: "an array", "a
/// Robot", "a number that depends on s" (not the Rust type behind it).
pub(crate) fn kind(d: &Dynamic) -> String {
    if d.is::<Jet>() {
        return "a number that depends on s (only a constant is taken here)".into();
    }
    if d.is::<cotopp::task::jet::JetRot>() {
        return "a rotation that depends on s (only a constant is taken here)".into();
    }
    let name = match d.type_name() {
        "f64" | "i64" => "number",
        "()" => "unit value ()",
        "rhai::FnPtr" | "Fn" => "function",
        other => other.rsplit("::").next().unwrap_or(other),
    };
    let vowel = name.starts_with(['a', 'e', 'i', 'o', 'u', 'A', 'E', 'I', 'O', 'U']);
    format!("{} {name}", if vowel { "an" } else { "a" })
}

pub(crate) fn numbers(d: &Dynamic, what: &str) -> Res<Vec<f64>> {
    let Some(arr) = d.clone().try_cast::<Array>() else {
        return err(format!("{what} must be an array of numbers, got {}", describe_value(d)));
    };
    arr.iter().enumerate().map(|(k, e)| num(e, &format!("{what}[{}]", k + 1))).collect()
}

pub(crate) fn vec3(d: &Dynamic, what: &str) -> Res<Vec3> {
    let v = numbers(d, what)?;
    if v.len() != 3 {
        return err(format!("{what} needs 3 numbers [x, y, z], got {}", v.len()));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// A 3×3 matrix from [[..],[..],[..]] or a diagonal from [a, b, c].
pub(crate) fn mat3(d: &Dynamic, what: &str) -> Res<Mat3> {
    let Some(arr) = d.clone().try_cast::<Array>() else {
        return err(format!("{what} must be [a, b, c] or [[..], [..], [..]]"));
    };
    if arr.len() == 3 && arr.iter().all(|e| e.is_array()) {
        let mut m = Mat3::zeros();
        for (r, row) in arr.iter().enumerate() {
            let v = numbers(row, &format!("{what} row {}", r + 1))?;
            if v.len() != 3 {
                return err(format!("{what} row {} needs 3 numbers", r + 1));
            }
            for c in 0..3 {
                m[(r, c)] = v[c];
            }
        }
        return Ok(m);
    }
    let v = vec3(d, what)?;
    Ok(Mat3::from_diagonal(&v))
}

pub(crate) fn check_rotation(m: Mat3, what: &str) -> Res<Rotation> {
    if !cotopp::math::is_rotation(&m) {
        return err(format!("{what} is not a finite rotation matrix (RᵀR ≠ I, det R ≤ 0, or NaN)"));
    }
    Ok(Rotation(m))
}

/// Takes the keys of a map, refusing any not in `allowed` (typos are errors).
pub(crate) fn keys<'a>(m: &'a Map, allowed: &[&str], what: &str) -> Res<impl Fn(&str) -> Option<&'a Dynamic>> {
    for k in m.keys() {
        if !allowed.contains(&k.as_str()) {
            return err(format!("unknown {what} key '{k}' (expected one of: {})", allowed.join(", ")));
        }
    }
    Ok(move |k: &str| m.get(k))
}
