//! Throughput benchmark of a periodic MD box: builds the box, times it with
//! [`particles::bench::run_on`].

use crate::lennard_jones::MdFluid;
use crate::region::{MdRegion, MdRegionSpec, RegionError};
pub use particles::bench::BenchResult;

/// Run `steps` timed steps of a periodic box at the fluid's density after `warmup` untimed steps.
pub fn bench(
    fluid: MdFluid,
    box_len: [f64; 3],
    steps: usize,
    warmup: usize,
    threads: usize,
    seed: u64,
    dt: f64,
) -> Result<BenchResult, RegionError> {
    let mut spec = MdRegionSpec::new(fluid.clone(), box_len);
    spec.seed = seed;
    spec.dt = dt;
    spec.threads = threads;
    let r = MdRegion::new(spec)?;
    Ok(particles::bench::run_on(r.sys, fluid.name, steps, warmup))
}
