//! Wall-bounded DPD channels (walls at y = 0 and y = H with reflection in the wall frame, the
//! adaptive shear force and the tabulated pressure force): Couette (v = 0 / 5) and body-force
//! Poiseuille, Table 1 fluid, dt = 0.005.
//!
//! The adaptive shear force here uses the weight w(h) = (1 - h/r_c)^3 (`WEIGHT_POWER`), not the
//! paper's (1 - h/r_c)^4; everything else is the paper's (alpha = 1 with a decaying gain, v_est
//! linearly extrapolated from [0, 0.5] and [0.5, 1]). Why (numbers and commands in
//! docs/results.md, DPD wall-bounded channel): the stress the fluid can carry across a plane at
//! height y above a reflecting wall grows from 0 at the wall to the bulk value at y = r_c (for
//! the dissipative part of this fluid as 0.25, 0.48, 0.67, 0.81, 0.90 at y = 0.1 ... 0.5),
//! while (1 - h)^4 hands 1 - (1 - y)^5 of the wall stress (0.41, 0.67, 0.83, 0.92, 0.97) to
//! the particles below y. The forcing layer then needs a steeper gradient than the bulk and
//! lags it: with p = 4 the bin [0, 0.5] sits 0.069 below the bulk in Poiseuille flow (g = 0.3,
//! wall shear rate 2.09; mean of 8 seeds, sd 0.015), and the extrapolation (weights 1.5, -0.5)
//! turns that into a bulk offset of +0.055 (1.3% of u_max) with the wall bins below it: worst
//! bin 1.7-2.0% of u_max at T = 240. With p = 3 the wall bin lags by 0.026 (sd 0.004), the
//! residual lag and the linear extrapolation's own curvature error -b (y1 y2 - w^2/12) = -0.043
//! about cancel in v_est (bulk offset -0.006, sd 0.003; 12 seeds, T = 240), and the worst bin
//! (a wall bin) is 0.75-0.92% of u_max. p = 2 overshoots (the wall bin leads by 0.048, bulk
//! -0.117). At H = 12 / 16 the worst bin is 0.5-0.9% / 1.0% with p = 3, 1.75-2.0% / 1.6% with
//! p = 4 (the residual wall-bin lag grows with the wall shear rate: 0.5% of u_max at each H).
//! Moving the estimation layers out of the forcing layer instead (linear from [0.5, 1.5] with
//! the known curvature -g/nu, or quadratic from [0.5, 2]) makes the bulk right but leaves the
//! wall bin 0.07-0.08 behind and doubles the noise: worst 2.4-2.6% of u_max on average.
//!
//! Statistics: at T = 240 the block standard error of a bin mean is 0.005-0.021 (0.1-0.5% of
//! u_max; rms 1.7x the seed-to-seed sd of the bin means); the reference nu is measured to
//! 0.12%. The Poiseuille tolerance is built from both (see its test).

use dpd_solver::{DpdFluid, DpdRegion, DpdRegionSpec};
use particles::{AdaptiveShear, BodyForce, Face};

/// Kinematic viscosity of the Table 1 fluid at dt = 0.005 and its standard error, measured
/// by reverse Poiseuille at the channel's wall shear rate (2.09): `dpd-solver viscosity --fluid
/// table1 --g 0.4 --steps 120000 --blocks 10 --seed 7 --threads 1 --skip 0 --equil 4000`
/// (0.5743 +- 0.0007; an earlier run at g = 0.4 gave 0.5742 +- 0.0016, the then default
/// g = 0.1 run 0.5744 +- 0.0035).
const NU_TABLE1: f64 = 0.5743;
const NU_TABLE1_ERR: f64 = 0.0007;

/// Exponent p of the adaptive-shear weight w(h) = (1 - h/r_c)^p in these channels: 3, not the
/// paper's 4 (see the module docs: with 4 the forcing layer lags the hydrodynamic profile).
const WEIGHT_POWER: i32 = 3;

struct Profile {
    y: Vec<f64>,
    u: Vec<f64>,
    /// Standard error of `u`: the spread of the means over equal blocks / sqrt(blocks).
    se: Vec<f64>,
    density: Vec<f64>,
}

