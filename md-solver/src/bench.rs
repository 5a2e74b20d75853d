//! Throughput benchmark of a periodic MD box.

use crate::lennard_jones::MdFluid;
use crate::region::{MdRegion, MdRegionSpec, RegionError};
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub fluid: String,
    pub box_len: [f64; 3],
    pub particles: usize,
    pub steps: usize,
    pub warmup_steps: usize,
    pub threads: usize,
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
    pub bytes_per_particle: f64,
    pub temperature: f64,
}

/// Run `steps` timed steps of a periodic box at the fluid's density after `warmup` untimed
/// steps (a random start has more close pairs than the equilibrium fluid, so warm up ~200).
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
    let mut r = MdRegion::new(spec)?;
    r.sys.sampling = false;
    r.step(warmup);
    let t0 = Instant::now();
    r.step(steps);
    let wall = t0.elapsed().as_secs_f64();
    let n = r.num_particles();
    Ok(BenchResult {
        fluid: fluid.name,
        box_len,
        particles: n,
        steps,
        warmup_steps: warmup,
        threads: r.sys.threads(),
        wall_s: wall,
        particle_steps_per_s: (n * steps) as f64 / wall.max(1e-12),
        bytes_per_particle: r.sys.bytes_per_particle(),
        temperature: r.sys.p.temperature(),
    })
}
