//! Builds a self-contained `.fmu`: modelDescription.xml, the shared library, the
//! task script with its imports in `resources/`, and `documentation/index.html`.

use super::description::{MODEL_IDENTIFIER, model_description};
use crate::variables::{LAYOUT_FILE, Layout, ScriptParam};
use cotopp::plan::{PlanOptions, plan};
use cotopp_script::Loaded;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The reference task as a script, for FMUs built without one.
pub const REFERENCE_SCRIPT: &str = include_str!("../../../scripts/paper1989.rhai");
/// Its file name in the FMU's resources/.
pub const REFERENCE_NAME: &str = "paper1989.rhai";

/// Why an FMU could not be packaged.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// The task script does not load.
    #[error(transparent)]
    Script(#[from] cotopp_script::ScriptError),
    /// A file to package cannot be read.
    #[error("cannot read {0}: {1}")]
    Read(PathBuf, std::io::Error),
    /// The .fmu (or a resource) cannot be written.
    #[error("cannot write {0}: {1}")]
    Write(PathBuf, String),
    /// The FMU's shared library is not built.
    #[error("the FMU library {0} does not exist; build it with `cargo build --release --workspace` (or pass --lib)")]
    NoLibrary(PathBuf),
    /// The output would overwrite a file the FMU is made from.
    #[error("{0}")]
    Overwrite(String),
    /// No FMI platform folder for this build.
    #[error("packaging for this platform is not supported (only linux64)")]
    Platform,
}

/// What was packaged.
pub struct Packaged {
    /// The .fmu written.
    pub path: PathBuf,
    /// Its variables.
    pub layout: Layout,
    /// T of the task with its parameters' defaults and the default options, or why it
    /// does not plan so (the FMU is written either way: an instance may set other
    /// parameters).
    pub duration: Result<f64, String>,
}

/// The platform folder of the FMI 2.0 standard for this build.
fn platform() -> Result<&'static str, PackageError> {
    if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
        Ok("linux64")
    } else {
        Err(PackageError::Platform)
    }
}

/// Every `.rhai` and `.urdf` file below `dir` that the task could import or read, as
/// (relative path, absolute path): regular files whose real path (symlinks
/// followed) stays inside `dir`, as the import confinement requires. Anything else
/// — a symlink out of the folder, a device, a pipe — is not packaged.
fn scripts_below(dir: &Path) -> Result<Vec<(PathBuf, PathBuf)>, PackageError> {
    let base = dir.canonicalize().map_err(|e| PackageError::Read(dir.to_path_buf(), e))?;
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).map_err(|e| PackageError::Read(d.clone(), e))? {
            let p = e.map_err(|e| PackageError::Read(d.clone(), e))?.path();
            let Ok(real) = p.canonicalize() else { continue };
            if !real.starts_with(&base) {
                continue;
            }
            let Ok(meta) = std::fs::metadata(&real) else { continue };
            // Real folders only (a symlinked folder inside is reached by its own name).
            if meta.is_dir() && !p.symlink_metadata().is_ok_and(|m| m.file_type().is_symlink()) {
                stack.push(p);
            } else if meta.is_file() && p.extension().is_some_and(|x| x == "rhai" || x == "urdf") {
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), real));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// The layout (variables) an FMU of `loaded` has, with `default_task` as the script.
pub fn layout_for(loaded: &Loaded, default_task: &str) -> Layout {
    let task = &loaded.task;
    let arms: Vec<Vec<usize>> =
        task.arms.iter().map(|a| a.robot.active_joints().iter().map(|j| j + 1).collect()).collect();
    let params = script_params(&loaded.params);
    Layout {
        guid: Layout::guid_for(&arms, &params),
        task: default_task.into(),
        model_name: format!("cotopp: {}", task.name),
        arms,
        params,
    }
}

/// The FMU parameters of a script's parameters: numbers as Reals, integers that fit
/// fmi2Integer as Integers; true/false and text have no FMU variable.
fn script_params(params: &[cotopp_script::params::Param]) -> Vec<ScriptParam> {
    use cotopp_script::params::Value;
    params
        .iter()
        .filter_map(|p| match p.default {
            Value::Number(x) => Some(ScriptParam { name: p.name.clone(), default: x, integer: false }),
            Value::Integer(i) if i32::try_from(i).is_ok() => {
                Some(ScriptParam { name: p.name.clone(), default: i as f64, integer: true })
            }
            _ => None,
        })
        .collect()
}

/// The reference task's script, loaded.
fn reference() -> Result<Loaded, PackageError> {
    Ok(cotopp_script::load_str_with(REFERENCE_SCRIPT, REFERENCE_NAME, None, &Default::default())?)
}

