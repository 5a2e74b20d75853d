//! Checkpoints of a coupled run: when to write them (`--checkpoint-every`), the manifest that
//! commits one (written last; names the exchange, the case, the build and the binaries), and
//! the checks a resume makes against it. The files themselves are written atomically by
//! [`proto::checkpoint`].

use crate::error::{CouplerError, Result};
use proto::checkpoint::{content_hash, FORMAT_VERSION};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How often a run writes a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Every {
    /// Every this many exchanges.
    Exchanges(u64),
    /// At the first exchange boundary after this many seconds since the last checkpoint.
    Seconds(f64),
}

impl Every {
    /// Parse `--checkpoint-every`: `N` exchanges, or a wall-clock interval `Ns`, `Nm`, `Nh`.
    pub fn parse(s: &str) -> Result<Every> {
        let bad = || {
            CouplerError::Usage(format!(
                "--checkpoint-every {s}: expected a number of exchanges (e.g. 100) or a wall-clock interval (e.g. 30s, 10m, 2h)"
            ))
        };
        let t = s.trim();
        if let Ok(n) = t.parse::<u64>() {
            return if n > 0 {
                Ok(Every::Exchanges(n))
            } else {
                Err(bad())
            };
        }
        let (num, unit) = t.split_at(t.len().saturating_sub(1));
        let scale = match unit {
            "s" => 1.0,
            "m" => 60.0,
            "h" => 3600.0,
            _ => return Err(bad()),
        };
        match num.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(Every::Seconds(x * scale)),
            _ => Err(bad()),
        }
    }

    /// Whether a checkpoint is due after exchange `iteration`, `since` after the last one.
    pub fn due(&self, iteration: u64, since: Duration) -> bool {
        match *self {
            Every::Exchanges(n) => iteration.is_multiple_of(n),
            Every::Seconds(s) => since.as_secs_f64() >= s,
        }
    }
}

/// A region's solver executable as the checkpoint recorded it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinaryRecord {
    /// Region name.
    pub region: String,
    /// Executable path as launched.
    pub path: PathBuf,
    /// [`file_hash`] of the executable.
    pub hash: String,
}

/// `checkpoint/manifest.json`: what a checkpoint holds and what it was written by.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT_VERSION`].
    pub format: u32,
    /// [`build_id`] of the coupler that wrote it.
    pub build: String,
    /// The solver executables of the run.
    pub binaries: Vec<BinaryRecord>,
    /// The case file (absolute) and the hash of its text; a copy is in `checkpoint/case.toml`.
    pub case_path: PathBuf,
    pub case_hash: String,
    /// `--set` overrides of the run.
    pub overrides: Vec<String>,
    /// The run's checkpoint interval (a resumed run keeps it).
    pub every: Every,
    /// Exchanges done at the checkpoint.
    pub iteration: u64,
    /// Index and name of the phase in progress (the last one once every phase is done).
    pub phase_index: usize,
    pub phase: String,
    /// Iterations done in that phase.
    pub phase_iterations: u64,
    /// The coupler's state file and the region state files (names in `checkpoint/`).
    pub coupler_file: String,
    pub region_files: Vec<String>,
    /// Unix time of writing.
    pub written_unix: f64,
}

/// Name of the manifest in the checkpoint folder.
pub const MANIFEST: &str = "manifest.json";
/// Name of the copy of the case text in the checkpoint folder.
pub const CASE_COPY: &str = "case.toml";

/// The coupler's state file of exchange `iteration`.
pub fn coupler_file(iteration: u64) -> String {
    format!("coupler-{iteration}.state")
}

/// Hash of a file's bytes as 16 hex digits.
pub fn file_hash(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| CouplerError::Checkpoint {
        path: path.to_path_buf(),
        reason: format!("cannot read: {e}"),
    })?;
    Ok(format!("{:016x}", content_hash(&bytes)))
}

/// The build of this coupler: its version and the hash of its executable.
pub fn build_id() -> Result<String> {
    let exe = std::env::current_exe().map_err(|e| CouplerError::Checkpoint {
        path: PathBuf::from("coupler"),
        reason: format!("cannot locate the running executable: {e}"),
    })?;
    Ok(format!(
        "coupler {} ({})",
        env!("CARGO_PKG_VERSION"),
        file_hash(&exe)?
    ))
}

impl Manifest {
    /// Read the manifest of a run folder; refuses another format.
    pub fn load(run_dir: &Path) -> Result<Manifest> {
        let path = proto::checkpoint::dir(run_dir).join(MANIFEST);
        let refuse = |reason: String| CouplerError::ResumeRefused {
            path: path.clone(),
            reason,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            refuse(format!(
                "no checkpoint to resume from ({e}); a run writes checkpoints with --checkpoint-every"
            ))
        })?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| refuse(format!("not a checkpoint manifest: {e}")))?;
        let format = v["format"].as_u64().unwrap_or(0);
        if format != u64::from(FORMAT_VERSION) {
            return Err(refuse(format!(
                "checkpoint format {format}, this coupler reads format {FORMAT_VERSION}"
            )));
        }
        serde_json::from_value(v).map_err(|e| refuse(format!("not a checkpoint manifest: {e}")))
    }

    /// Write it (atomically) into the checkpoint folder of `run_dir`.
    pub fn store(&self, run_dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| CouplerError::Checkpoint {
            path: run_dir.join(MANIFEST),
            reason: e.to_string(),
        })?;
        let path = proto::checkpoint::dir(run_dir).join(MANIFEST);
        proto::checkpoint::write_plain_atomic(&path, text.as_bytes())?;
        Ok(())
    }
}

