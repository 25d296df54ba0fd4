//! The one sandboxed Rhai engine factory. Scripts get the language, its standard
//! library and cotopp's API; no file or network access except `import` of scripts
//! from the task script's own folder; hard limits so runaway scripts stop quickly.

use rhai::module_resolvers::FileModuleResolver;
use rhai::packages::Package;
use rhai::{Engine, EvalAltResult, Position, Shared, Module};

type SharedModule = Shared<Module>;
use std::path::{Path, PathBuf};

/// Limits every script runs under (per top-level run and per path evaluation).
pub mod limits {
    /// Operations per run: about 0.1–0.3 s of work at most.
    pub const OPERATIONS: u64 = 5_000_000;
    pub const CALL_LEVELS: usize = 48;
    pub const EXPR_DEPTH: usize = 64;
    pub const FN_EXPR_DEPTH: usize = 48;
    pub const STRING_SIZE: usize = 100_000;
    pub const ARRAY_SIZE: usize = 100_000;
    pub const MAP_SIZE: usize = 10_000;
    pub const MODULES: usize = 32;
}

/// Resolves `import "x"` only to `.rhai` files inside `base` (after symlinks).
struct Confined {
    inner: FileModuleResolver,
    base: PathBuf,
}

impl rhai::ModuleResolver for Confined {
    fn resolve(&self, engine: &Engine, source: Option<&str>, path: &str, pos: Position) -> Result<SharedModule, Box<EvalAltResult>> {
        let file = self.inner.get_file_path(path, source.map(Path::new));
        match file.canonicalize() {
            Ok(real) if real.starts_with(&self.base) => self.inner.resolve(engine, source, path, pos),
            Ok(_) => Err(Box::new(EvalAltResult::ErrorRuntime(
                format!("import '{path}' is outside the task script's folder {}", self.base.display()).into(),
                pos,
            ))),
            Err(_) => Err(Box::new(EvalAltResult::ErrorModuleNotFound(path.into(), pos))),
        }
    }
}

/// A sandboxed engine whose imports resolve inside `base_dir` (None: imports refused).
pub fn sandboxed(base_dir: Option<&Path>) -> Engine {
    let mut engine = Engine::new_raw();
    engine.register_global_module(rhai::packages::StandardPackage::new().as_shared_module());
    engine
        .set_max_operations(limits::OPERATIONS)
        .set_max_call_levels(limits::CALL_LEVELS)
        .set_max_expr_depths(limits::EXPR_DEPTH, limits::FN_EXPR_DEPTH)
        .set_max_string_size(limits::STRING_SIZE)
        .set_max_array_size(limits::ARRAY_SIZE)
        .set_max_map_size(limits::MAP_SIZE)
        .set_max_modules(limits::MODULES)
        .set_strict_variables(true);
    engine.disable_symbol("eval");
    // Fold constant sub-expressions (PI() / 3.0, …) once at compile time: path
    // functions run at every grid point.
    engine.set_optimization_level(rhai::OptimizationLevel::Full);
    // A script's output goes to stderr, tagged, never into the host's stdout.
    engine.on_print(|s| eprintln!("[script] {s}"));
    engine.on_debug(|s, src, pos| eprintln!("[script debug] {}{pos:?}: {s}", src.map(|v| format!("{v} ")).unwrap_or_default()));
    match base_dir.and_then(|d| d.canonicalize().ok()) {
        Some(base) => {
            let inner = FileModuleResolver::new_with_path(base.clone());
            engine.set_module_resolver(Confined { inner, base });
        }
        None => {
            engine.set_module_resolver(rhai::module_resolvers::DummyModuleResolver::new());
        }
    }
    super::api::register(&mut engine);
    engine
}
