//! Kinematic viscosity by the periodic reverse-Poiseuille method (Backer et al., J. Chem.
//! Phys. 122, 154503, 2005): body force +g along x for y < L_y/2 and -g above; in steady state
//! each half carries a parabola u = c0 + c1 y + c2 y^2 with nu = -/+ g / (2 c2).

use crate::body_force::BodyForce;
use crate::force::PairForce;
use crate::system::System;
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug)]
pub struct ViscosityParams {
    pub box_len: [f64; 3],
    pub g: f64,
    pub equil_steps: usize,
    pub steps: usize,
    /// Blocks for the error estimate.
    pub blocks: usize,
    /// Profile bin width along y.
    pub bin: f64,
    /// Guess used for the initial parabolic profile (shortens equilibration).
    pub nu_guess: f64,
    pub seed: u64,
    pub dt: f64,
    pub threads: usize,
}

impl Default for ViscosityParams {
    fn default() -> Self {
        Self {
            box_len: [10.0, 12.0, 6.0],
            g: 0.1,
            equil_steps: 4000,
            steps: 24000,
            blocks: 8,
            bin: 0.5,
            nu_guess: 0.55,
            seed: 1,
            dt: 0.005,
            threads: 0,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct ViscosityResult {
    pub fluid: String,
    pub nu: f64,
    /// Standard error from block averaging.
    pub nu_err: f64,
    pub nu_blocks: Vec<f64>,
    /// nu from the lower and upper halves of the whole-run profile.
    pub nu_halves: [f64; 2],
    /// Kinetic temperature from velocities relative to the local mean flow.
    pub temperature: f64,
    pub pressure: f64,
    pub g: f64,
    pub box_len: [f64; 3],
    pub particles: usize,
    pub dt: f64,
    pub equil_steps: usize,
    pub steps: usize,
    pub u_max: f64,
    /// Length of one averaging block (time units).
    pub block_time: f64,
    /// Decay time (L_y / 2 pi)^2 / nu of the slowest flow mode; blocks shorter than ~2 of these
    /// are correlated and `nu_err` is then an underestimate.
    pub relax_time: f64,
    pub wall_s: f64,
    /// Bin centres and mean u of the whole-run profile.
    pub profile_y: Vec<f64>,
    pub profile_u: Vec<f64>,
}

/// Least-squares parabola u = c0 + c1 t + c2 t², t = y − ȳ (centred for conditioning), by QR
/// (nalgebra); returns c2, NaN with fewer than 3 distinct y.
pub fn fit_curvature(y: &[f64], u: &[f64]) -> f64 {
    let n = y.len().min(u.len());
    if n < 3 {
        return f64::NAN;
    }
    let ym = y[..n].iter().sum::<f64>() / n as f64;
    let a = nalgebra::DMatrix::from_fn(n, 3, |i, j| (y[i] - ym).powi(j as i32));
    let qr = a.qr();
    let b = qr.q().transpose() * nalgebra::DVector::from_column_slice(&u[..n]);
    match qr.r().solve_upper_triangular(&b) {
        Some(c) if c[2].is_finite() => c[2],
        _ => f64::NAN,
    }
}

struct Profile {
    sum: Vec<f64>,
    sum2: Vec<f64>,
    cnt: Vec<f64>,
    other2: f64,
}

impl Profile {
    fn new(nb: usize) -> Self {
        Self {
            sum: vec![0.0; nb],
            sum2: vec![0.0; nb],
            cnt: vec![0.0; nb],
            other2: 0.0,
        }
    }
    fn mean(&self) -> Vec<f64> {
        self.sum
            .iter()
            .zip(&self.cnt)
            .map(|(s, c)| if *c > 0.0 { s / c } else { 0.0 })
            .collect()
    }
}

/// nu from the two halves of a profile.
fn nu_from_profile(yc: &[f64], u: &[f64], ly: f64, g: f64) -> [f64; 2] {
    let half = ly / 2.0;
    let (mut yl, mut ul, mut yu, mut uu) = (vec![], vec![], vec![], vec![]);
    for (&y, &v) in yc.iter().zip(u) {
        if y < half {
            yl.push(y);
            ul.push(v);
        } else {
            yu.push(y);
            uu.push(v);
        }
    }
    [
        -g / (2.0 * fit_curvature(&yl, &ul)),
        g / (2.0 * fit_curvature(&yu, &uu)),
    ]
}

/// Run the reverse-Poiseuille measurement on a periodic system already filled at its density
/// (the box of `sys` must be `vp.box_len`); `fluid` names the fluid in the result, `t0` is when
/// the setup started (for `wall_s`). Shared by the DPD and MD solvers.
pub fn measure_on<F: PairForce>(
    mut sys: System<F>,
    fluid: String,
    vp: &ViscosityParams,
    t0: Instant,
) -> ViscosityResult {
    sys.sampling = false;
    let ly = vp.box_len[1];
    let half = ly / 2.0;
    sys.body = BodyForce::ReversePoiseuille {
        g: vp.g,
        force_axis: 0,
        split_axis: 1,
        split: half,
    };
    // initial guess: the steady profile for nu_guess
    let c = vp.g / (2.0 * vp.nu_guess);
    for i in 0..sys.p.len() {
        let y = sys.p.y[i];
        sys.p.vx[i] += if y < half {
            c * y * (half - y)
        } else {
            -c * (y - half) * (ly - y)
        };
    }
    sys.invalidate_forces();
    sys.run(vp.equil_steps);

    let nb = ((ly / vp.bin).round() as usize).max(4);
    let dy = ly / nb as f64;
    let yc: Vec<f64> = (0..nb).map(|b| (b as f64 + 0.5) * dy).collect();
    let blocks = vp.blocks.max(2);
    let per_block = (vp.steps / blocks).max(1);
    let mut total = Profile::new(nb);
    let mut nu_blocks = Vec::with_capacity(blocks);
    let mut wsum = 0.0;
    let mut nw = 0.0;
    for _ in 0..blocks {
        let mut prof = Profile::new(nb);
        for _ in 0..per_block {
            sys.run(1);
            let p = &sys.p;
            for i in 0..p.len() {
                let b = ((p.y[i] / dy) as usize).min(nb - 1);
                prof.sum[b] += p.vx[i];
                prof.sum2[b] += p.vx[i] * p.vx[i];
                prof.cnt[b] += 1.0;
                prof.other2 += p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
            }
            wsum += sys.virial_sum();
            nw += 1.0;
        }
        let nu = nu_from_profile(&yc, &prof.mean(), ly, vp.g);
        nu_blocks.push(0.5 * (nu[0] + nu[1]));
        for b in 0..nb {
            total.sum[b] += prof.sum[b];
            total.sum2[b] += prof.sum2[b];
            total.cnt[b] += prof.cnt[b];
        }
        total.other2 += prof.other2;
    }
    let mean_u = total.mean();
    let halves = nu_from_profile(&yc, &mean_u, ly, vp.g);
    let nu = 0.5 * (halves[0] + halves[1]);
    let bm = nu_blocks.iter().sum::<f64>() / blocks as f64;
    let var = nu_blocks.iter().map(|v| (v - bm) * (v - bm)).sum::<f64>() / (blocks as f64 - 1.0);
    let nu_err = (var / blocks as f64).sqrt();
    let mut pec = total.other2;
    let mut cnt = 0.0;
    for b in 0..nb {
        if total.cnt[b] > 0.0 {
            pec += total.sum2[b] - total.sum[b] * total.sum[b] / total.cnt[b];
            cnt += total.cnt[b];
        }
    }
    let temperature = pec / (3.0 * cnt);
    let vol = vp.box_len[0] * vp.box_len[1] * vp.box_len[2];
    let n = sys.p.len();
    let pressure = n as f64 * temperature / vol + wsum / nw / (3.0 * vol);
    ViscosityResult {
        fluid,
        nu,
        nu_err,
        nu_blocks,
        nu_halves: halves,
        temperature,
        pressure,
        g: vp.g,
        box_len: vp.box_len,
        particles: n,
        dt: vp.dt,
        equil_steps: vp.equil_steps,
        steps: per_block * blocks,
        u_max: mean_u.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        block_time: per_block as f64 * vp.dt,
        relax_time: (ly / std::f64::consts::TAU).powi(2) / nu,
        wall_s: t0.elapsed().as_secs_f64(),
        profile_y: yc,
        profile_u: mean_u,
    }
}

#[cfg(test)]
mod tests {
    use super::fit_curvature;

    /// An exact parabola is recovered to rounding; the fit needs three points.
    #[test]
    fn the_fit_recovers_a_parabola() {
        let y: Vec<f64> = (0..12).map(|i| 0.5 + i as f64).collect();
        let u: Vec<f64> = y.iter().map(|y| 1.0 + 2.0 * y - 0.05 * y * y).collect();
        assert!((fit_curvature(&y, &u) + 0.05).abs() < 1e-12);
        assert!(fit_curvature(&y[..2], &u[..2]).is_nan());
    }
}
