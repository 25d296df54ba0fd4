//! Task scripts in Rhai: robots, placement, object, grasps and path, defined without
//! recompiling. A script ends with the task it builds (`task(..)` configured).
//!
//! ```
//! let task = cotopp_script::load_str(
//!     r#"
//!     let t = task("lift");
//!     t.object = sphere(1.0, 0.15);
//!     t.add_arm(#{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, 0.0, 0.0]) });
//!     t.path = |s| #{ position: [0.3, 0.3, 0.22 + 0.05 * s] };
//!     t
//!     "#,
//!     "lift.rhai",
//!     None,
//! )?;
//! let p = cotopp::plan(&task, &cotopp::PlanOptions::default())?;
//! assert!(p.duration() > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod alloc;
pub(crate) mod api;
pub mod engine;
pub mod params;
mod path;
mod values;

use api::{PathSpec, TaskBuilder};
use cotopp::task::{ObjectPath, Task};
use path::ScriptPath;
use rhai::EvalAltResult;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A script that cannot be turned into a task, with where and why.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ScriptError {
    /// At a place in a script file.
    #[error("{file}:{line}:{col}: {msg}")]
    At {
        /// The script or imported file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What is wrong.
        msg: String,
    },
    /// About a file as a whole (unreadable, too large, no task at its end).
    #[error("{file}: {msg}")]
    File {
        /// The script or imported file.
        file: String,
        /// What is wrong.
        msg: String,
    },
}

/// A Rhai error's message without Rhai's own "(line …, position …)" suffix; a run
/// the engine's hooks stopped says why (`budget`).
pub(crate) fn describe(e: &EvalAltResult, budget: &engine::Budget) -> String {
    if let EvalAltResult::ErrorTerminated(..) = innermost(e)
        && let Some(why) = budget.reason()
    {
        return why;
    }
    describe_plain(e)
}

/// [`describe`] of an error no hook stopped (thrown by a registered function). The
/// engine's own limits are named with their size and the likely cause.
pub(crate) fn describe_plain(e: &EvalAltResult) -> String {
    use engine::limits;
    match innermost(e) {
        EvalAltResult::ErrorTooManyOperations(..) => {
            return format!(
                "the script ran more than {} million operations at once (an endless loop?)",
                limits::OPERATIONS / 1_000_000
            );
        }
        EvalAltResult::ErrorStackOverflow(..) => {
            return format!("calls nest deeper than {} levels (endless recursion?)", limits::CALL_LEVELS);
        }
        EvalAltResult::ErrorDataTooLarge(what, ..) => {
            // Rhai names the kind: "Size of array/BLOB", "Size of object map", "Length of string".
            let (kind, most, unit) = if what.contains("map") {
                ("a map", limits::MAP_SIZE, "entries")
            } else if what.contains("string") {
                ("a string", limits::STRING_SIZE, "characters")
            } else {
                ("an array", limits::ARRAY_SIZE, "elements")
            };
            return format!("{kind} grows past the script's limit of {most} {unit}");
        }
        EvalAltResult::ErrorTooManyModules(..) => return format!("more than {} modules imported", limits::MODULES),
        // A registered function's error or a script's `throw`: its message as given.
        EvalAltResult::ErrorRuntime(value, _) if !value.is_unit() => return value.to_string(),
        _ => {}
    }
    // Rhai's own errors: the message without the " (position)" its Display appends
    // (the caller reports the position as file:line:col).
    let inner = innermost(e);
    let text = inner.to_string();
    let pos = inner.position();
    match text.strip_suffix(&format!(" ({pos})")) {
        Some(message) if !pos.is_none() => message.to_string(),
        _ => text,
    }
}