/// What an FMU of the reference task carries in resources/ (the script and the
/// layout), written into `dir`: an unpacked FMU for importers that load the library
/// directly (tests, benches, fuzzing). Returns the layout.
pub fn write_reference_resources(dir: &Path) -> Result<Layout, PackageError> {
    let layout = layout_for(&reference()?, REFERENCE_NAME);
    std::fs::create_dir_all(dir).map_err(|e| PackageError::Write(dir.to_path_buf(), e.to_string()))?;
    for (name, text) in [(REFERENCE_NAME, REFERENCE_SCRIPT.to_string()), (LAYOUT_FILE, layout_json(&layout))] {
        std::fs::write(dir.join(name), text).map_err(|e| PackageError::Write(dir.join(name), e.to_string()))?;
    }
    Ok(layout)
}

/// The layout file's text.
fn layout_json(layout: &Layout) -> String {
    serde_json::to_string_pretty(layout).expect("serialisable")
}

/// Packages `script` (None: the reference task) with the shared library `lib` into `out`.
pub fn package(script: Option<&Path>, lib: &Path, out: &Path) -> Result<Packaged, PackageError> {
    let platform = platform()?;
    if !lib.is_file() {
        return Err(PackageError::NoLibrary(lib.to_path_buf()));
    }
    // Every file read must survive the write.
    let mut inputs = vec![("the FMU library", lib.to_path_buf())];
    // The task (to know its variables) and the files of resources/.
    let (loaded, default_task, resources): (Loaded, String, Vec<(PathBuf, Vec<u8>)>) = match script {
        None => (
            reference()?,
            REFERENCE_NAME.into(),
            vec![(PathBuf::from(REFERENCE_NAME), REFERENCE_SCRIPT.as_bytes().to_vec())],
        ),
        Some(path) => {
            let loaded = cotopp_script::load_with(path, &Default::default())?;
            inputs.push(("the task script", path.to_path_buf()));
            let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            let mut files = Vec::new();
            for (rel, abs) in scripts_below(dir)? {
                let urdf = rel.extension().is_some_and(|x| x == "urdf");
                let read = if urdf { cotopp_script::engine::read_text } else { cotopp_script::engine::read_script };
                files.push((rel, read(&abs)?.into_bytes()));
                inputs.push(("the packaged script", abs));
            }
            let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
            (loaded, name, files)
        }
    };
    let task = &loaded.task;
    cotopp::output::distinct(&[("the FMU", out.to_path_buf())], &inputs).map_err(PackageError::Overwrite)?;
    let layout = layout_for(&loaded, &default_task);
    let duration = plan(task, &PlanOptions::default()).map(|p| p.duration()).map_err(|e| e.to_string());
    let xml = model_description(&layout, duration.as_ref().ok().copied());
    let lib_bytes = std::fs::read(lib).map_err(|e| PackageError::Read(lib.to_path_buf(), e))?;

    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| PackageError::Write(parent.to_path_buf(), e.to_string()))?;
    }
    let werr = |e: &dyn std::fmt::Display| PackageError::Write(out.to_path_buf(), e.to_string());
    // Zipped in memory, then written whole: no half-written .fmu that looks valid.
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), PackageError> {
        zip.start_file(name, opts).map_err(|e| werr(&e))?;
        zip.write_all(bytes).map_err(|e| werr(&e))
    };
    add("modelDescription.xml", xml.as_bytes())?;
    add(&format!("binaries/{platform}/{MODEL_IDENTIFIER}.so"), &lib_bytes)?;
    for (rel, bytes) in &resources {
        add(&format!("resources/{}", rel.to_string_lossy().replace('\\', "/")), bytes)?;
    }
    add(&format!("resources/{LAYOUT_FILE}"), layout_json(&layout).as_bytes())?;
    add("documentation/index.html", documentation(&layout, duration.as_ref().ok().copied()).as_bytes())?;
    let bytes = zip.finish().map_err(|e| werr(&e))?.into_inner();
    cotopp::output::write_bytes(out, &bytes).map_err(|e| werr(&e.source))?;
    Ok(Packaged { path: out.to_path_buf(), layout, duration })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn documentation(layout: &Layout, duration: Option<f64>) -> String {
    let rows: String = layout
        .variables()
        .iter()
        .map(|v| {
            format!(
                "<tr><td><code>{}</code></td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                esc(&v.name),
                v.kind,
                v.causality,
                v.unit.unwrap_or(""),
                esc(&v.description)
            )
        })
        .collect();
    let t = duration
        .map(|d| format!("<p>Planned travel time with the default parameters and options: T = {d:.6} s.</p>"))
        .unwrap_or_default();
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{name}</title></head><body>\n<h1>{name}</h1>\n\
<p>A cotopp planner as an FMI 2.0 co-simulation FMU. It plans the time-optimal motion of the task script \
<code>{task}</code> (parameter <code>task</code>) when initialisation ends, then outputs the plan evaluated \
exactly at the end of every step, for any step size. Before <code>startTime</code> the outputs hold the start \
pose; after the motion, the final pose, and <code>done</code> is true.</p>\n{t}\n\
<table border=\"1\"><tr><th>name</th><th>type</th><th>causality</th><th>unit</th><th>description</th></tr>\n{rows}</table>\n</body></html>\n",
        name = esc(&layout.model_name),
        task = esc(&layout.task),
    )
}
