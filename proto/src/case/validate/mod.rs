//! Load-time validation: every rule names the key it checks and says how to fix it. One file
//! per section of the case; [`validate`] runs them in a fixed order (the first error wins).

mod cuts;
mod exclude;
mod geometry;
mod header;
mod health;
mod phases;
mod regions;
mod rules;
mod schedule;
mod sides;

use super::Case;
use crate::error::Result;

pub(super) fn validate(case: &Case) -> Result<()> {
    header::check(case)?;
    health::check(case)?;
    phases::tau_positive(case)?;
    regions::check(case)?;
    sides::check(case)?;
    exclude::validate(case)?;
    sides::periodic_extents(case)?;
    schedule::check(case)?;
    phases::check(case)?;
    cuts::check(case)?;
    Ok(())
}
