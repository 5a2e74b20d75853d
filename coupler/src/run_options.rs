//! How a run is started and what it returns.

use crate::output::RunReport;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// How a run is started.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Run folder (default `runs/<case>-<time>`).
    pub out: Option<PathBuf>,
    /// Binary overrides by region.
    pub overrides: Vec<(String, PathBuf)>,
    /// Show a progress bar (when stderr is a terminal).
    pub progress: bool,
    /// Set by SIGINT or SIGTERM.
    pub interrupted: Option<Arc<AtomicBool>>,
    /// Write checkpoints this often (`--checkpoint-every`).
    pub checkpoint: Option<crate::checkpoint::Every>,
    /// Continue from the checkpoint of the run folder `out` (`coupler resume`).
    pub resume: Option<crate::checkpoint::Manifest>,
    /// What to do when the run folder already holds files.
    pub existing: crate::run_folder::Existing,
}

/// A finished run (converged or not).
pub struct RunOutcome {
    /// What was written to `summary.json`.
    pub report: RunReport,
    /// Run folder.
    pub out_dir: PathBuf,
}

impl RunOptions {
    /// Options of a run this one makes first (a reference or warm-start run) into `out`, with
    /// its own binary overrides: the same progress, interruption and folder policy, no
    /// checkpoints.
    pub fn sub_run(&self, out: PathBuf, overrides: Vec<(String, PathBuf)>) -> RunOptions {
        RunOptions {
            out: Some(out),
            overrides,
            progress: self.progress,
            interrupted: self.interrupted.clone(),
            checkpoint: None,
            resume: None,
            existing: self.existing,
        }
    }
}
