//! Fluctuation–dissipation: the DPD thermostat (k = 1) holds k_BT within 1% for both MD
//! presets at dt = 0.005. Also force-law checks of the LJ pair force.

use md_solver::{MdFluid, MdRegion, MdRegionSpec};
use particles::cli::testing::block_temperature;
use particles::RegionFluid;
use particles::{PairForce, PairNoise};

/// Mean kinetic temperature over `steps` steps after `equil` steps (seed 7, 2 threads), and
/// its standard error from 20 blocks.
fn temperature(fluid: MdFluid, box_len: [f64; 3], equil: usize, steps: usize) -> (f64, f64) {
    let mut spec = MdRegionSpec::new(fluid, box_len);
    spec.seed = 7;
    spec.threads = 2;
    let mut r = MdRegion::new(spec).unwrap();
    block_temperature(&mut r, equil, steps)
}

/// Table 1: 1536 particles, per-step relative sd of T sqrt(2/(3N)) = 0.021. The kinetic
/// energy of the LJ fluid stays correlated (exchange with the potential energy): 3-time-unit
/// block means scatter by 1.0-1.5% (measured over 16 seeds), so 20 blocks (12000 steps, 60
/// time units) give a standard error of ~0.25-0.35%. Table 2: 1037 particles (sd 0.025), same
/// run. The test asserts that the measured standard error is below 0.4% of k_BT (the estimate
/// from 20 blocks itself scatters by 1/sqrt(38) = 16%), so that the 1% tolerance is at least
/// 2.5 and typically 3-4 standard errors.
#[test]
fn temperature_within_one_percent_for_both_presets() {
    for (fluid, box_len) in [
        (MdFluid::table1(), [8.0, 8.0, 8.0]),
        (MdFluid::table2(), [12.0, 12.0, 12.0]),
    ] {
        let name = fluid.name.clone();
        let kbt = fluid.kbt;
        let (t, se) = temperature(fluid, box_len, 400, 12000);
        eprintln!("{name}: kBT = {t:.5} +- {se:.5} (target {kbt})");
        assert!(se < 0.004 * kbt, "{name}: standard error {se} too large");
        assert!((t / kbt - 1.0).abs() < 0.01, "{name}: kBT = {t} +- {se}");
    }
}

/// F = -dU/dr (central differences, relative 1e-6), antisymmetry of the full pair force with
/// the thermostat, the LJ minimum at 2^(1/6) sigma, and continuity of the cap.
#[test]
fn lj_force_law() {
    for fl in [MdFluid::table1(), MdFluid::table2()] {
        let lj = fl.force();
        let s = fl.sigma_lj;
        let mut r = 0.7 * s;
        while r < fl.rc {
            let h = 1e-6 * r;
            let du = (lj.energy((r + h) * (r + h)) - lj.energy((r - h) * (r - h))) / (2.0 * h);
            let f = lj.conservative_f_over_r(r * r) * r;
            assert!(
                (f + du).abs() < 1e-6 * f.abs().max(1e-3),
                "{}: F {f} vs -dU/dr {} at r {r}",
                fl.name,
                -du
            );
            r += 0.013 * s;
        }
        let rm = 2f64.powf(1.0 / 6.0) * s;
        assert!(lj.conservative_f_over_r(rm * rm).abs() < 1e-12);
        assert!((lj.energy(rm * rm) + fl.epsilon).abs() < 1e-12);
        // cap: continuous at 0.8 sigma
        let rc = 0.8 * s;
        let (a, b) = (rc * (1.0 - 1e-9), rc * (1.0 + 1e-9));
        let fa = lj.conservative_f_over_r(a * a) * a;
        let fb = lj.conservative_f_over_r(b * b) * b;
        assert!((fa - fb).abs() < 1e-6 * fa.abs());
        // antisymmetry with the thermostat (same noise key both ways)
        let dr = [0.3 * s, -0.5 * s, 0.6 * s];
        let dv = [0.2, 0.7, -1.1];
        let r2: f64 = dr.iter().map(|x| x * x).sum();
        let nz = PairNoise::new(3, 9, 4, 17);
        let nz2 = PairNoise::new(3, 9, 17, 4);
        let f1 = lj.pair(r2, dr, dv, nz, 0.005f64.sqrt()).f_over_r;
        let f2 = lj
            .pair(r2, dr.map(|x| -x), dv.map(|x| -x), nz2, 0.005f64.sqrt())
            .f_over_r;
        // F_i = f_over_r * dr: F_j = f2 * (-dr) = -F_i iff f2 == f1
        assert_eq!(f1, f2);
    }
}

/// The dissipation weight per particle S = Σ_j ω_D(r_ij) of the Table 1 LJ fluid's k = 1
/// thermostat (docs/health.md, "Why the MD region runs warm"): printed with the ideal-gas
/// value of the same weight and with that of the Table 1 DPD fluid's k = 0.221. A measurement:
/// `cargo test --release -p md-solver --test thermostat -- --ignored --nocapture`.
#[test]
#[ignore]
fn dissipation_weight_of_the_lj_fluid() {
    use particles::cli::testing::{dissipation_weight, ideal_dissipation_weight};
    let f = MdFluid::table1();
    let (n, rc) = (f.density, f.rc);
    let mut spec = MdRegionSpec::new(f, [8.0, 8.0, 8.0]);
    spec.seed = 7;
    spec.threads = 2;
    let mut r = MdRegion::new(spec).unwrap();
    let (s, se) = dissipation_weight(&mut r, rc, 1.0, 2000, 20, 100);
    let ideal = ideal_dissipation_weight(n, rc, 1.0);
    eprintln!(
        "MD table1, k = 1: S = {s:.4} ± {se:.4}, ideal gas {ideal:.4} (ratio {:.3}); ideal gas at k = 0.221: {:.4}",
        s / ideal,
        ideal_dissipation_weight(n, rc, 0.221)
    );
    // within 0.8 σ_LJ the Boltzmann factor is below 3e-6 (43 ε at k_BT = 3.3 ε), which takes
    // 46% of the ideal-gas weight of k = 1 away; the first shell cannot make it all up
    assert!(
        s.is_finite() && s > 0.0 && s < ideal,
        "S = {s}, ideal {ideal}"
    );
}