/// Mean u(y) and n(y) over bins of width dy during `steps` steps, with the standard error of
/// u from `blocks` equal blocks. (Blocks of 30 time units are 2.7 decay times of the slowest
/// channel mode; at T = 240 this SE, rms 0.013 over bins and seeds, is 1.7x the seed-to-seed
/// sd of the bin means, rms 0.0076: it does not understate the noise.)
fn profile(r: &mut DpdRegion, dy: f64, steps: usize, blocks: usize) -> Profile {
    let bx = r.sys.bx;
    let nb = (bx.len[1] / dy).round() as usize;
    let area = bx.len[0] * bx.len[2];
    let per = steps / blocks;
    let mut su = vec![vec![0.0; nb]; blocks];
    let mut c = vec![vec![0.0; nb]; blocks];
    for blk in 0..blocks {
        for _ in 0..per {
            r.step(1);
            let p = &r.sys.p;
            for i in 0..p.len() {
                let k = ((p.y[i] / dy) as usize).min(nb - 1);
                su[blk][k] += p.vx[i];
                c[blk][k] += 1.0;
            }
        }
    }
    let nbk = blocks as f64;
    let mut u = vec![0.0; nb];
    let mut se = vec![0.0; nb];
    let mut density = vec![0.0; nb];
    for k in 0..nb {
        let ub: Vec<f64> = (0..blocks).map(|b| su[b][k] / c[b][k]).collect();
        let ctot: f64 = (0..blocks).map(|b| c[b][k]).sum();
        u[k] = (0..blocks).map(|b| su[b][k]).sum::<f64>() / ctot;
        let m = ub.iter().sum::<f64>() / nbk;
        let var = ub.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (nbk - 1.0);
        se[k] = (var / nbk).sqrt();
        density[k] = ctot / ((per * blocks) as f64 * area * dy);
    }
    Profile {
        y: (0..nb).map(|k| (k as f64 + 0.5) * dy).collect(),
        u,
        se,
        density,
    }
}

fn channel(h: f64, v1: f64, seed: u64) -> DpdRegion {
    let mut spec = DpdRegionSpec::new(DpdFluid::table1(), [6.0, h, 8.0])
        .with_y_walls([0.0; 3], [v1, 0.0, 0.0]);
    spec.seed = seed;
    spec.threads = 2;
    for f in spec.faces.iter_mut() {
        let sh = f.shear.as_mut().unwrap();
        // paper's alpha = 1 with m = 100 steps, decaying gain (see AdaptiveShearParams)
        sh.alpha = 1.0;
        sh.m = 100;
        sh.gain_decay = Some(10.0);
        sh.alpha_min = 0.05;
        sh.weight_power = WEIGHT_POWER;
    }
    DpdRegion::new(spec).expect("region")
}

