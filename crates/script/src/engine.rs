//! The one sandboxed Rhai engine factory. Scripts get the language, its standard
//! library and cotopp's API; no file or network access except `import` of scripts
//! and `urdf(..)` of robot descriptions from the task script's own folder; hard
//! limits so no script can crash, hang or flood its host: operations (per run and
//! per plan), memory, printed output, the size of every file it reads, import cycles.

use super::ScriptError;
use rhai::module_resolvers::FileModuleResolver;
use rhai::packages::Package;
use rhai::{Dynamic, Engine, EvalAltResult, Module, Position, Shared};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicIsize, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

type SharedModule = Shared<Module>;

/// Limits every script runs under.
pub mod limits {
    /// Operations per run (the script, or one path point): about 0.1–0.3 s.
    pub const OPERATIONS: u64 = 5_000_000;
    /// Operations of everything a task's script does for one plan: loading it and
    /// every path evaluation, grid checks and refinement included (≈ 2–5 s).
    pub const PLAN_OPERATIONS: u64 = 50_000_000;
    /// Memory one script run may hold beyond what it started with \[bytes] (enforced
    /// where the host counts allocations: the CLI, the FMU and the Python extension).
    pub const MEMORY: usize = 1 << 30;
    /// What a script may print for one plan \[bytes]; the rest is dropped.
    pub const PRINT_BYTES: usize = 64 * 1024;
    /// Largest script or imported file \[bytes], and most lines and columns (Rhai
    /// counts positions in 16 bits).
    pub const FILE_BYTES: u64 = 4 << 20;
    /// Most lines (and columns) of a script: Rhai counts positions in 16 bits.
    pub const FILE_LINES: usize = 65_535;
    /// Deepest nesting of function calls.
    pub const CALL_LEVELS: usize = 48;
    /// Deepest nesting of expressions at the top level…
    pub const EXPR_DEPTH: usize = 64;
    /// …and inside functions.
    pub const FN_EXPR_DEPTH: usize = 48;
    /// Longest string \[characters].
    pub const STRING_SIZE: usize = 100_000;
    /// Largest array \[elements].
    pub const ARRAY_SIZE: usize = 100_000;
    /// Largest map \[entries].
    pub const MAP_SIZE: usize = 10_000;
    /// Most modules a task may import.
    pub const MODULES: usize = 32;
}

/// Bytes live on this thread, as counted by [`crate::alloc::Counting`] (0 where the
/// host does not count).
fn live_bytes() -> isize {
    crate::alloc::thread_live_bytes()
}

/// What a task's scripts may still spend: shared by the engine's hooks and the
/// script path; [`Budget::begin_plan`] starts a plan's allowance afresh.
#[derive(Debug, Default)]
pub struct Budget {
    operations: AtomicU64,
    printed: AtomicUsize,
    truncated: AtomicBool,
    /// Live bytes of the thread when the current run began.
    memory_start: AtomicIsize,
    /// Why the last run was stopped, for its error message.
    stopped: Mutex<Option<String>>,
}

impl Budget {
    /// A new plan: every allowance full again.
    pub fn begin_plan(&self) {
        self.operations.store(0, Ordering::Relaxed);
        self.printed.store(0, Ordering::Relaxed);
        self.truncated.store(false, Ordering::Relaxed);
    }

    /// A new script run on this thread: its memory is counted from here.
    pub fn begin_run(&self) {
        self.memory_start.store(live_bytes(), Ordering::Relaxed);
    }

    /// Why the engine stopped the last run (for [`EvalAltResult::ErrorTerminated`]).
    pub fn reason(&self) -> Option<String> {
        self.stopped.lock().ok().and_then(|g| g.clone())
    }

    fn stop(&self, why: String) -> Option<Dynamic> {
        if let Ok(mut g) = self.stopped.lock() {
            *g = Some(why.clone());
        }
        Some(Dynamic::from(why))
    }

