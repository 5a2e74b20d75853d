//! One run of a case whose references are attached: the session, then cleanup of its processes
//! and shared memory whatever happened, then the output files. The caller claims the run folder.

use crate::error::{CouplerError, Result};
use crate::output::{self, RunReport, RunStatus};
use crate::plan::Plan;
use crate::run_options::{RunOptions, RunOutcome};
use crate::session::{unix_now, Session};
use proto::case::Case;
use std::path::Path;
use std::time::Instant;

/// A fresh run id: time and pid, short enough for iceoryx2 file names.
pub fn new_run_id() -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros())
        .unwrap_or(0);
    format!(
        "{:x}{:x}",
        (t & 0x00ff_ffff_ffff) as u64,
        std::process::id() & 0xffff
    )
}

/// Run `case` with `plan` into the claimed folder `out`. On failure the folder still gets a
/// `summary.json` with `status = "failed"` (or `"interrupted"`) and the reason.
pub fn run(case: &Case, plan: &Plan, out: &Path, opts: &RunOptions) -> Result<RunOutcome> {
    let run_id = new_run_id();
    let t0 = Instant::now();
    let result = Session::run(case, plan, &run_id, out, opts);
    let failure_time = unix_now();
    // cleanup whatever happened: dead nodes first, then any file of the run
    let cleaned = proto::cleanup::remove_dead_nodes(&run_id).unwrap_or(0);
    // iceoryx2's global management segment is left by every run: not worth a word
    let left = proto::cleanup::leftover_files(&run_id);
    let unexpected = left
        .iter()
        .filter(|f| !proto::cleanup::is_global_management(f))
        .count();
    let removed = proto::cleanup::remove_files(&left);
    if cleaned + unexpected > 0 && opts.progress {
        eprintln!(
            "cleaned {cleaned} dead nodes and {unexpected} leftover files of run {run_id} \
             ({removed} entries removed)"
        );
    }
    let wall = t0.elapsed().as_secs_f64();
    match result {
        Ok(mut report) => {
            report.wall_s = wall;
            report.run_id = run_id;
            output::attach_open_boundaries(out, &mut report);
            crate::pipeline::report::write_all(case, out, &report)?;
            Ok(RunOutcome {
                report,
                out_dir: out.to_path_buf(),
            })
        }
        Err(failure) => {
            let (e, partial) = *failure;
            let mut report = partial.unwrap_or_else(|| RunReport::empty(case));
            report.status = if matches!(e, CouplerError::Interrupted) {
                RunStatus::Interrupted
            } else {
                RunStatus::Failed
            };
            report.error = Some(e.to_string());
            report.failed_at_unix = report.failed_at_unix.or(Some(failure_time));
            report.wall_s = wall;
            report.run_id = run_id;
            let _ = output::write_summary(out, &report);
            Err(e)
        }
    }
}

/// A case without case references or warm start (a reference or warm-start run) in its own
/// folder `out`, claimed here.
pub fn run_in(case: &Case, out: &Path, opts: &RunOptions) -> Result<RunOutcome> {
    let _folder = crate::run_folder::RunFolder::claim(out, opts.existing)?;
    let plan = Plan::new(
        case,
        &crate::solvers::Solvers::fetch(case, &opts.overrides)?,
    )?;
    run(case, &plan, out, opts)
}
