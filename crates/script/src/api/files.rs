//! Functions that read files the script names: `urdf(path, #{ base, tip })`. A file
//! must lie inside the task script's folder (symlinks followed), as imports must,
//! and is recorded with them (outputs may not overwrite it; the FMU packs it).

use crate::values::{Res, err, keys};
use cotopp::robot::Robot;
use cotopp::robot::urdf::{self, UrdfChain};
use rhai::{Engine, Map};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Where a script's files may be (None: a script without a folder, which reads none).
#[derive(Clone)]
pub(crate) struct Files {
    pub base: Option<PathBuf>,
    /// Every file read (canonical), shared with the imports.
    pub seen: Arc<Mutex<Vec<PathBuf>>>,
}

impl Files {
    /// The real path of `rel` (relative to the script's folder), if it is inside it.
    fn confined(&self, rel: &str) -> Res<PathBuf> {
        let Some(base) = &self.base else {
            return err(format!("cannot read '{rel}': this script has no folder to read files from"));
        };
        let real =
            base.join(rel).canonicalize().map_err(|e| format!("cannot read '{rel}' (in {}): {e}", base.display()))?;
        if !real.starts_with(base) {
            return err(format!("'{rel}' is outside the task script's folder {}", base.display()));
        }
        if let Ok(mut s) = self.seen.lock() {
            s.push(real.clone());
        }
        Ok(real)
    }
}

/// Registers the functions that read files.
pub(crate) fn register(e: &mut Engine, files: Files) {
    e.register_fn("urdf", move |path: &str, m: Map| -> Res<Robot> {
        let get = keys(&m, &["base", "tip", "torque_limits"], "urdf")?;
        let name = |k: &str| -> Res<String> {
            match get(k) {
                Some(v) if v.is_string() => Ok(v.clone().into_string().unwrap_or_default()),
                Some(v) => err(format!("urdf: '{k}' must be a link name (a string), got {v}")),
                None => err(format!("urdf needs '{k}': the name of the chain's {k} link")),
            }
        };
        let torque_limits = match get("torque_limits") {
            None => true,
            Some(v) => v.as_bool().map_err(|_| "urdf: 'torque_limits' must be true or false".to_string())?,
        };
        let chain = UrdfChain { base: name("base")?, tip: name("tip")?, torque_limits };
        let real = files.confined(path)?;
        let text = crate::engine::read_text(&real).map_err(|e| e.to_string())?;
        urdf::from_str(&text, path, &chain).map_err(|e| e.to_string().into())
    });
}