    /// The engine's progress hook: called at every operation.
    fn progress(&self) -> Option<Dynamic> {
        let ops = self.operations.fetch_add(1, Ordering::Relaxed) + 1;
        if ops > limits::PLAN_OPERATIONS {
            return self.stop(format!(
                "the task's scripts used up their budget of {} million operations for one plan (path evaluations included); make the path function cheaper",
                limits::PLAN_OPERATIONS / 1_000_000
            ));
        }
        // Memory: every 64 operations is enough (one operation allocates at most one
        // container's worth, bounded by the size limits).
        if ops.is_multiple_of(64) {
            let used = live_bytes() - self.memory_start.load(Ordering::Relaxed);
            if used > limits::MEMORY as isize {
                return self
                    .stop(format!("the script holds more than its memory budget of {} MiB", limits::MEMORY >> 20));
            }
        }
        None
    }

    /// Whether `n` more printed bytes fit; the first refusal says so once.
    fn print(&self, n: usize, sink: &dyn Fn(&str)) -> bool {
        let before = self.printed.fetch_add(n, Ordering::Relaxed);
        if before + n <= limits::PRINT_BYTES {
            return true;
        }
        if !self.truncated.swap(true, Ordering::Relaxed) {
            sink(&format!("… further output dropped (a script may print {} KiB per plan)", limits::PRINT_BYTES >> 10));
        }
        false
    }
}

/// Where a script's `print` and `debug` output goes (the CLI: stderr, tagged; the
/// FMU: the master's logger).
pub type PrintSink = Arc<dyn Fn(&str) + Send + Sync>;

/// The default sink: stderr, tagged, never into the host's stdout.
pub fn stderr_sink() -> PrintSink {
    Arc::new(|s| eprintln!("[script] {s}"))
}

/// Reads a script (or an imported file): a regular file of at most
/// [`limits::FILE_BYTES`] and [`limits::FILE_LINES`] lines of at most as many
/// characters, UTF-8 (a leading byte-order mark dropped).
pub fn read_script(path: &Path) -> Result<String, ScriptError> {
    let text = read_text(path)?;
    check_text(&text).map_err(|msg| ScriptError::File { file: path.display().to_string(), msg })?;
    Ok(text)
}

/// Reads a text file a task uses (a script, a URDF): a regular file of at most
/// [`limits::FILE_BYTES`], UTF-8, a leading byte-order mark dropped.
pub fn read_text(path: &Path) -> Result<String, ScriptError> {
    let file = path.display().to_string();
    let bad = |msg: String| ScriptError::File { file: file.clone(), msg };
    let meta = std::fs::metadata(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(bad(
            "cannot read: not a regular file (a script or robot description must be a file, not a folder, device or pipe)".into()
        ));
    }
    if meta.len() > limits::FILE_BYTES {
        return Err(bad(format!(
            "cannot read: {} bytes is larger than a script or robot description may be ({} MiB)",
            meta.len(),
            limits::FILE_BYTES >> 20
        )));
    }
    use std::io::Read;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(limits::FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| bad(format!("cannot read: {e}")))?;
    if bytes.len() as u64 > limits::FILE_BYTES {
        return Err(bad(format!(
            "cannot read: larger than a script or robot description may be ({} MiB)",
            limits::FILE_BYTES >> 20
        )));
    }
    let text = String::from_utf8(bytes)
        .map_err(|e| bad(format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))?;
    Ok(strip_bom(text))
}

/// The text without a leading UTF-8 byte-order mark.
pub fn strip_bom(text: String) -> String {
    match text.strip_prefix('\u{feff}') {
        Some(t) => t.to_string(),
        None => text,
    }
}

/// Refuses text whose positions Rhai could not report (it counts them in 16 bits).
pub fn check_text(text: &str) -> Result<(), String> {
    let mut lines = 0;
    for (n, line) in text.lines().enumerate() {
        lines = n + 1;
        if line.chars().count() > limits::FILE_LINES {
            return Err(format!("line {} is longer than {} characters", n + 1, limits::FILE_LINES));
        }
    }
    if lines > limits::FILE_LINES {
        return Err(format!("{lines} lines is more than a script may have ({})", limits::FILE_LINES));
    }
    Ok(())
}

/// Resolves `import "x"` only to `.rhai` files inside `base` (after symlinks), read
/// by [`read_script`]; refuses a cycle; evaluates each file once.
struct Confined {
    paths: FileModuleResolver,
    base: PathBuf,
    /// Files being imported right now (outermost first), to catch a cycle before it
    /// recurses into the native stack.
    open: Mutex<Vec<PathBuf>>,
    done: Mutex<HashMap<PathBuf, SharedModule>>,
    /// Every file imported (canonical), for callers that must not overwrite them.
    seen: Arc<Mutex<Vec<PathBuf>>>,
}

