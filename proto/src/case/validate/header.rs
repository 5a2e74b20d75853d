//! The case's own keys: `version`, `name`, `velocity_scale`, `units`, and that there are
//! regions and phases.

use super::rules::positive;
use crate::case::{Case, CASE_VERSION};
use crate::error::Result;

pub(super) fn check(case: &Case) -> Result<()> {
    if case.version != CASE_VERSION {
        return Err(case.invalid(
            "version",
            format!(
                "this build reads version {CASE_VERSION}, the file says {}",
                case.version
            ),
        ));
    }
    if case.name.trim().is_empty() || case.name.contains(['/', ' ']) {
        return Err(case.invalid("name", "must be a non-empty name without spaces or '/'"));
    }
    positive(case, "velocity_scale", case.velocity_scale)?;
    positive(case, "units.length", case.units.length)?;
    positive(case, "units.nu", case.units.nu)?;
    if case.regions.is_empty() {
        return Err(case.invalid("region", "at least one [[region]] is required"));
    }
    if case.phases.is_empty() {
        return Err(case.invalid("phase", "at least one [[phase]] is required"));
    }
    Ok(())
}
