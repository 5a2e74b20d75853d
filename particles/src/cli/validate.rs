//! `SOLVER validate --case F --region R`: the particle solver's own keys of a region, checked
//! by the solver that reads them (docs/protocol.md).

use super::ParticleFluid;
use proto::case::Case;

/// The region's `particles` section as this solver's fluid: its `fluid` one of the solver's
/// presets, its `params` entries the solver's own.
pub fn check<F: ParticleFluid>(case: &Case, index: usize) -> proto::Result<()> {
    let r = &case.regions[index];
    let key = |k: &str| format!("region[{index}] ({}).{k}", r.name);
    let Some(p) = &r.particles else {
        return Err(case.invalid(
            key("particles"),
            "a particle region needs [region.particles] with at least `fluid`",
        ));
    };
    if F::preset(&p.fluid).is_none() {
        return Err(case.invalid(
            key("particles.fluid"),
            format!(
                "unknown fluid `{}`: use {} (the paper's Tables 1 and 2)",
                p.fluid,
                F::preset_names(" or ")
            ),
        ));
    }
    if let Some(fp) = &p.params {
        F::check_case_params(fp).map_err(|reason| case.invalid(key("particles.params"), reason))?;
    }
    Ok(())
}
