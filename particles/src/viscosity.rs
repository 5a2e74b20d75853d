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
    /// Bins whose centre lies within this distance of a force-reversal plane (y = 0, L_y/2)
    /// are left out of the parabola fits: the stress there is carried across the plane by
    /// pairs up to a cutoff apart, so the profile is not parabolic.
    pub skip: f64,
    /// Guess used for the initial parabolic profile (shortens equilibration).
    pub nu_guess: f64,
    pub seed: u64,
    pub dt: f64,
    pub threads: usize,
}

/// The DPD presets' calibration (docs/calibration.md): g = 0.3, 16 blocks of 20 time units
/// after 25, the bins within one cutoff (r_c = 1) of the force-reversal planes left out.
impl Default for ViscosityParams {
    fn default() -> Self {
        Self {
            box_len: [10.0, 12.0, 6.0],
            g: 0.3,
            equil_steps: 5000,
            steps: 64000,
            blocks: 16,
            bin: 0.5,
            skip: 1.0,
            nu_guess: 0.57,
            seed: 1,
            dt: 0.005,
            threads: 0,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct ViscosityResult {
    pub fluid: String,
    /// nu = g / (2 kappa), kappa the mean curvature of the two halves' parabolas of the
    /// whole-run profile.
    pub nu: f64,
    /// Standard error of nu: the scatter of the block curvatures over sqrt(blocks) (batch
    /// means; the blocks are taken as independent, which `warnings` checks).
    pub nu_err: f64,
    /// Lag-1 correlation of the block curvatures (about 0 for independent blocks, standard
    /// deviation 1 / sqrt(blocks)).
    pub block_lag1: f64,
    pub nu_blocks: Vec<f64>,
    /// nu from the lower and upper halves of the whole-run profile.
    pub nu_halves: [f64; 2],
    /// nu from the first and second half of the blocks.
    pub nu_time_halves: [f64; 2],
    /// Kinetic temperature from velocities relative to the local mean flow.
    pub temperature: f64,
    pub pressure: f64,
    pub g: f64,
    pub box_len: [f64; 3],
    pub particles: usize,
    pub dt: f64,
    pub equil_steps: usize,
    pub steps: usize,
    /// Distance from the force-reversal planes within which bins are left out of the fits.
    pub skip: f64,
    pub u_max: f64,
    /// Length of one averaging block (time units).
    pub block_time: f64,
    /// Decay time (L_y / 2 pi)^2 / nu of the slowest flow mode; blocks longer than this are
    /// independent.
    pub relax_time: f64,
    /// Why the error bar (or the value) should not be trusted; empty if none.
    pub warnings: Vec<String>,
    pub wall_s: f64,
    /// Bin centres and mean u of the whole-run profile.
    pub profile_y: Vec<f64>,
    pub profile_u: Vec<f64>,
    /// Mean u per bin of each block.
    pub block_u: Vec<Vec<f64>>,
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

/// Curvatures (lower half, upper half) of the parabolas fitted to the bins of each half of
/// a reverse-Poiseuille profile (y in [0, ly)) whose centres lie at least `skip` from the
/// planes y = 0, ly/2, ly. Steady state: c2 = -g / (2 nu) below, +g / (2 nu) above.
pub fn half_curvatures(yc: &[f64], u: &[f64], ly: f64, skip: f64) -> [f64; 2] {
    let half = ly / 2.0;
    let (mut yl, mut ul, mut yu, mut uu) = (vec![], vec![], vec![], vec![]);
    for (&y, &v) in yc.iter().zip(u) {
        let (lo, d) = if y < half {
            (true, y.min(half - y))
        } else {
            (false, (y - half).min(ly - y))
        };
        if d + 1e-9 < skip {
            continue;
        }
        if lo {
            yl.push(y);
            ul.push(v);
        } else {
            yu.push(y);
            uu.push(v);
        }
    }
    [fit_curvature(&yl, &ul), fit_curvature(&yu, &uu)]
}

/// Mean, standard error of the mean (blocks independent) and lag-1 correlation of block
/// means.
pub fn block_stats(v: &[f64]) -> (f64, f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let ss = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>();
    let lag = v.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>();
    let se = (ss / (n - 1.0) / n).sqrt();
    let r1 = if ss > 0.0 { lag / ss } else { 0.0 };
    (m, se, r1)
}

/// Fewest blocks for an error bar: its own relative uncertainty 1 / sqrt(2 (n - 1)) is then
/// below 27%.
pub const MIN_BLOCKS: usize = 8;

/// Why the batch-means error bar of `blocks` blocks of `block_time` with lag-1 correlation
/// `lag1` (and the value, after `equil_time` of equilibration) should not be trusted, for a
/// slowest flow mode decaying in `relax_time`; empty if none. Checks: at least
/// [`MIN_BLOCKS`] blocks, blocks at least one `relax_time` long, equilibration at least three,
/// lag-1 at most 2 / sqrt(blocks) (a 2.3 sigma excursion for independent blocks).
pub fn block_warnings(
    blocks: usize,
    block_time: f64,
    lag1: f64,
    equil_time: f64,
    relax_time: f64,
) -> Vec<String> {
    let mut w = Vec::new();
    if equil_time < 3.0 * relax_time {
        w.push(format!(
            "equilibration {equil_time:.1} is shorter than 3 flow relaxation times \
             ({relax_time:.1} each): the initial profile may bias nu (use more --equil)"
        ));
    }
    if blocks < MIN_BLOCKS {
        w.push(format!(
            "only {blocks} blocks: nu_err is itself uncertain by more than 27% (use at least \
             {MIN_BLOCKS} --blocks)"
        ));
    }
    if block_time < relax_time {
        w.push(format!(
            "blocks of {block_time:.1} time units are shorter than the flow relaxation time \
             {relax_time:.1}: they may be correlated and nu_err too small (use more --steps \
             or fewer --blocks)"
        ));
    }
    let bound = 2.0 / (blocks as f64).sqrt();
    if lag1 > bound {
        w.push(format!(
            "the block values are correlated (lag-1 {lag1:.2} > 2 / sqrt(blocks) = {bound:.2}): \
             nu_err is too small or the run is still drifting (use more --equil and --steps)"
        ));
    }
    w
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

/// Mean curvature magnitude of the two halves, (c2_upper - c2_lower) / 2 = g / (2 nu).
fn kappa(c: [f64; 2]) -> f64 {
    0.5 * (c[1] - c[0])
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
    let mut kappas = Vec::with_capacity(blocks);
    let mut block_u = Vec::with_capacity(blocks);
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
        let u = prof.mean();
        kappas.push(kappa(half_curvatures(&yc, &u, ly, vp.skip)));
        block_u.push(u);
        for b in 0..nb {
            total.sum[b] += prof.sum[b];
            total.sum2[b] += prof.sum2[b];
            total.cnt[b] += prof.cnt[b];
        }
        total.other2 += prof.other2;
    }
    let mean_u = total.mean();
    let ch = half_curvatures(&yc, &mean_u, ly, vp.skip);
    let halves = [-vp.g / (2.0 * ch[0]), vp.g / (2.0 * ch[1])];
    let k = kappa(ch);
    let nu = vp.g / (2.0 * k);
    let (_, k_se, block_lag1) = block_stats(&kappas);
    let relax_time = (ly / std::f64::consts::TAU).powi(2) / nu;
    let block_time = per_block as f64 * vp.dt;
    let nb2 = blocks / 2;
    let kh = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let nu_time_halves = [
        vp.g / (2.0 * kh(&kappas[..nb2])),
        vp.g / (2.0 * kh(&kappas[nb2..])),
    ];
    let mut warnings = block_warnings(
        blocks,
        block_time,
        block_lag1,
        vp.equil_steps as f64 * vp.dt,
        relax_time,
    );
    if !(nu.is_finite() && nu > 0.0) {
        warnings.push(format!(
            "nu = {nu} is not a positive number: the fits had fewer than 3 bins or no flow \
             (check --box, --skip and --g)"
        ));
    }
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
        nu_err: nu * k_se / k.abs(),
        block_lag1,
        nu_blocks: kappas.iter().map(|k| vp.g / (2.0 * k)).collect(),
        nu_halves: halves,
        nu_time_halves,
        temperature,
        pressure,
        g: vp.g,
        box_len: vp.box_len,
        particles: n,
        dt: vp.dt,
        equil_steps: vp.equil_steps,
        steps: per_block * blocks,
        skip: vp.skip,
        u_max: mean_u.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        block_time,
        relax_time,
        warnings,
        wall_s: t0.elapsed().as_secs_f64(),
        profile_y: yc,
        profile_u: mean_u,
        block_u,
    }
}

#[cfg(test)]
mod tests {
    use super::{block_stats, block_warnings, fit_curvature, half_curvatures};
    use crate::rng::StreamRng;

    /// An exact parabola is recovered to rounding; the fit needs three points.
    #[test]
    fn the_fit_recovers_a_parabola() {
        let y: Vec<f64> = (0..12).map(|i| 0.5 + i as f64).collect();
        let u: Vec<f64> = y.iter().map(|y| 1.0 + 2.0 * y - 0.05 * y * y).collect();
        assert!((fit_curvature(&y, &u) + 0.05).abs() < 1e-12);
        assert!(fit_curvature(&y[..2], &u[..2]).is_nan());
    }

    /// A reverse-Poiseuille profile whose curvature is smoothed within one unit of the
    /// force-reversal planes (curvature -2c (1 - (1 - d)^2) at distance d < 1 from a plane,
    /// integrated twice, the shape a stress carried by pairs up to one cutoff apart gives):
    /// leaving out the bins within 1 of the planes recovers c to rounding; keeping them biases
    /// it low by 0.58% in L_y = 12 (the same fit of this profile in numpy).
    #[test]
    fn the_fit_without_the_kink_bins_recovers_the_curvature() {
        let (ly, c) = (12.0, 0.1);
        let half = ly / 2.0;
        // u'' = -2c s(d) in the lower half, s = 1 - (1 - d)^2 for d < 1, else 1; the
        // profile is symmetric about half / 2, so u'(half / 2) = 0; integrate numerically
        let n = 120_000;
        let h = half / n as f64;
        let s = |y: f64| {
            let d = y.min(half - y);
            if d < 1.0 {
                1.0 - (1.0 - d).powi(2)
            } else {
                1.0
            }
        };
        let mut du = vec![0.0; n + 1];
        let mut u = vec![0.0; n + 1];
        for i in 0..n {
            let y = (i as f64 + 0.5) * h;
            du[i + 1] = du[i] - 2.0 * c * s(y) * h;
        }
        let mid = du[n / 2];
        for v in du.iter_mut() {
            *v -= mid;
        }
        for i in 0..n {
            u[i + 1] = u[i] + 0.5 * (du[i] + du[i + 1]) * h;
        }
        let prof = |y: f64| {
            let (yy, sign) = if y < half { (y, 1.0) } else { (y - half, -1.0) };
            let k = ((yy / h).round() as usize).min(n);
            sign * u[k]
        };
        let yc: Vec<f64> = (0..24).map(|b| 0.25 + 0.5 * b as f64).collect();
        let up: Vec<f64> = yc.iter().map(|&y| prof(y)).collect();
        let k = half_curvatures(&yc, &up, ly, 1.0);
        assert!(
            (k[0] + c).abs() < 1e-6 * c && (k[1] - c).abs() < 1e-6 * c,
            "{k:?}"
        );
        let k0 = half_curvatures(&yc, &up, ly, 0.0);
        assert!((k0[0] + c * (1.0 - 0.0058)).abs() < 1e-4 * c, "{k0:?}");
    }

    /// Batch means, 2000 runs of 16 blocks: blocks of 0.24 tau of an AR(1) series with
    /// correlation time tau (lag-1 ~0.9, estimated low from 16 blocks) are flagged as
    /// correlated in most runs (0.76 with this seed) and their error bar is less than half
    /// the scatter of the run means (0.30); the same blocks of a white series are flagged in
    /// few runs (lag-1 > 0.5 is a 2.3 sigma excursion) and their error bar matches the
    /// scatter (0.978). Tolerances: the rms of 2000 means is known to 1.6%, the mean of 2000
    /// error bars to 0.5%; E[se] / sd = 0.98 (c4) for 16 independent blocks.
    #[test]
    fn the_block_error_is_checked_for_correlated_blocks() {
        let (tau, blocks, runs) = (25.0f64, 16usize, 2000usize);
        let mut rng = StreamRng::new(7, 1);
        for (per_block, phi) in [(6usize, (-1.0 / tau).exp()), (6, 0.0)] {
            let kick = (1.0 - phi * phi).sqrt();
            let (mut ms2, mut se_sum, mut flagged) = (0.0, 0.0, 0usize);
            for _ in 0..runs {
                let mut x = rng.gaussian();
                let mut bm = Vec::with_capacity(blocks);
                for _ in 0..blocks {
                    let mut s = 0.0;
                    for _ in 0..per_block {
                        x = phi * x + kick * rng.gaussian();
                        s += x;
                    }
                    bm.push(s / per_block as f64);
                }
                let (m, se, r1) = block_stats(&bm);
                ms2 += m * m;
                se_sum += se;
                // block time 2 (relax time 1): only the lag-1 check can fire
                flagged += usize::from(!block_warnings(blocks, 2.0, r1, 3.0, 1.0).is_empty());
            }
            let ratio = se_sum / runs as f64 / (ms2 / runs as f64).sqrt();
            let frac = flagged as f64 / runs as f64;
            if phi > 0.0 {
                assert!(ratio < 0.5, "correlated: se / scatter {ratio}");
                assert!(frac > 0.6, "correlated: flagged in {frac}");
            } else {
                assert!((0.93..1.03).contains(&ratio), "white: se / scatter {ratio}");
                assert!(frac < 0.04, "white: flagged in {frac}");
            }
        }
    }
}