/// [`describe`] with the script position it happened at, for errors reported away
/// from the script's own load (a path function failing while the plan samples it).
pub(crate) fn describe_at(e: &EvalAltResult, budget: &engine::Budget) -> String {
    let msg = describe(e, budget);
    // Where the failing call is: inside the function if Rhai knows, else the call site.
    let at = [innermost(e).position(), e.position()].into_iter().find(|p| p.line().is_some());
    match at {
        Some(p) => format!("{msg} (line {}, column {})", p.line().unwrap_or(0), p.position().unwrap_or(0)),
        None => msg,
    }
}

/// The error inside Rhai's wrappers for errors in functions and modules.
pub(crate) fn innermost(e: &EvalAltResult) -> &EvalAltResult {
    match e {
        EvalAltResult::ErrorInFunctionCall(_, _, inner, _) | EvalAltResult::ErrorInModule(_, inner, _) => {
            innermost(inner)
        }
        other => other,
    }
}

/// The innermost position of `e` inside `file`: through calls of functions defined
/// there (their source is the file), not into imported modules (reported at the call).
fn own_position(e: &EvalAltResult, file: &str) -> rhai::Position {
    match e {
        EvalAltResult::ErrorInFunctionCall(_, source, inner, pos) if source.is_empty() || source == file => {
            let deeper = own_position(inner, file);
            if deeper.is_none() { *pos } else { deeper }
        }
        other => other.position(),
    }
}

fn located(file: &str, e: &EvalAltResult, budget: &engine::Budget) -> ScriptError {
    // The innermost position inside this file is where the user must look.
    let pos = own_position(e, file);
    match (pos.line(), pos.position()) {
        (Some(line), col) => {
            ScriptError::At { file: file.into(), line, col: col.unwrap_or(0), msg: describe(e, budget) }
        }
        _ => ScriptError::File { file: file.into(), msg: describe(e, budget) },
    }
}

/// How a script is loaded: where its `print` goes, the parameters it is given.
#[derive(Clone)]
pub struct LoadOptions {
    /// Where the script's `print` and `debug` output goes (capped per plan).
    pub print: engine::PrintSink,
    /// Values for the script's `param(..)` calls, by name; each must be read.
    pub params: params::Params,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self { print: engine::stderr_sink(), params: params::Params::new() }
    }
}

/// A loaded task and the files it was read from (the script first, then every
/// imported file, canonical): outputs must not overwrite them.
pub struct Loaded {
    /// The task the script built.
    pub task: Task,
    /// The script and every file it imported, canonical.
    pub sources: Vec<PathBuf>,
    /// The parameters the script read while it built the task, in order of first read.
    pub params: Vec<params::Param>,
}

/// Loads a task from a script file; imports resolve inside its folder.
pub fn load(path: &Path) -> Result<Task, ScriptError> {
    load_with(path, &LoadOptions::default()).map(|l| l.task)
}

/// [`load`] with options, returning the files read too.
pub fn load_with(path: &Path, opt: &LoadOptions) -> Result<Loaded, ScriptError> {
    let file = path.display().to_string();
    let src = engine::read_script(path)?;
    let dir: PathBuf = path.parent().map(Path::to_path_buf).unwrap_or_else(|| ".".into());
    let dir = if dir.as_os_str().is_empty() { PathBuf::from(".") } else { dir };
    let mut loaded = load_str_with(&src, &file, Some(&dir), opt)?;
    loaded.sources.insert(0, path.canonicalize().unwrap_or_else(|_| path.to_path_buf()));
    Ok(loaded)
}

/// Loads a task from script text. `file` names it in errors; `base_dir` is where
/// `import` may look (None: imports refused).
pub fn load_str(src: &str, file: &str, base_dir: Option<&Path>) -> Result<Task, ScriptError> {
    load_str_with(src, file, base_dir, &LoadOptions::default()).map(|l| l.task)
}

