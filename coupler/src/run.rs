//! `coupler run`: a case from its file to its run folder. Checks and claims the folder, runs
//! the warm start and the referenced cases first (so their failures show before the long
//! run), then the case itself ([`crate::run_single`]).

use crate::error::Result;
use crate::plan::Plan;
use crate::run_options::{RunOptions, RunOutcome};
use crate::solvers::Solvers;
use proto::case::Case;
use std::path::PathBuf;

fn default_out(case: &Case) -> PathBuf {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("runs").join(format!("{}-{}", case.name, t))
}

/// Run a case to completion. Always cleans up processes and shared memory; on failure the
/// run folder still gets a `summary.json` with `status = "failed"` and the reason.
pub fn run_case(case: &Case, opts: &RunOptions) -> Result<RunOutcome> {
    // the solvers' word on their regions, once; then τ of the phases with a target E_v,
    // before anything else sees the case
    let solvers = Solvers::fetch(case, &opts.overrides)?;
    let resolved = crate::target_ev::resolve(case, &solvers)?;
    if let Some((_, taus)) = &resolved {
        for t in taus {
            eprint!("{}", t.describe());
        }
    }
    let case = resolved.as_ref().map_or(case, |(c, _)| c);
    Plan::new(case, &solvers)?;
    crate::reference_run::check(case, &opts.overrides)?;
    if opts.resume.is_none() {
        crate::warm_start::check(case, &solvers)?;
    }
    let out = opts.out.clone().unwrap_or_else(|| default_out(case));
    let _folder = crate::run_folder::RunFolder::claim(&out, opts.existing)?;
    // what dead runs left in shared memory (never a live run's)
    let stale = proto::cleanup::remove_dead_runs(std::time::Duration::from_secs(2));
    if stale > 0 && opts.progress {
        eprintln!("removed {stale} shared-memory files of dead runs");
    }
    // a resumed run keeps the warm start it was started with (its `initial` overrides)
    let warm = match opts.resume {
        None => crate::warm_start::prepare(case, &solvers, &out, opts)?,
        Some(_) => None,
    };
    let case = warm.as_ref().map_or(case, |w| &w.case);
    let mut plan = Plan::new(case, &solvers)?;
    crate::reference_run::attach(case, &mut plan, &out, opts)?;
    let mut outcome = crate::run_single::run(case, &plan, &out, opts);
    if let (Some(w), Ok(o)) = (&warm, &mut outcome) {
        o.report.warm_start = Some(w.report.clone());
        crate::output::write_summary(&out, &o.report)?;
    }
    outcome
}
