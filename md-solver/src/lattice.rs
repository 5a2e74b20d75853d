//! The initial state of an LJ fluid: particles on a jittered simple-cubic lattice.

use particles::rng::StreamRng;
use particles::{PairForce, Particles, System};

/// Fill `sys` with `n` particles on a jittered simple-cubic lattice (random subset of the
/// sites) with Maxwellian velocities at `kbt` and zero total momentum. LJ needs this instead of
/// the engine's uniformly random fill, which creates overlaps.
pub fn fill_lattice<F: PairForce>(sys: &mut System<F>, n: usize, kbt: f64, seed: u64) {
    let bx = sys.bx;
    let mut rng = StreamRng::new(seed, 0x1a77);
    let a0 = (bx.volume() / n.max(1) as f64).cbrt();
    let mut m = [0usize; 3];
    for k in 0..3 {
        m[k] = ((bx.len[k] / a0).ceil() as usize).max(1);
    }
    while m[0] * m[1] * m[2] < n {
        let k = (0..3)
            .max_by(|&i, &j| {
                (bx.len[i] / m[i] as f64)
                    .partial_cmp(&(bx.len[j] / m[j] as f64))
                    .unwrap()
            })
            .unwrap();
        m[k] += 1;
    }
    let d = [
        bx.len[0] / m[0] as f64,
        bx.len[1] / m[1] as f64,
        bx.len[2] / m[2] as f64,
    ];
    let total = m[0] * m[1] * m[2];
    let mut sites: Vec<usize> = (0..total).collect();
    // partial Fisher-Yates: the first n entries are a uniform random subset
    for i in 0..n.min(total) {
        let j = i + rng.below(total - i);
        sites.swap(i, j);
    }
    let mut p = Particles::with_capacity(n);
    let sd = kbt.sqrt();
    let mut vel = Vec::with_capacity(n);
    for &s in &sites[..n] {
        let idx = [s / (m[1] * m[2]), (s / m[2]) % m[1], s % m[2]];
        let mut pos = [0.0; 3];
        for k in 0..3 {
            let jit = 0.1 * (rng.uniform() - 0.5);
            pos[k] = bx.lo[k] + (idx[k] as f64 + 0.5 + jit) * d[k];
        }
        vel.push([
            sd * rng.gaussian(),
            sd * rng.gaussian(),
            sd * rng.gaussian(),
        ]);
        p.push(pos, [0.0; 3]);
    }
    let mut mean = [0.0; 3];
    for v in &vel {
        for k in 0..3 {
            mean[k] += v[k] / n as f64;
        }
    }
    for (i, v) in vel.iter().enumerate() {
        p.set_vel(i, [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]]);
    }
    sys.p = p;
    sys.invalidate_forces();
}