/// [`load_str`] with options, returning the parameters read too (and, as sources,
/// the files it imported).
pub fn load_str_with(src: &str, file: &str, base_dir: Option<&Path>, opt: &LoadOptions) -> Result<Loaded, ScriptError> {
    let src = engine::strip_bom(src.to_string());
    engine::check_text(&src).map_err(|msg| ScriptError::File { file: file.into(), msg })?;
    let seen = Arc::new(std::sync::Mutex::new(Vec::new()));
    let params = Arc::new(params::State { given: opt.params.clone(), ..Default::default() });
    let task = guarded(file, || load_inner(&src, file, base_dir, opt, seen.clone(), params.clone()))?;
    let sources = seen.lock().map(|s| s.clone()).unwrap_or_default();
    let params = params.read.lock().map(|r| r.clone()).unwrap_or_default();
    Ok(Loaded { task, sources, params })
}

/// Nothing a script does may take the host down: a panic in a registered function
/// becomes an error too.
fn guarded(file: &str, f: impl FnOnce() -> Result<Task, ScriptError>) -> Result<Task, ScriptError> {
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    run.unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Err(ScriptError::File { file: file.into(), msg: format!("internal error while running the script: {msg}") })
    })
}

fn load_inner(
    src: &str,
    file: &str,
    base_dir: Option<&Path>,
    opt: &LoadOptions,
    seen: Arc<std::sync::Mutex<Vec<PathBuf>>>,
    params: Arc<params::State>,
) -> Result<Task, ScriptError> {
    let budget = Arc::new(engine::Budget::default());
    let engine = engine::sandboxed(base_dir, budget.clone(), opt.print.clone(), seen, params.clone());
    let mut ast = engine.compile(src).map_err(|e| {
        let pos = e.position();
        ScriptError::At {
            file: file.into(),
            line: pos.line().unwrap_or(0),
            col: pos.position().unwrap_or(0),
            msg: e.0.to_string(),
        }
    })?;
    ast.set_source(file);
    budget.begin_run();
    let out: rhai::Dynamic = engine.eval_ast(&ast).map_err(|e| located(file, &e, &budget))?;
    let ty = values::kind(&out);
    let Some(b) = out.try_cast::<TaskBuilder>() else {
        return Err(ScriptError::File {
            file: file.into(),
            msg: format!("the script must end with the task it builds (e.g. `let t = task(\"name\"); …; t`), not {ty}"),
        });
    };
    let bad = |msg: String| ScriptError::File { file: file.into(), msg };
    if let Some(msg) = params.unread() {
        return Err(bad(msg));
    }
    let object = b
        .object
        .ok_or_else(|| bad("the task has no object: set `t.object = sphere(mass, diameter)` or similar".into()))?;
    if b.arms.is_empty() {
        return Err(bad(
            "the task has no arms: add them with `t.add_arm(#{ robot: .., base: .., seed: .., grasp: .. })`".into(),
        ));
    }
    let (path, default_end): (Arc<dyn ObjectPath>, f64) = match b.path {
        None => {
            return Err(bad(
                "the task has no path: set `t.path = |s| #{ position: [..], rotation: .. }` or a native path".into(),
            ));
        }
        Some(PathSpec::Native(n)) => {
            let l = n.length();
            (Arc::new(*n), l)
        }
        Some(PathSpec::Script(f)) => {
            let range = (b.s_start.unwrap_or(0.0), b.s_end.unwrap_or(1.0));
            (Arc::new(ScriptPath::new(Arc::new(engine), Arc::new(ast), f, budget, range)), 1.0)
        }
    };
    let task = Task {
        name: if b.name.is_empty() { file.into() } else { b.name },
        arms: b.arms,
        object,
        path,
        s_start: b.s_start.unwrap_or(0.0),
        s_end: b.s_end.unwrap_or(default_end),
        sd_start: b.sd_start,
        sd_end: b.sd_end,
        friction: b.friction,
        gravity: b.gravity.unwrap_or(cotopp::math::Vec3::new(0.0, 0.0, -9.81)),
        object_limits: b.object_limits,
    };
    task.validate().map_err(|e| bad(e.to_string()))?;
    Ok(task)
}
