//! Fluctuation–dissipation: the DPD thermostat holds k_BT = 1 within 1% at dt = 0.005 and 0.01
//! (Groot–Warren, lambda = 0.5), for both weight exponents. Also force-law checks.

use dpd_solver::{DpdFluid, DpdRegion, DpdRegionSpec};
use particles::cli::testing::block_temperature;
use particles::RegionFluid;
use particles::{PairForce, PairNoise};

/// Mean kinetic temperature over `steps` steps (after 400 equilibration steps, 2 threads) and
/// its standard error from 20 blocks.
fn temperature(fluid: DpdFluid, dt: f64, steps: usize, seed: u64) -> (f64, f64) {
    let mut spec = DpdRegionSpec::new(fluid, [8.0, 8.0, 8.0]);
    spec.dt = dt;
    spec.seed = seed;
    spec.threads = 2;
    let mut r = DpdRegion::new(spec).unwrap();
    block_temperature(&mut r, 400, steps)
}

/// 1536 particles: per-step sd of T is sqrt(2/(3N)) = 0.021 and the kinetic-energy
/// correlation time is ~0.05, so 2500 steps give a standard error of ~0.002 (measured: mean
/// 0.0021 over 8 seeds of each case). A 20-block estimate of it scatters by 1/sqrt(2 * 19) = 16%,
/// so the test asserts it below 0.0021 (1 + 3 * 0.16) = 0.0032 (a 10-block bound of 0.0025
/// failed for ~1 seed in 6, old and new force loops alike); 1% is then >= 3 standard errors.
/// Measured over seeds 1-8: k_BT - 1 = +0.2..0.5% (dt 0.005 and 0.01), the same with the
/// colour-pass and the halo force loops.
#[test]
fn temperature_within_one_percent_at_dt_0005_and_001() {
    for (fluid, dt, steps) in [
        (DpdFluid::table1(), 0.005, 2500),
        (DpdFluid::table1(), 0.01, 1500),
        (DpdFluid::table2(), 0.01, 1500),
    ] {
        let name = fluid.name.clone();
        let (t, se) = temperature(fluid, dt, steps, 7);
        eprintln!("{name} dt {dt}: kBT = {t:.5} +- {se:.5}");
        assert!(
            se < 0.0032,
            "{name} dt {dt}: standard error {se} too large for a 1% test"
        );
        assert!((t - 1.0).abs() < 0.01, "{name} dt {dt}: kBT = {t} +- {se}");
    }
}

#[test]
fn dpd_force_law_matches_equations_8_to_11() {
    let f = DpdFluid::table1().force();
    let dt: f64 = 0.005;
    let r = 0.6f64;
    let dr = [r, 0.0, 0.0];
    let dv = [-0.4, 0.7, 0.0];
    let noise = PairNoise::new(1, 2, 3, 4);
    let out = f.pair(r * r, dr, dv, noise, dt.sqrt());
    let s: f64 = 1.0 - r;
    let wr = s.powf(0.221);
    let expect = 25.0 * s - 4.5 * wr * wr * (-0.4) + 3.0 * wr * noise.xi() / dt.sqrt();
    assert!((out.f_over_r * r - expect).abs() < 1e-11 * expect.abs().max(1.0));
    assert!((out.virial - 25.0 * s * r).abs() < 1e-12);
    // Table 2 uses the k = 1/4 fast path: same value as powf
    let f2 = DpdFluid::table2().force();
    assert!((f2.omega_r(0.3) - 0.3f64.powf(0.25)).abs() < 1e-15);
    assert!((f.omega_r(0.3) - 0.3f64.powf(0.221)).abs() < 1e-14);
    // the polynomial pow used for k = 0.221 over the whole range of s
    for i in 1..=100_000 {
        let s = i as f64 / 100_000.0;
        for k in [0.221, 0.1, 0.5, 1.7] {
            let a = dpd_solver::fluid::pow_unit(s, k);
            let b = s.powf(k);
            assert!(
                (a - b).abs() <= 1e-12 * b,
                "pow_unit({s}, {k}) = {a} vs {b}"
            );
        }
    }
    assert!(dpd_solver::fluid::pow_unit(1e-300, 0.221) > 0.0);
    assert_eq!(dpd_solver::fluid::pow_unit(1.0, 0.221), 1.0);
    // fluctuation–dissipation is enforced on the parameters
    let mut bad = DpdFluid::table1();
    bad.sigma = 2.0;
    assert!(bad.validate().is_err());
    assert!(DpdFluid::table1().validate().is_ok());
}

/// The dissipation weight per particle S = Σ_j ω_D(r_ij) of the Table 1 DPD fluid's k = 0.221
/// thermostat (docs/health.md, "Why the MD region runs warm"), with the ideal-gas value. A
/// measurement: `cargo test --release -p dpd-solver --test thermostat -- --ignored --nocapture`.
#[test]
#[ignore]
fn dissipation_weight_of_the_dpd_fluid() {
    use particles::cli::testing::{dissipation_weight, ideal_dissipation_weight};
    let f = DpdFluid::table1();
    let (n, rc, k) = (f.density, f.rc, f.k);
    let mut spec = DpdRegionSpec::new(f, [8.0, 8.0, 8.0]);
    spec.seed = 7;
    spec.threads = 2;
    let mut r = DpdRegion::new(spec).unwrap();
    let (s, se) = dissipation_weight(&mut r, rc, k, 2000, 20, 100);
    let ideal = ideal_dissipation_weight(n, rc, k);
    eprintln!(
        "DPD table1, k = {k}: S = {s:.4} ± {se:.4}, ideal gas {ideal:.4} (ratio {:.3})",
        s / ideal
    );
    assert!(s.is_finite() && s > 0.0);
}
