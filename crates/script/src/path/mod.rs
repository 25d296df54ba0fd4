//! A path defined by a script function of s, evaluated on jets so that dP/ds and
//! d²P/ds² are exact: compiled to native code where it is a pure expression of s
//! (`compile.rs`, `native.rs`), else the script runs once per grid point.

mod compile;
mod native;

use crate::values::as_jet;
use cotopp::task::jet::{Jet, JetRot};
use cotopp::task::segments::point_from_jets;
use cotopp::task::{ObjectPath, PathPoint};
use rhai::{AST, Dynamic, Engine, FnPtr};
use std::sync::Arc;

pub(crate) struct ScriptPath {
    engine: Arc<Engine>,
    ast: Arc<AST>,
    f: FnPtr,
    /// The task's allowance of operations, memory and output (the engine's hooks spend it).
    budget: Arc<crate::engine::Budget>,
    /// The function as native code, when it compiles and gives the script's own bits.
    compiled: Option<native::Program>,
}

/// Where a compiled path is checked against the script, as fractions of the s range:
/// both ends and inner points no simple path treats specially.
const PROBES: [f64; 5] = [0.0, 1.0, 0.5, 0.211_324_865_405_187_1, 0.788_675_134_594_812_9];

impl ScriptPath {
    /// The path of closure `f`; compiled if it can be, and if the compiled form agrees
    /// with the script to the bit at `PROBES` of `s_range` (it computes with the same
    /// functions, so it agrees everywhere; a disagreement is a bug this keeps out).
    pub(crate) fn new(
        engine: Arc<Engine>,
        ast: Arc<AST>,
        f: FnPtr,
        budget: Arc<crate::engine::Budget>,
        s_range: (f64, f64),
    ) -> Self {
        let mut path = ScriptPath { engine, ast, f, budget, compiled: None };
        let program = compile::compile(&path.ast, &path.f);
        path.compiled = program.filter(|p| {
            PROBES.iter().all(|&u| {
                let s = s_range.0 + u * (s_range.1 - s_range.0);
                match (p.point(s), path.run(s)) {
                    (Some(a), Ok(b)) => same_bits(&a, &b),
                    _ => false,
                }
            })
        });
        path
    }

    /// Whether the path runs as native code.
    #[cfg(test)]
    pub(crate) fn is_compiled(&self) -> bool {
        self.compiled.is_some()
    }

    /// One run of the script's function.
    fn run(&self, s: f64) -> Result<PathPoint, String> {
        self.budget.begin_run();
        let out: Dynamic =
            self.f.call(&self.engine, &self.ast, (Jet::var(s),)).map_err(|e| super::describe_at(&e, &self.budget))?;
        to_point(out)
    }
}

/// Two path points equal to the last bit (NaN payloads included).
fn same_bits(a: &PathPoint, b: &PathPoint) -> bool {
    let bits = |p: &PathPoint| -> Vec<u64> {
        [p.pos, p.dpos, p.ddpos, p.omega, p.domega]
            .iter()
            .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
            .chain(p.rot.iter().map(|x| x.to_bits()))
            .collect()
    };
    bits(a) == bits(b)
}

/// Converts what a path function returns: `#{ position: [x, y, z], rotation: R }`
/// (rotation optional) or just `[x, y, z]`.
pub(crate) fn to_point(v: Dynamic) -> Result<PathPoint, String> {
    let (pos, rot) = if let Some(map) = v.clone().try_cast::<rhai::Map>() {
        for k in map.keys() {
            if k != "position" && k != "rotation" {
                return Err(format!(
                    "unknown key '{k}' in the path's result (expected 'position' and optional 'rotation')"
                ));
            }
        }
        (map.get("position").cloned().ok_or("the path's result has no 'position'")?, map.get("rotation").cloned())
    } else {
        (v, None)
    };
    let arr = pos.try_cast::<rhai::Array>().ok_or("the path's position must be an array [x, y, z]")?;
    if arr.len() != 3 {
        return Err(format!("the path's position must have 3 components, got {}", arr.len()));
    }
    let mut p = [Jet::default(); 3];
    for (k, e) in arr.iter().enumerate() {
        p[k] = as_jet(e)
            .ok_or_else(|| format!("position component {} is {}, not a number", k + 1, crate::values::kind(e)))?;
    }
    let r = match rot {
        None => JetRot::constant(&cotopp::math::Mat3::identity()),
        Some(r) => {
            if let Some(j) = r.clone().try_cast::<JetRot>() {
                j
            } else if let Some(c) = r.clone().try_cast::<crate::values::Rotation>() {
                JetRot::constant(&c.0)
            } else {
                return Err(format!("the path's rotation is {}, not a rotation", crate::values::kind(&r)));
            }
        }
    };
    Ok(point_from_jets(&p, &r))
}

impl ObjectPath for ScriptPath {
    fn begin_plan(&self) {
        self.budget.begin_plan();
    }

    /// One script run per point (the trait's `eval_many` calls this for each): a
    /// loop over a batch inside one run was dearer under callgrind (331 M against
    /// 291 M instructions for all of `scripts/paper1989.rhai` at N = 4000).
    fn eval(&self, s: f64) -> Result<PathPoint, String> {
        match self.compiled.as_ref().and_then(|p| p.point(s)) {
            Some(point) => Ok(point),
            None => self.run(s),
        }
    }
}

#[cfg(test)]
mod tests;
