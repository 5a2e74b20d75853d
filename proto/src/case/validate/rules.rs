//! Checks shared by the sections.

use crate::case::Case;
use crate::error::Result;

/// Relative tolerance for "integer multiple" and geometric coincidence tests.
pub(super) const REL_EPS: f64 = 1e-9;

/// A file that exists and is not a directory.
pub(super) fn existing_file(case: &Case, key: &str, full: &std::path::Path) -> Result<()> {
    if full.is_dir() {
        return Err(case.invalid(
            key,
            format!("{} is a directory, not a file", full.display()),
        ));
    }
    if !full.is_file() {
        return Err(case.invalid(
            key,
            format!(
                "{} does not exist (paths are relative to the case file)",
                full.display()
            ),
        ));
    }
    Ok(())
}

pub(super) fn points_in_range(case: &Case, key: &str, n: usize) -> Result<()> {
    if !(2..=crate::case::sizes::MAX_POINTS).contains(&n) {
        return Err(case.invalid(
            key,
            format!(
                "need 2 to {} points, got {n}",
                crate::case::sizes::MAX_POINTS
            ),
        ));
    }
    Ok(())
}

pub(super) fn positive(case: &Case, key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(case.invalid(key, format!("must be a finite number > 0, got {v}")))
    }
}

pub(super) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= REL_EPS * a.abs().max(b.abs()).max(1.0)
}
