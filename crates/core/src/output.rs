//! Output files are written whole or not at all: into a temporary file beside the
//! target, renamed over it only when complete and flushed to disk. An error, a full
//! disk, Ctrl-C or another cotopp writing the same name at the same moment leaves
//! either the old file or the new one, never a mix or a truncated one. Targets that
//! exist and are not regular files (`/dev/stdout`, a FIFO) are written in place.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// An output that could not be written, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: io::Error,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `path` through `fill` atomically (see the module doc).
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<(), WriteError> {
    let err = |source: io::Error| WriteError { path: path.to_path_buf(), source };
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(err(io::Error::new(io::ErrorKind::IsADirectory, "it is a folder")));
        }
        if !meta.is_file() {
            // A device or a pipe: nothing to replace, so write straight to it.
            let mut f = std::fs::OpenOptions::new().write(true).open(path).map_err(err)?;
            let mut w = io::BufWriter::new(&mut f);
            fill(&mut w).map_err(err)?;
            return w.flush().map_err(err);
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| err(io::Error::new(io::ErrorKind::InvalidInput, "not a file name")))?;
    let tmp = dir.join(format!(
        ".{}.{}-{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let f = std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut w = io::BufWriter::new(f);
        fill(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// [`write_atomic`] of bytes.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// The file `path` names, as one canonical path whether or not it exists yet (its
/// folder canonicalised), to tell whether two names are the same file.
pub fn identity(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (dir.canonicalize(), path.file_name()) {
        (Ok(d), Some(n)) => d.join(n),
        _ => path.to_path_buf(),
    }
}

/// Refuses an output that is one of the `inputs` or another output: (what, path)
/// pairs name them in the error ("--csv", "the task script").
pub fn distinct(outputs: &[(&str, PathBuf)], inputs: &[(&str, PathBuf)]) -> Result<(), String> {
    let ids: Vec<PathBuf> = outputs.iter().map(|(_, p)| identity(p)).collect();
    for (k, ((what, p), id)) in outputs.iter().zip(&ids).enumerate() {
        for ((other, q), oid) in outputs.iter().zip(&ids).take(k) {
            if id == oid {
                return Err(format!(
                    "{what} {} and {other} {} are the same file: each output needs its own",
                    p.display(),
                    q.display()
                ));
            }
        }
        for (input, q) in inputs {
            if *id == identity(q) {
                return Err(format!("{what} {} would overwrite {input} {}", p.display(), q.display()));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cotopp-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let d = dir("fail");
        let f = d.join("plan.csv");
        std::fs::write(&f, "old").unwrap();
        let e = write_atomic(&f, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("plan.csv") && e.to_string().contains("disk full"), "{e}");
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        write_bytes(&f, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "new");
    }

    #[test]
    fn concurrent_writers_leave_one_whole_file() {
        let d = dir("race");
        let f = d.join("same.csv");
        std::thread::scope(|s| {
            for k in 0..8u8 {
                let f = &f;
                s.spawn(move || {
                    for _ in 0..20 {
                        write_atomic(f, |w| {
                            for _ in 0..2000 {
                                w.write_all(&[b'a' + k; 64])?;
                            }
                            Ok(())
                        })
                        .unwrap();
                    }
                });
            }
        });
        let b = std::fs::read(&f).unwrap();
        assert_eq!(b.len(), 2000 * 64);
        assert!(b.iter().all(|&c| c == b[0]), "a mixed file");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "temporaries left");
    }

    #[test]
    fn devices_are_written_in_place_and_their_errors_name_them() {
        write_bytes(Path::new("/dev/null"), b"x").unwrap();
        if Path::new("/dev/full").exists() {
            let e = write_bytes(Path::new("/dev/full"), &[0; 100_000]).unwrap_err();
            assert!(e.to_string().starts_with("cannot write /dev/full:"), "{e}");
        }
        let e = write_bytes(&std::env::temp_dir(), b"x").unwrap_err();
        assert!(e.to_string().contains("it is a folder"), "{e}");
    }

    #[test]
    fn outputs_must_be_distinct_from_each_other_and_the_inputs() {
        let d = dir("same");
        let script = d.join("t.rhai");
        std::fs::write(&script, "").unwrap();
        let csv = d.join("f");
        let alias = d.join(".").join("f");
        let e = distinct(&[("--csv", csv.clone()), ("--json", alias)], &[]).unwrap_err();
        assert!(e.contains("are the same file"), "{e}");
        let e = distinct(&[("--csv", script.clone())], &[("the task script", script.clone())]).unwrap_err();
        assert!(e.contains("would overwrite the task script"), "{e}");
        distinct(&[("--csv", csv), ("--json", d.join("g"))], &[("the task script", script)]).unwrap();
    }
}
