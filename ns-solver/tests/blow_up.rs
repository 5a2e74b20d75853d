//! Hard cases of the NS solver (issue 15 item 1): the lid-driven cavity at Re = 10 000 on 64²
//! cells, where only the advective CFL number limits dt (the viscous term is implicit). Within
//! the limit the run stays finite; past it the solver stops with the blow-up named as such (the
//! field, the step, the CFL number and a smaller dt), never with a bare "solve did not converge"
//! on a NaN residual.

mod common;

use ns_solver::NsError;

/// Re = 10⁴, dt = 0.004 on h = 1/64: lid CFL 0.26, inside the ≈ 0.8 the scheme was found
/// stable to; 1250 steps (5 time units, the lid's eddy spun up) stay finite.
#[test]
fn re_10000_within_the_cfl_limit_stays_finite() {
    let mut s = common::cavity(64, 1.0e4, 0.004);
    s.advance(1250).expect("stable within the CFL limit");
    assert!(s.cfl() < 0.8, "CFL {}", s.cfl());
    assert!(s.max_divergence() < 1e-8);
}

/// The same at dt = 0.02: lid CFL 1.28. The field blows up; the error says so, with the CFL
/// number above 1 and a dt below the one used.
#[test]
fn re_10000_past_the_cfl_limit_stops_naming_the_blow_up() {
    let mut s = common::cavity(64, 1.0e4, 0.02);
    let e = s.advance(2000).expect_err("CFL 1.28 must blow up");
    match &e {
        NsError::NonFinite {
            cfl, suggested_dt, ..
        } => {
            assert!(*cfl > 1.0, "{e}");
            assert!(*suggested_dt < 0.02, "{e}");
        }
        other => panic!("expected NonFinite, got: {other}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("CFL") && msg.contains("reduce dt"), "{msg}");
}
