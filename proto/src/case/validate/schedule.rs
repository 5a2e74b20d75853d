//! The `[schedule]` section.

use super::rules::positive;
use crate::case::Case;
use crate::error::Result;
use std::collections::HashSet;

pub(super) fn check(case: &Case) -> Result<()> {
    let s = &case.schedule;
    let mut seen = HashSet::new();
    for (i, n) in s.order.iter().enumerate() {
        if case.region(n).is_none() {
            return Err(case.invalid(
                format!("schedule.order[{i}]"),
                format!("no region named `{n}`"),
            ));
        }
        if !seen.insert(n.as_str()) {
            return Err(case.invalid(
                format!("schedule.order[{i}]"),
                format!("`{n}` is listed twice"),
            ));
        }
    }
    if let Some(missing) = case
        .regions
        .iter()
        .find(|r| !seen.contains(r.name.as_str()))
    {
        return Err(case.invalid(
            "schedule.order",
            format!(
                "region `{}` is missing: list every region once",
                missing.name
            ),
        ));
    }
    if !(s.relaxation > 0.0 && s.relaxation <= 1.0) {
        return Err(case.invalid(
            "schedule.relaxation",
            format!("must be in (0, 1], got {}", s.relaxation),
        ));
    }
    positive(case, "schedule.timeout_s", s.timeout_s)?;
    positive(case, "schedule.startup_timeout_s", s.startup_timeout_s)?;
    positive(case, "schedule.interface_gain", s.interface_gain)?;
    Ok(())
}