impl Confined {
    fn err(msg: String, pos: Position) -> Box<EvalAltResult> {
        Box::new(EvalAltResult::ErrorRuntime(msg.into(), pos))
    }
}

impl rhai::ModuleResolver for Confined {
    fn resolve(
        &self,
        engine: &Engine,
        source: Option<&str>,
        path: &str,
        pos: Position,
    ) -> Result<SharedModule, Box<EvalAltResult>> {
        let file = self.paths.get_file_path(path, source.map(Path::new));
        let real = match file.canonicalize() {
            Ok(real) if real.starts_with(&self.base) => real,
            Ok(_) => {
                return Err(Self::err(
                    format!("import '{path}' is outside the task script's folder {}", self.base.display()),
                    pos,
                ));
            }
            Err(_) => return Err(Box::new(EvalAltResult::ErrorModuleNotFound(path.into(), pos))),
        };
        if let Some(m) = self.done.lock().ok().and_then(|d| d.get(&real).cloned()) {
            return Ok(m);
        }
        let name = |p: &Path| p.strip_prefix(&self.base).unwrap_or(p).display().to_string();
        {
            let mut open = self.open.lock().map_err(|_| Self::err("import state poisoned".into(), pos))?;
            if let Some(k) = open.iter().position(|p| *p == real) {
                let chain: Vec<String> = open[k..].iter().chain([&real]).map(|p| name(p)).collect();
                return Err(Self::err(format!("import cycle: {}", chain.join(" → ")), pos));
            }
            open.push(real.clone());
        }
        let result = (|| -> Result<SharedModule, Box<EvalAltResult>> {
            let text = read_script(&real).map_err(|e| Self::err(e.to_string(), pos))?;
            let mut ast = engine.compile(&text).map_err(|e| {
                let p = e.position();
                Self::err(
                    format!("{}:{}:{}: {}", real.display(), p.line().unwrap_or(0), p.position().unwrap_or(0), e.0),
                    pos,
                )
            })?;
            ast.set_source(real.to_string_lossy().as_ref());
            let module: SharedModule = Module::eval_ast_as_new(rhai::Scope::new(), &ast, engine)?.into();
            Ok(module)
        })();
        if let Ok(mut open) = self.open.lock() {
            open.pop();
        }
        let module = result?;
        if let Ok(mut d) = self.done.lock() {
            d.insert(real.clone(), module.clone());
        }
        if let Ok(mut s) = self.seen.lock() {
            s.push(real);
        }
        Ok(module)
    }
}

/// A sandboxed engine whose imports resolve inside `base_dir` (None: imports refused),
/// spending `budget`, printing into `sink`; `seen` collects the imported files and
/// the files the script reads (`urdf(..)`, confined alike); `param(..)` reads `params`.
pub(crate) fn sandboxed(
    base_dir: Option<&Path>,
    budget: Arc<Budget>,
    sink: PrintSink,
    seen: Arc<Mutex<Vec<PathBuf>>>,
    params: Arc<crate::params::State>,
) -> Engine {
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
    let b = budget.clone();
    engine.on_progress(move |_| b.progress());
    let (b, out) = (budget.clone(), sink.clone());
    engine.on_print(move |s| {
        if b.print(s.len() + 16, &*out) {
            out(s)
        }
    });
    let (b, out) = (budget, sink);
    engine.on_debug(move |s, src, pos| {
        let line = format!("debug {}{pos:?}: {s}", src.map(|v| format!("{v} ")).unwrap_or_default());
        if b.print(line.len(), &*out) {
            out(&line)
        }
    });
    let base = base_dir.and_then(|d| d.canonicalize().ok());
    let files = crate::api::Files { base: base.clone(), seen: seen.clone() };
    match base {
        Some(base) => {
            let paths = FileModuleResolver::new_with_path(base.clone());
            engine.set_module_resolver(Confined { paths, base, open: Mutex::default(), done: Mutex::default(), seen });
        }
        None => {
            engine.set_module_resolver(rhai::module_resolvers::DummyModuleResolver::new());
        }
    }
    crate::api::register(&mut engine, files);
    crate::params::register(&mut engine, params);
    engine
}
