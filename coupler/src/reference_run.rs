//! References that are themselves runs: a cut whose reference is `{ kind = "case", path }` is
//! compared with the cut of the same name of that case, run first into `OUT/reference/<name>`.

use crate::error::{CouplerError, Result};
use crate::plan::Plan;
use crate::reference::attach_case_reference;
use crate::session::{run_case, RunOptions};
use proto::case::{Case, Reference};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Run every referenced case once and fill the reference values of the cuts that use it.
pub fn attach(case: &Case, plan: &mut Plan, out: &Path, opts: &RunOptions) -> Result<()> {
    let mut done: HashMap<PathBuf, crate::session::RunOutcome> = HashMap::new();
    for cp in plan.cuts.iter_mut() {
        let cut = &case.cuts[cp.cut];
        let Some(Reference::Case { path }) = &cut.reference else {
            continue;
        };
        let full = case.resolve(path);
        let bad = |reason: String| CouplerError::Reference {
            cut: cut.name.clone(),
            reason,
        };
        if !done.contains_key(&full) {
            let rc = Case::load(&full)?;
            if rc
                .cuts
                .iter()
                .any(|c| matches!(c.reference, Some(Reference::Case { .. })))
            {
                return Err(bad(format!(
                    "{} has case references itself; one level only",
                    full.display()
                )));
            }
            let overrides = opts
                .overrides
                .iter()
                .filter(|(n, _)| rc.region(n).is_some())
                .cloned()
                .collect();
            let ropts = RunOptions {
                out: Some(out.join("reference").join(&rc.name)),
                overrides,
                progress: opts.progress,
                interrupted: opts.interrupted.clone(),
                checkpoint: None,
                resume: None,
            };
            eprintln!(
                "reference: running {} for cut `{}`",
                full.display(),
                cut.name
            );
            let outcome = run_case(&rc, &ropts)
                .map_err(|e| bad(format!("reference run {} failed: {e}", full.display())))?;
            if outcome.report.status != "converged" {
                return Err(bad(format!(
                    "reference run {} ended `{}`, not converged",
                    full.display(),
                    outcome.report.status
                )));
            }
            done.insert(full.clone(), outcome);
        }
        let outcome = &done[&full];
        let rc = outcome
            .report
            .cuts
            .iter()
            .find(|c| c.name == cut.name)
            .ok_or_else(|| {
                bad(format!(
                    "{} has no cut named `{}`",
                    full.display(),
                    cut.name
                ))
            })?;
        attach_case_reference(&mut cp.stations, &rc.st.s, &rc.u, &rc.v);
        cp.stations.label = path.clone();
    }
    Ok(())
}
