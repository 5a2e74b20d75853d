//! Kinematic viscosity by the periodic reverse-Poiseuille method (Backer et al., J. Chem.
//! Phys. 122, 154503, 2005): the measurement itself is [`particles::viscosity`]; this builds the
//! periodic Dpd box for it.

use crate::fluid::DpdFluid;
use crate::region::{DpdRegion, DpdRegionSpec, RegionError};
pub use particles::viscosity::{ViscosityParams, ViscosityResult};
use std::time::Instant;

/// Run the reverse-Poiseuille measurement for a fluid.
pub fn measure_viscosity(
    fluid: DpdFluid,
    vp: &ViscosityParams,
) -> Result<ViscosityResult, RegionError> {
    let t0 = Instant::now();
    let mut spec = DpdRegionSpec::new(fluid.clone(), vp.box_len);
    spec.seed = vp.seed;
    spec.dt = vp.dt;
    spec.threads = vp.threads;
    let r = DpdRegion::new(spec)?;
    Ok(particles::viscosity::measure_on(r.sys, fluid.name, vp, t0))
}
