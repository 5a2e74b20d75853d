//! The pair-force trait, the symmetric pair noise it is given, and a direct O(N²) sum for
//! tests. The parallel force loop is [`crate::verlet::VerletList::forces`].

use crate::rng::{pair_hash, pair_step_key, tag_key, unit_uniform};
use crate::simbox::SimBox;
use crate::storage::Particles;

/// Lazily evaluated symmetric pair noise xi_ij (zero mean, unit variance), a pure function of
/// (seed, step, lower tag, higher tag) so that xi_ij = xi_ji: the force loop passes the lower
/// tag's per-step key and the higher tag, and only pairs inside the cutoff pay for the hash.
#[derive(Clone, Copy, Debug)]
pub struct PairNoise {
    key: u64,
    other: u64,
}

impl PairNoise {
    /// Noise of the pair (tag_i, tag_j) at force evaluation `step` (either order).
    pub fn new(seed: u64, step: u64, tag_i: u64, tag_j: u64) -> Self {
        let (a, b) = if tag_i < tag_j {
            (tag_i, tag_j)
        } else {
            (tag_j, tag_i)
        };
        Self::from_key(tag_key(pair_step_key(seed, step), a), b)
    }

    /// From the lower tag's key ([`crate::rng::tag_key`]) and the higher tag.
    #[inline(always)]
    pub fn from_key(lower_key: u64, higher_tag: u64) -> Self {
        Self {
            key: lower_key,
            other: higher_tag,
        }
    }

    #[inline(always)]
    pub fn xi(&self) -> f64 {
        unit_uniform(pair_hash(self.key, self.other))
    }
}

/// Result of one pair evaluation on particle i.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairOut {
    /// F_i = f_over_r * (r_i - r_j).
    pub f_over_r: f64,
    /// Virial term r_ij . F_ij used for the pressure (conservative part is customary).
    pub virial: f64,
}

/// A pairwise-additive force, evaluated as the force on i from j. Implementations must be
/// antisymmetric: swapping (i, j) negates `dr` and `dv` and must negate the force.
pub trait PairForce: Send + Sync {
    /// Interaction cutoff r_c.
    fn cutoff(&self) -> f64;
    /// Force on i from j, only called for 0 < r2 < r_c^2.
    /// `dr = r_i - r_j`, `dv = v_i - v_j`, `sqrt_dt` = √δt of the time step, for a random
    /// force σ ω_R ξ / √δt (Eq. 11; computed once per evaluation, not per pair).
    fn pair(&self, r2: f64, dr: [f64; 3], dv: [f64; 3], noise: PairNoise, sqrt_dt: f64) -> PairOut;
    /// Conservative part only, as F/r (for the boundary pressure-force tabulation).
    fn conservative_f_over_r(&self, r2: f64) -> f64;
}

/// Per-call parameters of a force evaluation.
#[derive(Clone, Copy, Debug)]
pub struct GatherParams {
    pub seed: u64,
    pub step: u64,
    pub dt: f64,
}

/// Force on a single particle from all others by direct O(N) summation with minimum image,
/// for tests of the force loop.
pub fn direct_force_on<F: PairForce>(
    pf: &F,
    bx: &SimBox,
    p: &Particles,
    vel: [&[f64]; 3],
    i: usize,
    gp: GatherParams,
) -> [f64; 3] {
    let rc2 = pf.cutoff() * pf.cutoff();
    let mut f = [0.0; 3];
    for j in 0..p.len() {
        if j == i {
            continue;
        }
        let dr = [
            bx.min_image(0, p.x[i] - p.x[j]),
            bx.min_image(1, p.y[i] - p.y[j]),
            bx.min_image(2, p.z[i] - p.z[j]),
        ];
        let r2 = dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2];
        if r2 < rc2 && r2 > 0.0 {
            let dv = [
                vel[0][i] - vel[0][j],
                vel[1][i] - vel[1][j],
                vel[2][i] - vel[2][j],
            ];
            let out = pf.pair(
                r2,
                dr,
                dv,
                PairNoise::new(gp.seed, gp.step, p.tag[i], p.tag[j]),
                gp.dt.sqrt(),
            );
            for a in 0..3 {
                f[a] += out.f_over_r * dr[a];
            }
        }
    }
    f
}
