//! The `[health]` section.

use crate::case::Case;
use crate::error::Result;

/// The `[health]` bounds: each a finite number in its range.
pub(super) fn check(case: &Case) -> Result<()> {
    let h = &case.health;
    let t = h.temperature_tolerance;
    if !(t.is_finite() && t > 0.0 && t < 0.5) {
        return Err(case.invalid(
            "health.temperature_tolerance",
            format!("must be a relative tolerance with 0 < tolerance < 0.5 (a temperature off by 50% always stops the run), got {t}"),
        ));
    }
    let d = h.density_max;
    if !(d.is_finite() && d > 1.0) {
        return Err(case.invalid(
            "health.density_max",
            format!("must be a finite ratio > 1 to the region's mean density, got {d}"),
        ));
    }
    let n = h.particle_drift;
    if !(n.is_finite() && n > 0.0 && n <= 1.0) {
        return Err(case.invalid(
            "health.particle_drift",
            format!("must be a relative change with 0 < drift <= 1, got {n}"),
        ));
    }
    let f = h.insertion_failures;
    if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
        return Err(case.invalid(
            "health.insertion_failures",
            format!("must be a fraction of the insertions with 0 <= fraction <= 1, got {f}"),
        ));
    }
    Ok(())
}
