//! Removing what a run leaves in shared memory and in iceoryx2's state directory.
//!
//! A solver killed by SIGKILL (or leaving by `std::process::exit`) keeps its segments and state
//! files; iceoryx2 sees its node `Dead` and can clean it. The coupler calls
//! [`remove_dead_nodes`] after every run, then [`leftover_files`] / [`remove_leftovers`] as a
//! last resort: every file of a run carries the run's prefix (see [`crate::channel::run_prefix`]).
//! A run whose coupler was killed leaves files that no process of its own removes:
//! [`remove_dead_runs`], called at every start, removes those of runs without a live node.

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

/// Remove what dead runs left behind: every run id with files under the iceoryx2 directories
/// whose nodes are all dead (or gone) and whose newest file is older than `min_age` (a run
/// that is just starting has files before its first node). A run with a live node, or whose
/// nodes cannot be inspected, is left alone. Returns how many files were removed.
pub fn remove_dead_runs(min_age: Duration) -> usize {
    let mut ids = std::collections::BTreeSet::new();
    let mut files = Vec::new();
    for r in roots() {
        walk(&r, "td_", &mut files);
    }
    for f in &files {
        if let Some(id) = f
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_prefix("td_"))
            .and_then(|n| n.split('_').next())
        {
            if !id.is_empty() && id.chars().all(|c| c.is_ascii_alphanumeric()) {
                ids.insert(id.to_string());
            }
        }
    }
    let mut removed = 0;
    for id in ids {
        if run_is_dead(&id, min_age) {
            let _ = remove_dead_nodes(&id);
            removed += remove_leftovers(&id);
        }
    }
    removed
}

fn run_is_dead(run_id: &str, min_age: Duration) -> bool {
    let newest = leftover_files(run_id)
        .iter()
        .filter_map(|f| std::fs::metadata(f).and_then(|m| m.modified()).ok())
        .max();
    let old = newest
        .and_then(|t| t.elapsed().ok())
        .is_some_and(|age| age >= min_age);
    if !old {
        return false;
    }
    let Ok(config) = run_config(run_id) else {
        return false;
    };
    let mut live = false;
    let listed = Node::<ipc::Service>::list(&config, |state| {
        if !matches!(state, NodeState::Dead(_)) {
            live = true;
        }
        CallbackProgression::Continue
    });
    listed.is_ok() && !live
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

/// Whether `path` is iceoryx2's global management segment of the run's config (its node
/// counter): persistent by design, owned by no node, so every run leaves it behind.
pub fn is_global_management(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(".global_mgmt"))
}

/// Remove whatever [`leftover_files`] finds; returns how many entries were removed.
pub fn remove_leftovers(run_id: &str) -> usize {
    remove_files(&leftover_files(run_id))
}

/// Remove these files or directories (as [`leftover_files`] lists them); returns how many
/// entries were removed.
pub fn remove_files(files: &[PathBuf]) -> usize {
    let mut n = 0;
    for f in files {
        let ok = if f.is_dir() {
            std::fs::remove_dir_all(f).is_ok()
        } else {
            std::fs::remove_file(f).is_ok()
        };
        n += ok as usize;
    }
    n
}
