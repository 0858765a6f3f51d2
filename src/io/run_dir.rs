//! A run directory shared by the stages: one writer at a time (a lock file),
//! outputs replaced as one set (a stage clears what it owns before writing,
//! and marks the set incomplete until it is done), and temporary files of
//! dead writers removed.
//!
//! - `.dustball.lock` holds `PID STAGE UNIX_SECONDS` of the writer. A second
//!   writer exits 2 naming the holder; a lock whose process is gone (kill -9,
//!   power loss) is taken over.
//! - `.STAGE.incomplete` exists from the moment a stage starts replacing its
//!   outputs until the last one is written: a reader that sees it knows the
//!   set is partial. The old outputs are removed first, so a set is never a
//!   mix of two runs, and `make` (whose target is missing) re-runs the stage.
//! - `.NAME.tmp-PID` files (see [`super::write_atomic`]) of other processes
//!   are removed when the lock is taken: with the lock held nobody else writes.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

pub const LOCK_FILE: &str = ".dustball.lock";

/// Whether a process with this PID runs (Linux: /proc; elsewhere assume it does).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        true
    }
}

/// The lock of a run directory, released when dropped.
#[derive(Debug)]
pub struct RunDirLock {
    path: PathBuf,
    run_dir: PathBuf,
}

impl RunDirLock {
    /// Takes the lock of `run_dir` for `stage` (creating the directory).
    pub fn acquire(run_dir: &Path, stage: &str) -> Result<Self> {
        std::fs::create_dir_all(run_dir).map_err(|e| Error::io(run_dir, e))?;
        let path = run_dir.join(LOCK_FILE);
        let me = std::process::id();
        for _ in 0..3 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    use std::io::Write;
                    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
                    f.write_all(format!("{me} {stage} {now}\n").as_bytes()).map_err(|e| Error::io(&path, e))?;
                    let lock = RunDirLock { path, run_dir: run_dir.to_path_buf() };
                    remove_stale_temporaries(run_dir, me);
                    return Ok(lock);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let mut parts = text.split_whitespace();
                    let pid: Option<u32> = parts.next().and_then(|p| p.parse().ok());
                    let holder = parts.next().unwrap_or("a stage").to_string();
                    match pid {
                        Some(pid) if pid != me && alive(pid) => {
                            return Err(Error::Busy(format!(
                                "run directory {} is in use: {holder} (pid {pid}) is writing into it (lock {}); wait for it \
                                 to finish, or use another --run-dir. If no such process runs, remove the lock file",
                                run_dir.display(),
                                path.display()
                            )));
                        }
                        // the holder is gone (or the lock is half-written): take it over
                        _ => {
                            let _ = std::fs::remove_file(&path);
                        }
                    }
                }
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        Err(Error::input(run_dir, format!("could not take the lock {} (another process keeps re-creating it)", path.display())))
    }

    /// Starts replacing `stage`'s outputs: marks the set incomplete, then
    /// removes the old ones (files; a name ending in `/` is a folder whose
    /// files are removed).
    pub fn begin_outputs(&self, stage: &str, outputs: &[&str]) -> Result<OutputSet> {
        let marker = self.run_dir.join(format!(".{stage}.incomplete"));
        std::fs::write(&marker, b"outputs being replaced\n").map_err(|e| Error::io(&marker, e))?;
        for name in outputs {
            let p = self.run_dir.join(name.trim_end_matches('/'));
            if name.ends_with('/') {
                if let Ok(d) = std::fs::read_dir(&p) {
                    for e in d.flatten() {
                        if e.path().is_file() {
                            std::fs::remove_file(e.path()).map_err(|err| Error::io(e.path(), err))?;
                        }
                    }
                }
            } else if p.exists() {
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        Ok(OutputSet { marker })
    }
}

impl Drop for RunDirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// A stage's outputs being replaced; [`OutputSet::complete`] removes the marker.
#[derive(Debug)]
pub struct OutputSet {
    marker: PathBuf,
}

impl OutputSet {
    pub fn complete(self) -> Result<()> {
        std::fs::remove_file(&self.marker).map_err(|e| Error::io(&self.marker, e))
    }
}

/// Removes `.NAME.tmp-PID` files of processes other than `me` in `dir` and
/// its sub-folders one level down (the snapshots).
fn remove_stale_temporaries(dir: &Path, me: u32) {
    let mut dirs = vec![dir.to_path_buf()];
    if let Ok(d) = std::fs::read_dir(dir) {
        dirs.extend(d.flatten().map(|e| e.path()).filter(|p| p.is_dir()));
    }
    for d in dirs {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let name = e.file_name();
            let Some(name) = name.to_str() else { continue };
            if let Some(pid) = temporary_owner(name) {
                if pid != me {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
}

/// The PID in a temporary file's name `.NAME.tmp-PID`.
pub fn temporary_owner(name: &str) -> Option<u32> {
    if !name.starts_with('.') {
        return None;
    }
    let (_, pid) = name.rsplit_once(".tmp-")?;
    pid.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_are_recognised() {
        assert_eq!(temporary_owner(".tracks.parquet.tmp-4711"), Some(4711));
        assert_eq!(temporary_owner("tracks.parquet"), None);
        assert_eq!(temporary_owner(".tracks.parquet.tmp-x"), None);
        assert_eq!(temporary_owner("a.tmp-12"), None);
    }
}
