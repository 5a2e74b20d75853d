//! Kinematic viscosity by the periodic reverse-Poiseuille method (Backer et al., J. Chem.
//! Phys. 122, 154503, 2005): the measurement itself is [`particles::viscosity`]; this builds the
//! periodic Md box for it.

use crate::lennard_jones::MdFluid;
use crate::region::{MdRegion, MdRegionSpec, RegionError};
pub use particles::viscosity::{ViscosityParams, ViscosityResult};
use std::time::Instant;

/// Run the reverse-Poiseuille measurement for a fluid.
pub fn measure_viscosity(
    fluid: MdFluid,
    vp: &ViscosityParams,
) -> Result<ViscosityResult, RegionError> {
    let t0 = Instant::now();
    let mut spec = MdRegionSpec::new(fluid.clone(), vp.box_len);
    spec.seed = vp.seed;
    spec.dt = vp.dt;
    spec.threads = vp.threads;
    let r = MdRegion::new(spec)?;
    Ok(particles::viscosity::measure_on(r.sys, fluid.name, vp, t0))
}
