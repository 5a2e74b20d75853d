//! Removing what a run leaves in shared memory and in iceoryx2's state directory.
//!
//! A solver killed by SIGKILL (or leaving by `std::process::exit`) keeps its segments and state
//! files; iceoryx2 sees its node `Dead` and can clean it. The coupler calls
//! [`remove_dead_nodes`] after every run, then [`leftover_files`] / [`remove_leftovers`] as a
//! last resort: every file of a run carries the run's prefix (see [`crate::channel::run_prefix`]).

use crate::channel::{run_config, run_prefix};
use crate::error::Result;
use iceoryx2::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Clean the resources of every dead node of the run; returns how many were cleaned.
pub fn remove_dead_nodes(run_id: &str) -> Result<usize> {
    let config = run_config(run_id)?;
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    let n = dead.len();
    for view in dead {
        let _ = view.blocking_remove_stale_resources(Duration::from_secs(2));
    }
    Ok(n)
}

/// Directories iceoryx2 writes into on this platform.
fn roots() -> [PathBuf; 2] {
    [PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")]
}

fn walk(dir: &Path, prefix: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with(prefix) {
            out.push(p);
        } else if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            walk(&p, prefix, out);
        }
    }
}

/// Every file or directory still on disk that belongs to the run.
pub fn leftover_files(run_id: &str) -> Vec<PathBuf> {
    let prefix = run_prefix(run_id);
    let mut out = Vec::new();
    for r in roots() {
        walk(&r, &prefix, &mut out);
    }
    out
}

/// Remove whatever [`leftover_files`] finds; returns how many entries were removed.
pub fn remove_leftovers(run_id: &str) -> usize {
    let files = leftover_files(run_id);
    let mut n = 0;
    for f in &files {
        let ok = if f.is_dir() {
            std::fs::remove_dir_all(f).is_ok()
        } else {
            std::fs::remove_file(f).is_ok()
        };
        n += ok as usize;
    }
    n
}
