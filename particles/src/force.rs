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

/// Slots of a [`PairBatch`]: the pairs of several particles i, evaluated together (a filter call
/// appends at most [`crate::simd::CHUNK`] pairs plus one vector of spill).
pub const BATCH: usize = 256;

/// Pairs inside r_c, as structure of arrays, for [`PairForce::pair_batch`]:
/// pair q is (i, `j[q]`) with r_i − r_j = (`dx[q]`, `dy[q]`, `dz[q]`), r² = `r2[q]`,
/// v_i − v_j = (`dvx[q]`, `dvy[q]`, `dvz[q]`) and noise `PairNoise::from_key(key[q], other[q])`.
pub struct PairBatch {
    /// Number of pairs.
    pub len: usize,
    /// Slots to evaluate, ≥ `len`: the vector kernels round up to whole vectors of 8 (the
    /// slots past `len` hold inputs of no pair, whose results are ignored).
    pub lanes: usize,
    pub j: [u32; BATCH],
    pub dx: [f64; BATCH],
    pub dy: [f64; BATCH],
    pub dz: [f64; BATCH],
    pub r2: [f64; BATCH],
    pub dvx: [f64; BATCH],
    pub dvy: [f64; BATCH],
    pub dvz: [f64; BATCH],
    pub key: [u64; BATCH],
    pub other: [u64; BATCH],
}

impl Default for PairBatch {
    fn default() -> Self {
        Self {
            len: 0,
            lanes: 0,
            j: [0; BATCH],
            dx: [0.0; BATCH],
            dy: [0.0; BATCH],
            dz: [0.0; BATCH],
            r2: [0.0; BATCH],
            dvx: [0.0; BATCH],
            dvy: [0.0; BATCH],
            dvz: [0.0; BATCH],
            key: [0; BATCH],
            other: [0; BATCH],
        }
    }
}

impl PairBatch {
    /// The arguments of [`PairForce::pair`] for slot q: r², r_i − r_j, v_i − v_j, ξ_ij.
    #[inline(always)]
    pub fn pair_inputs(&self, q: usize) -> (f64, [f64; 3], [f64; 3], PairNoise) {
        (
            self.r2[q],
            [self.dx[q], self.dy[q], self.dz[q]],
            [self.dvx[q], self.dvy[q], self.dvz[q]],
            PairNoise::from_key(self.key[q], self.other[q]),
        )
    }
}

/// Results of [`PairForce::pair_batch`], slot by slot.
pub struct BatchOut {
    pub f_over_r: [f64; BATCH],
    pub virial: [f64; BATCH],
}

impl Default for BatchOut {
    fn default() -> Self {
        Self {
            f_over_r: [0.0; BATCH],
            virial: [0.0; BATCH],
        }
    }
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
    /// [`PairForce::pair`] on every pair of a batch (all with 0 < r² < r_c²), bit for bit.
    /// The default calls `pair` slot by slot; a force whose `pair` has branches the compiler
    /// cannot turn into vector code overrides this with a loop chosen outside the branches.
    #[inline(always)]
    fn pair_batch(&self, b: &PairBatch, sqrt_dt: f64, out: &mut BatchOut) {
        for q in 0..b.lanes.min(BATCH) {
            let o = self.pair(
                b.r2[q],
                [b.dx[q], b.dy[q], b.dz[q]],
                [b.dvx[q], b.dvy[q], b.dvz[q]],
                PairNoise::from_key(b.key[q], b.other[q]),
                sqrt_dt,
            );
            out.f_over_r[q] = o.f_over_r;
            out.virial[q] = o.virial;
        }
    }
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
