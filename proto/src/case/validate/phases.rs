//! The `[[phase]]` sections.

use super::rules::positive;
use crate::case::{Case, Until};
use crate::error::Result;

/// τ of every phase, first: the regions' integer-multiple test divides by it. A phase with
/// `target_ev` may leave τ out (the coupler sets it: `Phase::tau_pending`).
pub(super) fn tau_positive(case: &Case) -> Result<()> {
    for (pi, ph) in case.phases.iter().enumerate() {
        let key = |k: &str| format!("phase[{pi}] ({}).{k}", ph.name);
        if let Some(e) = ph.target_ev {
            if !(e.is_finite() && e > 0.0 && e < 1.0) {
                return Err(case.invalid(
                    key("target_ev"),
                    format!("must be a relative error with 0 < target_ev < 1 (the paper's is 0.05), got {e}"),
                ));
            }
        }
        if !ph.tau_pending() {
            positive(case, &key("tau"), ph.tau)?;
        }
    }
    Ok(())
}

pub(super) fn check(case: &Case) -> Result<()> {
    for (pi, ph) in case.phases.iter().enumerate() {
        let key = |k: &str| format!("phase[{pi}] ({}).{k}", ph.name);
        positive(case, &key("tolerance"), ph.tolerance)?;
        if ph.max_iterations == 0 {
            return Err(case.invalid(key("max_iterations"), "must be at least 1"));
        }
        if ph.window == 0 {
            return Err(case.invalid(key("window"), "must be at least 1"));
        }
        if ph.boundary_values_key.is_some() && !ph.average {
            return Err(case.invalid(
                key("boundary_values"),
                "only for an averaging phase (`average = true`): without it every window's \
                 values are sent anyway",
            ));
        }
        if ph.until == Until::Settled && !(2..=100).contains(&ph.window) {
            return Err(case.invalid(
                key("window"),
                "`until = \"settled\"` compares two blocks of `window` exchanges: use 2 to 100",
            ));
        }
        if ph.until == Until::Settled && ph.max_iterations < 2 * ph.window {
            return Err(case.invalid(
                key("max_iterations"),
                "`until = \"settled\"` needs at least 2 × window exchanges to judge",
            ));
        }
    }
    Ok(())
}
