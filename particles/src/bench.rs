//! Throughput benchmark of a periodic particle box (shared by the DPD and MD solvers).

use crate::force::PairForce;
use crate::stage_timers::StageTimers;
use crate::system::System;
use serde::Serialize;
use std::time::Instant;

/// What `<solver> bench` prints.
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
    /// Neighbour-list builds during the timed steps.
    pub neighbour_builds: u64,
    /// Stored pairs (within r_c + skin) per particle at the end.
    pub pairs_per_particle: f64,
    /// Verlet skin used.
    pub skin: f64,
    /// Compiled version of the list build and pair pass that ran (`scalar`, `avx2`, `avx512`
    /// or `neon`; set `TRIPLE_DECKER_SIMD=off` for the portable one).
    pub kernel: &'static str,
    /// Wall seconds per stage of the timed steps ([`crate::stage_timers::Stage`]).
    pub stages: serde_json::Map<String, serde_json::Value>,
}

/// Time `steps` steps of a filled periodic system after `warmup` untimed steps (a random start
/// has more close pairs than the equilibrium fluid, so warm up ~200).
pub fn run_on<F: PairForce>(
    mut sys: System<F>,
    fluid: String,
    steps: usize,
    warmup: usize,
) -> BenchResult {
    sys.sampling = false;
    sys.run(warmup);
    let b0 = sys.nlist.builds();
    sys.timers = StageTimers::default();
    let t0 = Instant::now();
    sys.run(steps);
    let wall = t0.elapsed().as_secs_f64();
    let n = sys.p.len();
    BenchResult {
        fluid,
        box_len: sys.bx.len,
        particles: n,
        steps,
        warmup_steps: warmup,
        threads: sys.threads(),
        wall_s: wall,
        particle_steps_per_s: (n * steps) as f64 / wall.max(1e-12),
        bytes_per_particle: sys.bytes_per_particle(),
        temperature: sys.p.temperature(),
        neighbour_builds: sys.nlist.builds() - b0,
        pairs_per_particle: sys.nlist.pairs() as f64 / n.max(1) as f64,
        skin: sys.nlist.skin(),
        kernel: sys.nlist.kernel().name(),
        stages: sys.timers.report(),
    }
}
