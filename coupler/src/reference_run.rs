//! References that are themselves runs: a cut whose reference is `{ kind = "case", path }` is
//! compared with the cut of the same name of that case, run first into `OUT/reference/<name>`.

use crate::error::{CouplerError, Result};
use crate::plan::Plan;
use crate::reference::attach_case_reference;
use crate::run_options::{RunOptions, RunOutcome};
use proto::case::{Case, Reference};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Check every `kind = "case"` reference before anything runs: the referenced case loads and
/// is valid, has a cut of the same name, refers to no case itself (one level: a circular
/// reference is refused here) and its plan can be made (binaries, reference files).
pub fn check(case: &Case, overrides: &[(String, PathBuf)]) -> Result<()> {
    for (ci, cut) in case.cuts.iter().enumerate() {
        let Some(Reference::Case { path }) = &cut.reference else {
            continue;
        };
        let full = case.resolve(path);
        let bad = |reason: String| {
            CouplerError::Proto(proto::ProtoError::CaseInvalid {
                path: case.source_path.clone(),
                key: format!("cut[{ci}] ({}).reference.path", cut.name),
                reason,
            })
        };
        let rc =
            Case::load(&full).map_err(|e| bad(format!("the referenced case is invalid: {e}")))?;
        if let Some(c) = rc
            .cuts
            .iter()
            .find(|c| matches!(c.reference, Some(Reference::Case { .. })))
        {
            return Err(bad(format!(
                "{} refers to a case itself (its cut `{}`): one level only, so a circular reference cannot arise",
                full.display(),
                c.name
            )));
        }
        if !rc.cuts.iter().any(|c| c.name == cut.name) {
            return Err(bad(format!(
                "{} has no cut named `{}` to compare with (its cuts: {})",
                full.display(),
                cut.name,
                rc.cuts
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let own: Vec<(String, PathBuf)> = overrides
            .iter()
            .filter(|(n, _)| rc.region(n).is_some())
            .cloned()
            .collect();
        crate::solvers::Solvers::fetch(&rc, &own)
            .and_then(|s| Plan::new(&rc, &s))
            .map_err(|e| bad(format!("the referenced case cannot run: {e}")))?;
    }
    Ok(())
}

/// Run every referenced case once and fill the reference values of the cuts that use it.
pub fn attach(case: &Case, plan: &mut Plan, out: &Path, opts: &RunOptions) -> Result<()> {
    let mut done: HashMap<PathBuf, RunOutcome> = HashMap::new();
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
            let rout = out.join("reference").join(&rc.name);
            let ropts = opts.sub_run(rout.clone(), overrides);
            eprintln!(
                "reference: running {} for cut `{}`",
                full.display(),
                cut.name
            );
            let outcome = crate::run_single::run_in(&rc, &rout, &ropts)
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