/// Remove the state files of other checkpoints than exchange `keep` (after its manifest is
/// in place), and temporary files of interrupted writes.
pub fn remove_stale(run_dir: &Path, keep: u64) {
    let dir = proto::checkpoint::dir(run_dir);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let stale_state = name
            .strip_suffix(".state")
            .and_then(|s| s.rsplit_once('-'))
            .and_then(|(_, n)| n.parse::<u64>().ok())
            .is_some_and(|n| n != keep);
        let tmp = name.starts_with('.') && name.contains(".tmp");
        if stale_state || tmp {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Keys that `coupler resume --set` may change: they decide when phases end, not the physics
/// already run. `phase.<name>.<key>` for the phase in progress and later ones.
pub const RESUMABLE_PHASE_KEYS: [&str; 5] = [
    "max_iterations",
    "min_iterations",
    "tolerance",
    "window",
    "until",
];
/// Schedule keys that `coupler resume --set` may change.
pub const RESUMABLE_SCHEDULE_KEYS: [&str; 2] = ["timeout_s", "startup_timeout_s"];

/// Check that `new` (the case with the resume's `--set`) differs from `old` (the case of the
/// checkpoint) only in keys a resume may change; `phase` is the phase in progress.
pub fn check_changes(old: &proto::Case, new: &proto::Case, phase: usize) -> Result<()> {
    let a = serde_json::to_value(old).unwrap_or_default();
    let b = serde_json::to_value(new).unwrap_or_default();
    let mut diffs = Vec::new();
    diff("", &a, &b, &mut diffs);
    let names: Vec<&str> = old.phases.iter().map(|p| p.name.as_str()).collect();
    let regions: Vec<&str> = old.regions.iter().map(|r| r.name.as_str()).collect();
    let cuts: Vec<&str> = old.cuts.iter().map(|c| c.name.as_str()).collect();
    let allowed = |key: &str| -> bool {
        let parts: Vec<&str> = key.split('.').collect();
        match parts.as_slice() {
            ["schedule", k] => RESUMABLE_SCHEDULE_KEYS.contains(k),
            ["phase", i, k] => {
                i.parse::<usize>()
                    .is_ok_and(|i| i >= phase && i < names.len())
                    && RESUMABLE_PHASE_KEYS.contains(k)
            }
            _ => false,
        }
    };
    let named = |key: &str| -> String {
        let parts: Vec<&str> = key.split('.').collect();
        let list = |k: &str| match k {
            "phase" => Some(&names),
            "region" => Some(&regions),
            "cut" => Some(&cuts),
            _ => None,
        };
        match parts.as_slice() {
            [k, i, rest @ ..] => match (list(k), i.parse::<usize>().ok()) {
                (Some(l), Some(i)) if i < l.len() => {
                    format!(
                        "{k}.{}{}{}",
                        l[i],
                        if rest.is_empty() { "" } else { "." },
                        rest.join(".")
                    )
                }
                _ => key.to_string(),
            },
            _ => key.to_string(),
        }
    };
    if let Some(k) = diffs.iter().find(|k| !allowed(k)) {
        let later: Vec<&str> = names.iter().skip(phase).copied().collect();
        return Err(CouplerError::ResumeRefused {
            path: new.source_path.clone(),
            reason: format!(
                "`{}` differs from the checkpointed run's; a resume may change only phase.<name>.{{{}}} of the phase in progress or later ({}) and schedule.{{{}}}",
                named(k),
                RESUMABLE_PHASE_KEYS.join(", "),
                later.join(", "),
                RESUMABLE_SCHEDULE_KEYS.join(", ")
            ),
        });
    }
    Ok(())
}

/// Dotted paths (array elements by index) where two JSON values differ.
fn diff(at: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let null = Value::Null;
                diff(
                    &join(k),
                    x.get(k).unwrap_or(&null),
                    y.get(k).unwrap_or(&null),
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                diff(&join(&i.to_string()), p, q, out);
            }
        }
        _ if a != b => out.push(if at.is_empty() {
            "(case)".into()
        } else {
            at.into()
        }),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_parsing() {
        assert_eq!(Every::parse("100").ok(), Some(Every::Exchanges(100)));
        assert_eq!(Every::parse("30s").ok(), Some(Every::Seconds(30.0)));
        assert_eq!(Every::parse("1.5m").ok(), Some(Every::Seconds(90.0)));
        assert_eq!(Every::parse("2h").ok(), Some(Every::Seconds(7200.0)));
        for bad in ["0", "-3", "10x", "", "m", "0s"] {
            assert!(Every::parse(bad).is_err(), "{bad}");
        }
        assert!(Every::Exchanges(5).due(10, Duration::ZERO));
        assert!(!Every::Exchanges(5).due(11, Duration::from_secs(1000)));
        assert!(Every::Seconds(2.0).due(1, Duration::from_secs(3)));
    }

    #[test]
    fn only_phase_ends_may_change_on_resume() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/ns-ns-couette.toml");
        let old = proto::Case::load(&path).expect("case");
        let phase = old.phases[0].name.clone();
        let more = proto::Case::load_with(&path, &[format!("phase.{phase}.max_iterations=99999")])
            .expect("case");
        assert!(check_changes(&old, &more, 0).is_ok());
        let dt = proto::Case::load_with(&path, &["region.middle.dt=0.025".into()]).expect("case");
        let e = check_changes(&old, &dt, 0).expect_err("dt may not change");
        assert!(e.to_string().contains("dt"), "{e}");
        // a phase already finished may not change
        assert!(check_changes(&old, &more, 1).is_err());
    }
}
