//! Open coupled sides of an MD region (Table 1 LJ fluid, dt 0.005) with USHER insertion,
//! driven through its `proto::Solver` impl without the coupler: the open-box flow tests every
//! particle solver passes (`particles::cli::open_box`: plug flow through the box, plane
//! stagnation flow on all four sides, reproducibility across threads), plus the USHER counters
//! (docs/boundaries.md).

use md_solver::MdFluid;
use particles::cli::open_box;
use particles::OpenBoundaryReport;

/// USHER placed every insertion it was asked for or counted it as failed, and failed rarely
/// (below 5% of the attempts, the bound of `usher.rs`'s insertion test).
fn check_usher(rep: &OpenBoundaryReport) {
    let u = rep.placement.expect("USHER counters");
    eprintln!(
        "USHER: {} attempts, {} failures, {:.1} iterations and {:.2} restarts per attempt",
        u.attempts,
        u.failures,
        u.iterations as f64 / u.attempts.max(1) as f64,
        u.restarts as f64 / u.attempts.max(1) as f64
    );
    assert_eq!(u.attempts, rep.inserted + rep.failed_insertions);
    assert_eq!(u.failures, rep.failed_insertions);
    assert!(u.attempts > 0);
    assert!((u.failures as f64) < 0.05 * u.attempts as f64, "{u:?}");
}

/// Plug flow u = (U, 0), U = 0.5, in at the left, out at the right, y periodic (the density
/// checked clear of the insertion layers).
#[test]
fn md_plug_flow_through_left_and_right() {
    let rep = open_box::assert_plug_flow::<MdFluid>("md", false);
    check_usher(&rep);
}

/// A high insertion flux (issue 15's stability suite): the plug flow at U = 2, four times the
/// flux above. A known limitation, not met (docs/stability.md): the LJ inflow is compressed
/// and USHER fails on about half of its attempts (measured: n 3.73 at the inflow side falling
/// to 2.26 at the outflow, u 1.51 → 2.21, 14 013 failures in 27 049 attempts; at U = 1 already
/// u 0.95 ± 0.01 at 1.75 from the side). The run's health reports the failed insertions
/// (`health.insertion_failures`). Reproduce with `cargo test --release -p md-solver --test
/// open_boundaries -- --ignored --nocapture`.
#[test]
#[ignore = "known limitation: MD open sides at U = 2 (docs/stability.md)"]
fn md_plug_flow_at_a_high_insertion_flux() {
    let rep = open_box::assert_plug_flow_at::<MdFluid>("md", false, 2.0);
    check_usher(&rep);
}

/// Plane stagnation flow u = (a x, -a y), a = 0.1, on all four coupled sides of [-4, 4]².
#[test]
fn md_stagnation_flow_on_four_sides() {
    let rep = open_box::assert_stagnation_flow::<MdFluid>("md");
    check_usher(&rep);
}

/// The MD open box [-3, 3]² with USHER gives the same bits on 1 and 2 threads for a seed
/// (200 steps).
#[test]
fn md_open_box_is_reproducible_across_threads() {
    open_box::assert_open_box_reproducible::<MdFluid>("md", 3.0, 200);
}
