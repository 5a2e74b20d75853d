//! Pair forces and the parallel force gather.

use crate::cell_list::{CellList, NeighbourCell};
use crate::rng::pair_xi;
use crate::simbox::SimBox;
use crate::storage::Particles;
use rayon::prelude::*;

/// Lazily evaluated symmetric pair noise xi_ij (zero mean, unit variance).
#[derive(Clone, Copy, Debug)]
pub struct PairNoise {
    pub seed: u64,
    pub step: u64,
    pub tag_i: u64,
    pub tag_j: u64,
}

impl PairNoise {
    #[inline]
    pub fn xi(&self) -> f64 {
        pair_xi(self.seed, self.step, self.tag_i, self.tag_j)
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
pub trait PairForce: Sync {
    /// Interaction cutoff r_c.
    fn cutoff(&self) -> f64;
    /// Force on i from j, only called for 0 < r2 < r_c^2.
    /// `dr = r_i - r_j`, `dv = v_i - v_j`, `dt` the time step (for random forces).
    fn pair(&self, r2: f64, dr: [f64; 3], dv: [f64; 3], noise: PairNoise, dt: f64) -> PairOut;
    /// Conservative part only, as F/r (for the boundary pressure-force tabulation).
    fn conservative_f_over_r(&self, r2: f64) -> f64;
}

/// Per-call parameters of the gather.
#[derive(Clone, Copy, Debug)]
pub struct GatherParams {
    pub seed: u64,
    pub step: u64,
    pub dt: f64,
}

/// Compute pair forces into `p.f*` (overwritten) and per-particle virial into `virial`
/// (half of each pair's virial goes to each particle). Velocities used are `vel` (the
/// predicted velocities of the integrator). Each particle's force is a sum over its
/// neighbours in cell-list order, written only by the task owning the particle: no locks,
/// no allocation, and bit-identical results for any thread count.
#[allow(clippy::too_many_arguments)]
pub fn gather_forces<F: PairForce>(
    pf: &F,
    bx: &SimBox,
    cells: &CellList,
    p: &mut Particles,
    vel: [&[f64]; 3],
    virial: &mut Vec<f64>,
    gp: GatherParams,
) {
    let n = p.len();
    virial.resize(n, 0.0);
    let rc = pf.cutoff();
    let rc2 = rc * rc;
    let Particles {
        x,
        y,
        z,
        fx,
        fy,
        fz,
        tag,
        ..
    } = p;
    let (x, y, z, tag) = (&x[..], &y[..], &z[..], &tag[..]);
    let [vx, vy, vz] = vel;
    fx.par_iter_mut()
        .zip(fy.par_iter_mut())
        .zip(fz.par_iter_mut())
        .zip(virial.par_iter_mut())
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, (((fxi, fyi), fzi), wi))| {
            let mut nb = [NeighbourCell::default(); 27];
            let nn = cells.neighbours(bx, cells.cell_of[i] as usize, &mut nb);
            let (xi, yi, zi) = (x[i], y[i], z[i]);
            let (vxi, vyi, vzi) = (vx[i], vy[i], vz[i]);
            let ti = tag[i];
            let (mut ax, mut ay, mut az, mut aw) = (0.0, 0.0, 0.0, 0.0);
            for c in &nb[..nn] {
                let s = c.shift;
                let lo = cells.cell_start[c.cell as usize];
                let hi = cells.cell_start[c.cell as usize + 1];
                for j in lo..hi {
                    let dx = xi - (x[j] + s[0]);
                    let dy = yi - (y[j] + s[1]);
                    let dz = zi - (z[j] + s[2]);
                    let r2 = dx * dx + dy * dy + dz * dz;
                    if r2 < rc2 && r2 > 0.0 {
                        let out = pf.pair(
                            r2,
                            [dx, dy, dz],
                            [vxi - vx[j], vyi - vy[j], vzi - vz[j]],
                            PairNoise {
                                seed: gp.seed,
                                step: gp.step,
                                tag_i: ti,
                                tag_j: tag[j],
                            },
                            gp.dt,
                        );
                        ax += out.f_over_r * dx;
                        ay += out.f_over_r * dy;
                        az += out.f_over_r * dz;
                        aw += out.virial;
                    }
                }
            }
            *fxi = ax;
            *fyi = ay;
            *fzi = az;
            *wi = 0.5 * aw;
        });
}

/// Force on a single particle from all others by direct O(N) summation with minimum image,
/// for tests of the cell-list gather.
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
                PairNoise {
                    seed: gp.seed,
                    step: gp.step,
                    tag_i: p.tag[i],
                    tag_j: p.tag[j],
                },
                gp.dt,
            );
            for a in 0..3 {
                f[a] += out.f_over_r * dr[a];
            }
        }
    }
    f
}
