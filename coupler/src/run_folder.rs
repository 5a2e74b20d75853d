//! The run folder of one run: locked for as long as the run lasts (an exclusive `flock` on
//! `.coupler.lock`, which holds the owner's pid; the kernel releases it when the owner dies,
//! so a killed run never leaves a stale lock), and refused if it holds files of an earlier
//! run unless clearing was asked for.

use crate::error::{CouplerError, Result};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Name of the lock file inside a run folder.
pub const LOCK_FILE: &str = ".coupler.lock";

/// What to do with a run folder that already holds files.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it (the default: a run never mixes its files with an earlier run's).
    #[default]
    Refuse,
    /// Remove what an earlier run left in it first (`coupler run --clear`).
    Clear,
    /// Keep it: the run continues the one whose files are there.
    Keep,
}

/// A locked run folder; dropping it releases the lock and removes the lock file.
#[derive(Debug)]
pub struct RunFolder {
    path: PathBuf,
    lock: Option<File>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> CouplerError + '_ {
    move |e| CouplerError::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Files that mark a folder as a run folder (what a run writes first).
const RUN_MARKERS: [&str; 2] = ["summary.json", "processes.json"];

impl RunFolder {
    /// Create (if needed) and lock `path`; then apply `existing` to what it already holds.
    pub fn claim(path: &Path, existing: Existing) -> Result<RunFolder> {
        std::fs::create_dir_all(path).map_err(io(path))?;
        let lock_path = path.join(LOCK_FILE);
        let mut f = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock_path)
            .map_err(io(&lock_path))?;
        if let Err(e) = f.try_lock() {
            let mut owner = String::new();
            let _ = f.read_to_string(&mut owner);
            return Err(CouplerError::RunFolder(format!(
                "{} is in use by another run (coupler pid {}; {e}): wait for it or choose another --out",
                path.display(),
                owner.trim().parse::<u32>().map_or("unknown".to_string(), |p| p.to_string())
            )));
        }
        f.set_len(0).map_err(io(&lock_path))?;
        f.rewind().map_err(io(&lock_path))?;
        writeln!(f, "{}", std::process::id()).map_err(io(&lock_path))?;
        let folder = RunFolder {
            path: path.to_path_buf(),
            lock: Some(f),
        };
        let others: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(io(path))?
            .flatten()
            .filter(|e| e.file_name() != LOCK_FILE)
            .map(|e| e.path())
            .collect();
        if others.is_empty() || existing == Existing::Keep {
            return Ok(folder);
        }
        let names: Vec<String> = others
            .iter()
            .take(4)
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        let listing = format!(
            "{}{}",
            names.join(", "),
            if others.len() > names.len() {
                ", ..."
            } else {
                ""
            }
        );
        let is_run = RUN_MARKERS.iter().any(|m| path.join(m).exists());
        match existing {
            Existing::Clear if is_run => {
                for p in &others {
                    let r = if p.is_dir() {
                        std::fs::remove_dir_all(p)
                    } else {
                        std::fs::remove_file(p)
                    };
                    r.map_err(io(p))?;
                }
                Ok(folder)
            }
            Existing::Clear => Err(CouplerError::RunFolder(format!(
                "{} holds files ({listing}) but no summary.json or processes.json: it is not a run folder, so --clear leaves it alone; choose another --out",
                path.display()
            ))),
            _ => Err(CouplerError::RunFolder(format!(
                "{} already holds files ({listing}){}: choose another --out, or pass --clear to remove them first",
                path.display(),
                if is_run { " of an earlier run" } else { "" }
            ))),
        }
    }
}

impl Drop for RunFolder {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(self.path.join(LOCK_FILE));
        drop(self.lock.take());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fresh(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("td-run-folder-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_locked_folder_is_refused_until_released() {
        let d = fresh("lock");
        let first = RunFolder::claim(&d, Existing::Refuse).expect("first claim");
        let e = RunFolder::claim(&d, Existing::Keep).expect_err("second claim");
        let msg = e.to_string();
        assert!(msg.contains("in use by another run"), "{msg}");
        assert!(
            msg.contains(&format!("pid {}", std::process::id())),
            "{msg}"
        );
        drop(first);
        assert!(
            !d.join(LOCK_FILE).exists(),
            "the lock file goes with the run"
        );
        RunFolder::claim(&d, Existing::Refuse).expect("free again");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn earlier_files_are_refused_or_cleared_only_from_a_run_folder() {
        let d = fresh("stale");
        std::fs::create_dir_all(d.join("reference")).expect("mkdir");
        std::fs::write(d.join("notes.txt"), "mine").expect("write");
        let msg = RunFolder::claim(&d, Existing::Clear)
            .expect_err("not a run folder")
            .to_string();
        assert!(msg.contains("not a run folder"), "{msg}");
        assert!(d.join("notes.txt").exists(), "left alone");
        std::fs::write(d.join("summary.json"), "{}").expect("write");
        let msg = RunFolder::claim(&d, Existing::Refuse)
            .expect_err("stale run")
            .to_string();
        assert!(
            msg.contains("of an earlier run") && msg.contains("--clear"),
            "{msg}"
        );
        let f = RunFolder::claim(&d, Existing::Clear).expect("cleared");
        let left: Vec<_> = std::fs::read_dir(&d)
            .expect("read")
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from(LOCK_FILE)]);
        drop(f);
        let _ = std::fs::remove_dir_all(&d);
    }
}
