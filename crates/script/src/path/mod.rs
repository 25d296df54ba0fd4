//! A path defined by a script function of s, evaluated on jets so that dP/ds and
//! d²P/ds² are exact. The function is called once per grid point.

use crate::values::as_jet;
use cotopp::task::jet::{Jet, JetRot};
use cotopp::task::segments::point_from_jets;
use cotopp::task::{ObjectPath, PathPoint};
use rhai::{AST, Dynamic, Engine, FnPtr};
use std::sync::Arc;

pub(crate) struct ScriptPath {
    pub engine: Arc<Engine>,
    pub ast: Arc<AST>,
    pub f: FnPtr,
    /// The task's allowance of operations, memory and output (the engine's hooks spend it).
    pub budget: Arc<crate::engine::Budget>,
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
        p[k] = as_jet(e).ok_or_else(|| format!("position component {} is a {}, not a number", k + 1, e.type_name()))?;
    }
    let r = match rot {
        None => JetRot::constant(&cotopp::math::Mat3::identity()),
        Some(r) => {
            if let Some(j) = r.clone().try_cast::<JetRot>() {
                j
            } else if let Some(c) = r.clone().try_cast::<crate::values::Rotation>() {
                JetRot::constant(&c.0)
            } else {
                return Err(format!("the path's rotation is a {}, not a rotation", r.type_name()));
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
        self.budget.begin_run();
        let out: Dynamic =
            self.f.call(&self.engine, &self.ast, (Jet::var(s),)).map_err(|e| super::describe_at(&e, &self.budget))?;
        to_point(out)
    }
}
