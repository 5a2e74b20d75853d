//! The `[[phase]]` sections.

use super::rules::positive;
use crate::case::{Case, Until};
use crate::error::Result;

/// τ of every phase, first: the regions' integer-multiple test divides by it.
pub(super) fn tau_positive(case: &Case) -> Result<()> {
    for (pi, ph) in case.phases.iter().enumerate() {
        positive(case, &format!("phase[{pi}] ({}).tau", ph.name), ph.tau)?;
    }
    Ok(())
}

pub(super) fn check(case: &Case) -> Result<()> {
    for (pi, ph) in case.phases.iter().enumerate() {
        let key = |k: &str| format!("phase[{pi}] ({}).{k}", ph.name);
        positive(case, &key("tau"), ph.tau)?;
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