/// C_k settles: over the second half of the updates the mean dv_t is within 3 standard errors
/// of zero, and the mean C matches the stress balance `c_expected` to `rel_tol`.
fn check_settled(sh: &AdaptiveShear, c_expected: f64, rel_tol: f64, name: &str) {
    let hist = &sh.history;
    assert!(hist.len() >= 40, "{name}: only {} updates", hist.len());
    let tail = &hist[hist.len() / 2..];
    let n = tail.len() as f64;
    let dv: Vec<f64> = tail.iter().map(|(_, d)| d[0][0]).collect();
    let c: Vec<f64> = tail.iter().map(|(c, _)| c[0][0]).collect();
    let mdv = dv.iter().sum::<f64>() / n;
    let sdv = (dv.iter().map(|x| (x - mdv).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let mc = c.iter().sum::<f64>() / n;
    eprintln!("{name}: mean C {mc:.4} (expected {c_expected:.4}), mean dv {mdv:.4} sd {sdv:.4} over {n} updates");
    assert!(
        mdv.abs() < 3.0 * sdv / n.sqrt(),
        "{name}: dv_t not settled: {mdv} (sd {sdv})"
    );
    assert!(
        (mc - c_expected).abs() < rel_tol * c_expected.abs(),
        "{name}: C {mc} vs {c_expected}"
    );
}

/// The force integrates to C r_c / (p + 1) per unit density and area.
fn weight_integral() -> f64 {
    1.0 / (WEIGHT_POWER as f64 + 1.0)
}

#[test]
fn couette_channel_velocity_density_and_adaptive_force() {
    let h = 8.0;
    let vw = 5.0;
    let mut r = channel(h, vw, 3);
    for i in 0..r.sys.p.len() {
        r.sys.p.vx[i] += vw * r.sys.p.y[i] / h;
    }
    r.sys.invalidate_forces();
    r.step(3000);
    r.reset_window();
    let p = profile(&mut r, 0.5, 16000, 8);
    let n_mean = r.num_particles() as f64 / (6.0 * h * 8.0);
    let mut worst: f64 = 0.0;
    for k in 0..p.y.len() {
        let exact = vw * p.y[k] / h;
        eprintln!(
            "y {:5.2} u {:7.4} exact {:7.4} n {:6.3}",
            p.y[k], p.u[k], exact, p.density[k]
        );
        worst = worst.max((p.u[k] - exact).abs());
    }
    assert!(worst < 0.02 * vw, "max |u - exact| = {worst} > 2% of {vw}");
    for k in [0, 1, p.y.len() - 2, p.y.len() - 1] {
        assert!(
            (p.density[k] / n_mean - 1.0).abs() < 0.03,
            "density {} at y {}",
            p.density[k],
            p.y[k]
        );
    }
    // the sampling API over the same window: cells 6 x 1 centred on x = 3
    let pts: Vec<[f64; 2]> = (0..8).map(|k| [3.0, k as f64 + 0.5]).collect();
    r.sample_cell = [6.0, 1.0];
    for s in r.sample(&pts) {
        assert!((s.u - vw * s.y / h).abs() < 0.02 * vw, "sample {s:?}");
        assert!((s.density / n_mean - 1.0).abs() < 0.03, "sample {s:?}");
        assert!(
            (s.var_u - 1.0).abs() < 0.1 && (s.var_v - 1.0).abs() < 0.1,
            "sample {s:?}"
        );
        assert!(s.count > 100_000);
    }
    // stress balance: C n / (p + 1) = n nu du/dy  ->  C = (p + 1) nu vw / h (lower wall pulls
    // back)
    let c = NU_TABLE1 * vw / h / weight_integral();
    check_settled(r.shear(Face::YLo).unwrap(), -c, 0.1, "couette lower wall");
    check_settled(r.shear(Face::YHi).unwrap(), c, 0.1, "couette upper wall");
}

/// Body-force Poiseuille (g = 0.3, u_max = 4.18): density flat to 3% at the walls, C_k settled
/// at the momentum balance, and every 0.5-wide bin within the 2% goal of the bin-averaged
/// parabola up to the statistical uncertainty of the comparison:
/// |u_k - exact_k| < 0.02 u_max + 2 sigma_k, sigma_k^2 = se_k^2 + (exact_k dnu / nu)^2, with
/// se_k the run's block standard error of the bin mean and exact_k dnu / nu the reference's
/// (exact is proportional to 1/nu; dnu / nu = 0.12%). At T = 240 (8 blocks of 30, 2.7 decay
/// times of the slowest mode each) se_k is 0.010-0.020 (seed 4; rms over seeds 1.7x the
/// seed-to-seed sd of the bin means, 0.003-0.009 over 12 seeds), so sigma_k is 0.24-0.5% and
/// the tolerance 2.5-3.0% of u_max. The measured max |u - exact| is 0.75-0.92% of u_max over
/// 12 seeds (mean 0.83%, the wall bins 0.032 below the parabola; err / tol at most 0.35),
/// below the 2% goal itself; the paper's p = 4 gives 1.7-2.0% (4 seeds).
#[test]
fn poiseuille_channel_velocity_density_and_adaptive_force() {
    let h = 8.0;
    let g = 0.3;
    let mut r = channel(h, 0.0, 4);
    for i in 0..r.sys.p.len() {
        let y = r.sys.p.y[i];
        r.sys.p.vx[i] += g * y * (h - y) / (2.0 * NU_TABLE1);
    }
    r.set_body_force(BodyForce::Uniform([g, 0.0, 0.0]));
    // C starts at 0 and overshoots for ~30 updates; then the flow relaxes with tau = 11.3
    r.step(6000);
    let dy = 0.5;
    let p = profile(&mut r, dy, 48000, 8);
    let umax = g * h * h / (8.0 * NU_TABLE1);
    let n_mean = r.num_particles() as f64 / (6.0 * h * 8.0);
    let mut worst: f64 = 0.0;
    let mut fails = Vec::new();
    for k in 0..p.y.len() {
        let y = p.y[k];
        // the parabola averaged over the bin (the centre value minus dy^2/12 times g/(2 nu))
        let exact = g * (y * (h - y) - dy * dy / 12.0) / (2.0 * NU_TABLE1);
        let sigma = (p.se[k].powi(2) + (exact * NU_TABLE1_ERR / NU_TABLE1).powi(2)).sqrt();
        let tol = 0.02 * umax + 2.0 * sigma;
        let err = (p.u[k] - exact).abs();
        eprintln!(
            "y {:5.2} u {:7.4} exact {:7.4} se {:6.4} sigma {:6.4} tol {:6.4} n {:6.3}",
            y, p.u[k], exact, p.se[k], sigma, tol, p.density[k]
        );
        worst = worst.max(err);
        if err >= tol {
            fails.push((y, err, tol));
        }
    }
    eprintln!(
        "poiseuille: max |u - exact| = {worst:.4} = {:.2}% of u_max {umax:.3}",
        100.0 * worst / umax
    );
    assert!(
        fails.is_empty(),
        "bins outside 2% u_max + 2 sigma: {fails:?}"
    );
    for k in [0, 1, p.y.len() - 2, p.y.len() - 1] {
        assert!(
            (p.density[k] / n_mean - 1.0).abs() < 0.03,
            "density {} at y {}",
            p.density[k],
            p.y[k]
        );
    }
    // momentum balance: each wall takes half the body force, C n/(p+1) A = n g A h/2
    let c = g * h / 2.0 / weight_integral();
    check_settled(
        r.shear(Face::YLo).unwrap(),
        -c,
        0.05,
        "poiseuille lower wall",
    );
    check_settled(
        r.shear(Face::YHi).unwrap(),
        -c,
        0.05,
        "poiseuille upper wall",
    );
}

// ---- diagnostics: `channel_profile_fit` (numbers in docs/results.md, DPD channel) ----
fn env_or(k: &str, d: &str) -> String {
    std::env::var(k).unwrap_or_else(|_| d.to_string())
}

/// A numeric diagnostic setting; a bad value stops with the variable's name.
fn env_num<T: std::str::FromStr>(k: &str, d: &str) -> T {
    let v = env_or(k, d);
    v.parse()
        .unwrap_or_else(|_| panic!("{k}={v}: not a number (default {d})"))
}

/// Least squares: u_k = sum_j beta_j phi_j(k), by Gauss–Jordan on the normal equations.
#[allow(clippy::needless_range_loop)] // row operations read best with indices
fn lsq(phi: &[Vec<f64>], u: &[f64]) -> Vec<f64> {
    let m = phi.len();
    let mut a = vec![vec![0.0; m + 1]; m];
    for i in 0..m {
        for j in 0..m {
            a[i][j] = phi[i].iter().zip(&phi[j]).map(|(x, y)| x * y).sum();
        }
        a[i][m] = phi[i].iter().zip(u).map(|(x, y)| x * y).sum();
    }
    for c in 0..m {
        let p = a[c][c];
        for j in c..=m {
            a[c][j] /= p;
        }
        for r in 0..m {
            if r != c {
                let f = a[r][c];
                for j in c..=m {
                    a[r][j] -= f * a[c][j];
                }
            }
        }
    }
    (0..m).map(|i| a[i][m]).collect()
}

/// Profile, bulk fit u = g/(2 nu) y (H - y) + s + t (y - H/2) over 1 < y < H - 1 (bin-averaged
/// basis; s = g/(2 nu)(delta H + delta^2) gives the slip delta), C and dv_t statistics.
/// Environment: CHAN_H (channel width, 8), CHAN_KIND=pois|couette, CHAN_SEEDS=4,11, CHAN_STEPS (averaging), CHAN_EQ,
/// CHAN_DY, CHAN_G, CHAN_VW, CHAN_EXTRAP=lin|quad, CHAN_OFF, CHAN_W, CHAN_K0, CHAN_AMIN,
/// CHAN_CURV (u'' for the linear v_est: a number or `auto` = -g/nu), CHAN_WPOW (weight exponent).
/// Single-threaded.
#[test]
#[ignore = "diagnostic, prints only"]
fn channel_profile_fit() {
    let h: f64 = env_num("CHAN_H", "8");
    let kind = env_or("CHAN_KIND", "pois");
    let g: f64 = env_num("CHAN_G", "0.3");
    let vw: f64 = env_num("CHAN_VW", "5.0");
    let steps: usize = env_num("CHAN_STEPS", "16000");
    let eq: usize = env_num("CHAN_EQ", "6000");
    let dy: f64 = env_num("CHAN_DY", "0.5");
    for seed in env_or("CHAN_SEEDS", "4").split(',').map(|s| {
        s.parse::<u64>()
            .unwrap_or_else(|_| panic!("CHAN_SEEDS: {s} is not a seed"))
    }) {
        let mut spec = DpdRegionSpec::new(DpdFluid::table1(), [6.0, h, 8.0])
            .with_y_walls([0.0; 3], [if kind == "pois" { 0.0 } else { vw }, 0.0, 0.0]);
        spec.seed = seed;
        spec.threads = 1;
        for f in spec.faces.iter_mut() {
            let sh = f.shear.as_mut().unwrap();
            sh.alpha = 1.0;
            sh.m = 100;
            sh.gain_decay = Some(10.0);
            sh.alpha_min = 0.05;
            sh.gain_decay = Some(env_num("CHAN_K0", "10"));
            sh.alpha_min = env_num("CHAN_AMIN", "0.05");
            sh.layer_offset = env_num("CHAN_OFF", "0");
            sh.layer_width = env_num("CHAN_W", "0.5");
            sh.weight_power = env_num("CHAN_WPOW", &WEIGHT_POWER.to_string());
            if env_or("CHAN_EXTRAP", "lin") == "quad" {
                sh.extrapolation = particles::adaptive_shear::Extrapolation::Quadratic;
            }
            // CHAN_CURV: u'' for the linear v_est, "auto" = -g/nu (Poiseuille), default 0
            let curv = env_or("CHAN_CURV", "0");
            sh.curvature[0] = if curv == "auto" {
                if kind == "pois" {
                    -g / NU_TABLE1
                } else {
                    0.0
                }
            } else {
                env_num("CHAN_CURV", "0")
            };
        }
        let mut r = DpdRegion::new(spec).unwrap();
        for i in 0..r.sys.p.len() {
            let y = r.sys.p.y[i];
            r.sys.p.vx[i] += if kind == "pois" {
                g * y * (h - y) / (2.0 * NU_TABLE1)
            } else {
                vw * y / h
            };
        }
        if kind == "pois" {
            r.set_body_force(BodyForce::Uniform([g, 0.0, 0.0]));
        }
        r.sys.invalidate_forces();
        r.step(eq);
        let p = profile(&mut r, dy, steps, 8);
        let nb = p.y.len();
        // bulk fit over bins with 1 <= y <= H - 1, using bin-averaged basis functions
        let sel: Vec<usize> = (0..nb)
            .filter(|&k| p.y[k] > 1.0 && p.y[k] < h - 1.0)
            .collect();
        let us: Vec<f64> = sel.iter().map(|&k| p.u[k]).collect();
        let one: Vec<f64> = sel.iter().map(|_| 1.0).collect();
        let tilt: Vec<f64> = sel.iter().map(|&k| p.y[k] - h / 2.0).collect();
        if kind == "pois" {
            let par: Vec<f64> = sel
                .iter()
                .map(|&k| g * (p.y[k] * (h - p.y[k]) - dy * dy / 12.0) / 2.0)
                .collect();
            let b2 = lsq(&[par.clone(), one.clone()], &us);
            let b3 = lsq(&[par, one, tilt], &us);
            let nu2 = 1.0 / b2[0];
            let nu3 = 1.0 / b3[0];
            // s = g/(2 nu) (delta H + delta^2)
            let del = |nu: f64, s: f64| {
                let q = 2.0 * nu * s / g;
                (-h + (h * h + 4.0 * q).sqrt()) / 2.0
            };
            let umax = g * h * h / (8.0 * NU_TABLE1);
            let mut worst: f64 = 0.0;
            for k in 0..nb {
                let y = p.y[k];
                let ex = g * (y * (h - y) - dy * dy / 12.0) / (2.0 * NU_TABLE1);
                let exc = g * (y * (h - y)) / (2.0 * NU_TABLE1);
                worst = worst.max((p.u[k] - exc).abs());
                eprintln!(
                    "seed {seed} y {y:6.3} u {:8.4} exact_binavg {ex:8.4} diff {:8.4} n {:6.3} se {:7.4}",
                    p.u[k],
                    p.u[k] - ex,
                    p.density[k],
                    p.se[k]
                );
            }
            let shl = r.shear(Face::YLo).unwrap();
            let shh = r.shear(Face::YHi).unwrap();
            for (nm, sh) in [("lo", shl), ("hi", shh)] {
                let t = &sh.history[sh.history.len() / 2..];
                let n = t.len() as f64;
                let c: Vec<f64> = t.iter().map(|(c, _)| c[0][0]).collect();
                let d: Vec<f64> = t.iter().map(|(_, d)| d[0][0]).collect();
                let mc = c.iter().sum::<f64>() / n;
                let sc = (c.iter().map(|x| (x - mc).powi(2)).sum::<f64>() / n).sqrt();
                let md = d.iter().sum::<f64>() / n;
                let sd = (d.iter().map(|x| (x - md).powi(2)).sum::<f64>() / n).sqrt();
                eprintln!(
                    "CSTAT seed {seed} {nm}: C {mc:.3} sd {sc:.3} dv {md:.4} sd {sd:.3} n {n}"
                );
            }
            let bulk_worst = (0..nb)
                .filter(|&k| p.y[k] > 0.5 && p.y[k] < h - 0.5)
                .map(|k| {
                    (p.u[k] - g * (p.y[k] * (h - p.y[k]) - dy * dy / 12.0) / (2.0 * NU_TABLE1))
                        .abs()
                })
                .fold(0.0, f64::max);
            eprintln!(
                "BULKWORST seed {seed}: {:.2}%",
                100.0 * bulk_worst / (g * h * h / (8.0 * NU_TABLE1))
            );
            // the test's measure: every bin against the bin-averaged parabola
            let test_worst = (0..nb)
                .map(|k| {
                    (p.u[k] - g * (p.y[k] * (h - p.y[k]) - dy * dy / 12.0) / (2.0 * NU_TABLE1))
                        .abs()
                })
                .fold(0.0, f64::max);
            // and the test's tolerance 0.02 u_max + 2 sigma_k (worst ratio err / tol)
            let ratio = (0..nb)
                .map(|k| {
                    let ex = g * (p.y[k] * (h - p.y[k]) - dy * dy / 12.0) / (2.0 * NU_TABLE1);
                    let sig = (p.se[k].powi(2) + (ex * NU_TABLE1_ERR / NU_TABLE1).powi(2)).sqrt();
                    (p.u[k] - ex).abs() / (0.02 * umax + 2.0 * sig)
                })
                .fold(0.0, f64::max);
            let se_max = p.se.iter().cloned().fold(0.0, f64::max);
            // bulk offset (nu fixed) and the wall bins relative to it
            let diff = |k: usize| {
                p.u[k] - g * (p.y[k] * (h - p.y[k]) - dy * dy / 12.0) / (2.0 * NU_TABLE1)
            };
            let bulk = sel.iter().map(|&k| diff(k)).sum::<f64>() / sel.len() as f64;
            eprintln!(
                "OFFSET seed {seed}: bulk {bulk:+.4} wall bins - bulk {:+.4}",
                0.5 * (diff(0) + diff(nb - 1)) - bulk
            );
            eprintln!(
                "TESTWORST seed {seed}: {:.2}% | max se {:.2}% | worst err/tol {ratio:.3}",
                100.0 * test_worst / umax,
                100.0 * se_max / umax
            );
            eprintln!(
                "FIT seed {seed}: 2p nu {nu2:.4} s {:.4} delta {:.4} | 3p nu {nu3:.4} s {:.4} delta {:.4} tilt {:.5} | worst {:.2}% | C {:.3} {:.3}",
                b2[1], del(nu2, b2[1]), b3[1], del(nu3, b3[1]), b3[2], 100.0 * worst / umax, shl.c[0][0], shh.c[0][0]
            );
        } else {
            let lin: Vec<f64> = sel.iter().map(|&k| p.y[k]).collect();
            let b = lsq(&[lin, one], &us);
            let mut worst: f64 = 0.0;
            for k in 0..nb {
                let ex = vw * p.y[k] / h;
                worst = worst.max((p.u[k] - ex).abs());
                eprintln!(
                    "seed {seed} y {:6.3} u {:8.4} exact {ex:8.4} diff {:8.4} n {:6.3}",
                    p.y[k],
                    p.u[k],
                    p.u[k] - ex,
                    p.density[k]
                );
            }
            // zero crossings of the bulk line -> slip lengths
            let d0 = b[1] / b[0];
            let d1 = (vw - b[1]) / b[0] - h;
            eprintln!("FIT seed {seed}: slope {:.5} (exact {:.5}) intercept {:.4} slip lo {:.4} hi {:.4} worst {:.2}%", b[0], vw / h, b[1], d0, d1, 100.0 * worst / vw);
        }
    }
}
