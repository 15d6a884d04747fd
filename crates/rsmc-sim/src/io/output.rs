//! Writing results safely, shared by every command that writes files.
//!
//! * Every file is written to a temporary name in the same directory and renamed into place
//!   ([`write_atomic`]): a reader, or an interrupted run, sees a complete file or none.
//! * An existing non-empty result directory is not reused without `force` ([`ResultDir`]).
//! * Multi-run commands record each finished unit in `manifest.json` (rewritten atomically
//!   after every unit), so an interrupted command leaves a list of what is complete — the
//!   basis for resuming later.
//! * Interruption is a [`crate::Cancel`] token handed to the work, not a flag here. A binary
//!   that must stop within a deadline whatever it is doing calls [`remove_temporaries`]
//!   before it exits: the temporary files of writes still in flight are removed, so nothing
//!   half-written is left behind.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Temporary files being written now.
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn track(tmp: &Path, on: bool) {
    if let Ok(mut list) = IN_FLIGHT.lock() {
        if on {
            list.push(tmp.to_path_buf());
        } else {
            list.retain(|p| p != tmp);
        }
    }
}

/// Removes the temporary files of writes still in flight (for a process about to exit on a
/// signal). Safe to call from any thread.
pub fn remove_temporaries() {
    let list = match IN_FLIGHT.try_lock() {
        Ok(l) => l.clone(),
        Err(_) => return,
    };
    for p in list {
        let _ = std::fs::remove_file(p);
    }
}

/// A temporary path beside `path`, registered so that [`remove_temporaries`] can clean it
/// up; call [`finish_temporary`] after renaming or removing it.
pub fn temporary_for(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    // the original extension last, so that writers that choose a format by extension agree
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}{ext}", std::process::id()));
    track(&tmp, true);
    tmp
}

/// Unregisters a temporary made by [`temporary_for`].
pub fn finish_temporary(tmp: &Path) {
    track(tmp, false);
}

/// Writes `contents` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let tmp = temporary_for(path);
    let result = std::fs::write(&tmp, contents)
        .map_err(|e| Error::io(&tmp, e))
        .and_then(|_| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    finish_temporary(&tmp);
    result
}

/// Prepares an output directory: creates it, or refuses to reuse a non-empty one unless
/// `force` is set.
pub(crate) fn prepare_dir(dir: &Path, force: bool) -> Result<(), Error> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(Error::io(
                dir,
                std::io::Error::other("exists and is not a directory"),
            ));
        }
        let non_empty = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, e))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(Error::io(
                dir,
                std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "the output directory exists and is not empty; pass --force to overwrite",
                ),
            ));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// One finished unit of a multi-run command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    /// The unit's name (its subdirectory under the result directory).
    pub name: String,
    /// "completed", "failed" or "interrupted".
    pub status: String,
}

/// `manifest.json`: what a command has finished so far.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The command that writes the directory.
    pub command: String,
    /// Finished units, in order.
    pub units: Vec<Unit>,
    /// `true` once the command wrote everything (tables, figures, reports).
    pub complete: bool,
    /// Set when the command stopped on an interrupt.
    pub interrupted: bool,
    /// What the units belong to (a study's text and shard): a directory is resumed only by
    /// the same work.
    #[serde(default)]
    pub key: String,
}

/// A result directory of a (multi-run) command.
#[derive(Debug)]
pub struct ResultDir {
    root: PathBuf,
    manifest: Manifest,
}

impl ResultDir {
    /// Creates (or, with `force`, reuses) `root` for `command`.
    pub fn create(root: &Path, force: bool, command: &str) -> Result<Self, Error> {
        prepare_dir(root, force)?;
        let dir = Self {
            root: root.to_path_buf(),
            manifest: Manifest {
                command: command.to_string(),
                ..Default::default()
            },
        };
        dir.save()?;
        Ok(dir)
    }

    /// Resumes `root` when it holds an unfinished `command` with the same `key` (its
    /// finished units are kept); otherwise as [`Self::create`] (a non-empty directory needs
    /// `force`, which starts afresh).
    pub fn create_or_resume(
        root: &Path,
        force: bool,
        command: &str,
        key: &str,
    ) -> Result<Self, Error> {
        if !force {
            if let Ok(m) = Self::read_manifest(root) {
                if m.command == command && m.key == key && !m.complete {
                    let dir = Self {
                        root: root.to_path_buf(),
                        manifest: Manifest {
                            interrupted: false,
                            ..m
                        },
                    };
                    dir.save()?;
                    return Ok(dir);
                }
            }
        }
        if force && root.is_dir() {
            // a fresh start: stale parts of another study must not be taken for this one's
            let _ = std::fs::remove_dir_all(root.join("parts"));
        }
        let mut dir = Self::create(root, force, command)?;
        dir.manifest.key = key.to_string();
        dir.save()?;
        Ok(dir)
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// A path inside the directory.
    pub fn path(&self, rel: impl AsRef<Path>) -> PathBuf {
        self.root.join(rel)
    }

    /// Writes `rel` atomically.
    pub fn write(&self, rel: impl AsRef<Path>, contents: &[u8]) -> Result<(), Error> {
        write_atomic(&self.path(rel), contents)
    }

    /// Records a finished unit and rewrites the manifest.
    pub fn record(&mut self, name: &str, status: &str) -> Result<(), Error> {
        self.manifest.units.push(Unit {
            name: name.to_string(),
            status: status.to_string(),
        });
        self.save()
    }

    /// Units finished so far.
    pub fn units(&self) -> &[Unit] {
        &self.manifest.units
    }

    /// Marks the command as finished (or interrupted) and rewrites the manifest.
    pub fn finish(&mut self, interrupted: bool) -> Result<(), Error> {
        self.manifest.complete = !interrupted;
        self.manifest.interrupted = interrupted;
        self.save()
    }

    fn save(&self) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(&self.manifest)
            .map_err(|e| Error::internal("manifest.json", e))?;
        self.write("manifest.json", text.as_bytes())
    }

    /// Reads the manifest of an existing result directory (for resuming).
    pub fn read_manifest(root: &Path) -> Result<Manifest, Error> {
        let p = root.join("manifest.json");
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        serde_json::from_str(&text).map_err(|e| {
            Error::Scenario(crate::ScenarioError::whole_file(
                &p.display().to_string(),
                &format!("not a manifest rsmc wrote: {e}"),
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_leaves_no_temporary_and_refuses_reuse() {
        let d = std::env::temp_dir().join(format!("rsmc-out-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let mut rd = ResultDir::create(&d, false, "test").unwrap();
        rd.write("a/b.txt", b"hello").unwrap();
        rd.record("one", "completed").unwrap();
        assert_eq!(std::fs::read(d.join("a/b.txt")).unwrap(), b"hello");
        let names: Vec<_> = std::fs::read_dir(d.join("a"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, ["b.txt"], "no temporary file is left");
        let m = ResultDir::read_manifest(&d).unwrap();
        assert_eq!(m.units.len(), 1);
        assert!(!m.complete);
        rd.finish(false).unwrap();
        assert!(ResultDir::read_manifest(&d).unwrap().complete);
        // a non-empty directory is not reused without force
        assert_eq!(
            ResultDir::create(&d, false, "test")
                .unwrap_err()
                .exit_code(),
            4
        );
        assert!(ResultDir::create(&d, true, "test").is_ok());
        let _ = std::fs::remove_dir_all(&d);
    }
}
