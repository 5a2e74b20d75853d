//! Calibration and benchmark runs of a periodic box of any [`ParticleFluid`]: the solver builds
//! the box, [`crate::viscosity`] and [`crate::bench`] measure it.

use super::{ParticleFluid, SystemSetup};
use crate::bench::{run_on, BenchResult};
use crate::fluid_region::RegionError;
use crate::viscosity::{measure_on, ViscosityParams, ViscosityResult};
use std::time::Instant;

/// Kinematic viscosity by the periodic reverse-Poiseuille method (Backer et al., J. Chem.
/// Phys. 122, 154503, 2005) in a periodic box of the fluid.
pub fn measure_viscosity<F: ParticleFluid>(
    fluid: F,
    vp: &ViscosityParams,
) -> Result<ViscosityResult, RegionError> {
    let t0 = Instant::now();
    let setup = SystemSetup::periodic(vp.box_len, vp.seed, vp.dt, vp.threads);
    let sys = fluid.build_system(&setup)?;
    Ok(measure_on(sys, fluid.name().to_string(), vp, t0))
}

/// Run `steps` timed steps of a periodic box at the fluid's density after `warmup` untimed
/// steps.
pub fn bench<F: ParticleFluid>(
    fluid: F,
    box_len: [f64; 3],
    steps: usize,
    warmup: usize,
    threads: usize,
    seed: u64,
    dt: f64,
) -> Result<BenchResult, RegionError> {
    let sys = fluid.build_system(&SystemSetup::periodic(box_len, seed, dt, threads))?;
    Ok(run_on(sys, fluid.name().to_string(), steps, warmup))
}
