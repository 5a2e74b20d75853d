//! Lid-driven cavity at Re = 100 on 128² against Ghia, Ghia & Shin (1982), Tables I and II
//! (read at test time from `reference/ghia1982/`), and the long Re = 1000 run on 256²
//! against Botella & Peyret (1998) (`#[ignore]`: several tens of minutes on 2 cores).

mod common;

use std::time::Instant;

/// Runs to steady state and returns (final rate, estimated distance to the steady state).
/// The rate r is max |Δu| per unit time over 1-time-unit windows; the flow approaches its
/// steady state like e^{−λt}, so the remaining distance is r/λ, with λ measured from the last
/// two rates.
fn to_steady(s: &mut ns_solver::NsSolver, rate: f64, t_max: f64) -> (f64, f64) {
    let mut rates = Vec::new();
    loop {
        let t_next = s.time() + 1.0;
        let r = common::run_to_steady(s, 0.0, 1.0, t_next);
        rates.push(r);
        if (r < rate && rates.len() >= 2) || s.time() >= t_max {
            break;
        }
    }
    let n = rates.len();
    let lambda = (rates[n - 2] / rates[n - 1]).ln().max(1e-3);
    (rates[n - 1], rates[n - 1] / lambda)
}

/// Tolerance 0.01 (the brief's): the 2nd-order MAC error at 128² is ~1e-3, but Ghia's tables
/// are themselves off the converged solution by up to ~0.008 (e.g. their v_min −0.2453 at
/// x = 0.8047 against −0.2538 from converged spectral/fine-grid solutions), so 0.01 is what a
/// correct 2nd-order solver can promise. The steady state is judged by r/λ < 1e-3 (a tenth of
/// the tolerance).
#[test]
fn cavity_re100_matches_ghia() {
    let n = 128;
    let mut s = common::cavity(n, 100.0, 0.6 / n as f64);
    let t0 = Instant::now();
    let (r, distance) = to_steady(&mut s, 1e-4, 60.0);
    let wall = t0.elapsed().as_secs_f64();
    let u = common::read_columns(
        "ghia1982/ghia1982_Re100_u_vertical_centerline.csv",
        &["y_exact", "u"],
    );
    let v = common::read_columns(
        "ghia1982/ghia1982_Re100_v_horizontal_centerline.csv",
        &["x_exact", "v"],
    );
    let (eu, ev) = common::centreline_errors(&s, &u[0], &u[1], &v[0], &v[1]);
    println!(
        "Re=100 128^2: t={:.1} steps={} rate={r:.1e} distance={distance:.1e} wall={wall:.1}s max|du|={eu:.4} max|dv|={ev:.4}",
        s.time(),
        s.steps()
    );
    assert!(distance < 1e-3, "not steady: estimated distance {distance}");
    assert!(eu <= 0.01, "max |u - u_Ghia| = {eu}");
    assert!(ev <= 0.01, "max |v - v_Ghia| = {ev}");
    assert!(s.max_divergence() / n as f64 <= 1e-8);
}

/// Botella & Peyret's Chebyshev solution is accurate to ~1e-6, so the difference is the MAC
/// discretisation error, O(h²). Bound 0.02 along both centrelines (the brief's); measured
/// 0.0023 (u) and 0.0027 (v) at 256², largest in the thin lid and side-wall layers.
#[test]
#[ignore = "long: ~15 min on 2 cores (t = 47, 30 000 steps); run with --ignored or the cavity example"]
fn cavity_re1000_matches_botella_peyret() {
    let n = 256;
    let mut s = common::cavity(n, 1000.0, 0.4 / n as f64);
    let t0 = Instant::now();
    let (r, distance) = to_steady(&mut s, 1e-4, 300.0);
    let u = common::read_columns(
        "botella-peyret1998/bp1998_Re1000_vertical_centerline.csv",
        &["y", "u"],
    );
    let v = common::read_columns(
        "botella-peyret1998/bp1998_Re1000_horizontal_centerline.csv",
        &["x", "v"],
    );
    let (eu, ev) = common::centreline_errors(&s, &u[0], &u[1], &v[0], &v[1]);
    println!(
        "Re=1000 256^2: t={:.1} steps={} rate={r:.1e} distance={distance:.1e} wall={:.0}s max|du|={eu:.4} max|dv|={ev:.4}",
        s.time(),
        s.steps(),
        t0.elapsed().as_secs_f64()
    );
    assert!(distance < 2e-3, "not steady: estimated distance {distance}");
    assert!(eu <= 0.02 && ev <= 0.02, "max |du| = {eu}, max |dv| = {ev}");
}
