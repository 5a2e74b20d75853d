//! Open coupled sides of an MD region (Table 1 LJ fluid, dt 0.005) with USHER insertion,
//! driven through its `proto::Solver` impl without the coupler: plug flow through the box
//! (in at the left, out at the right) and plane stagnation flow u = (a x, -a y) on all four
//! sides, as the DPD tests in `dpd-solver/tests/open_boundaries.rs` (docs/boundaries.md).
//!
//! Statistical error of a probe: the larger of the prediction of Eqs. (1)–(2) of the paper
//! (N_c T / (2 τ_v) independent samples of variance k_BT, τ_v = 0.45 as the cases use for this
//! fluid) and the spread of 20 window means of 5 time units; each error is bounded by 4 of
//! them. Velocities are probed outside the insertion layers (0.5 r_c next to each face).

use md_solver::{LjForce, MdFluid};
use particles::cli::open_box::{self, measure, pending_bound, OpenBox, Side};
use particles::coupled::CoupledParticles;
use particles::OpenBoundaryReport;
use proto::Solver;

const TAU_V: f64 = 0.45;
const DT: f64 = 0.005;
const DENSITY: f64 = 3.0;
const DEPTH: f64 = 4.0;

fn open_box(x: [f64; 2], y: [f64; 2], sides: [Side; 4], cell: [f64; 2], seed: u64) -> OpenBox {
    OpenBox {
        solver: "md",
        fluid: "table1",
        dt: DT,
        x,
        y,
        sides,
        cell,
        depth: DEPTH,
        seed,
        bin_width: 1.0,
        correct: true,
        threads: 1,
    }
}

fn se_predicted(cell: [f64; 2], time: f64) -> f64 {
    open_box::se_predicted(1.0, DENSITY, cell[0] * cell[1] * DEPTH, time, TAU_V)
}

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

/// Plug flow u = (U, 0), U = 0.5, in at the left, out at the right, y periodic.
#[test]
fn md_plug_flow_through_left_and_right() {
    let u0 = 0.5;
    let cell = [1.0, 5.0];
    let sides = [Side::Coupled, Side::Coupled, Side::Periodic, Side::Periodic];
    let c = open_box([0.0, 10.0], [0.0, 5.0], sides, cell, 3).case();
    let mut r: CoupledParticles<LjForce> = OpenBox::region::<MdFluid>(&c);
    open_box::impose(&mut r, &c, |_, _| [u0, 0.0]);
    let n0 = r.particles();
    let (settle, windows, steps) = (2000, 20, 1000);
    r.advance(settle).unwrap();
    let pts: Vec<[f64; 2]> = (0..20).map(|i| [0.25 + 0.5 * i as f64, 2.5]).collect();
    let m = measure(&mut r, &pts, windows, steps);
    let se0 = se_predicted(cell, (windows as u64 * steps) as f64 * DT);
    for (k, &[x, _]) in pts.iter().enumerate() {
        eprintln!(
            "x {x:.2}: u {:.4} ± {:.4}  v {:.4} ± {:.4}  n {:.4}",
            m.u[k], m.se_u[k], m.v[k], m.se_v[k], m.n[k]
        );
        if !(1.0..=9.0).contains(&x) {
            continue;
        }
        // the uniformity goal (±3%)
        assert!(
            (m.n[k] / DENSITY - 1.0).abs() < 0.03,
            "density {} at x = {x}",
            m.n[k]
        );
        let tol = |se: f64| 4.0 * se.max(se0);
        assert!(
            (m.u[k] - u0).abs() < tol(m.se_u[k]),
            "u {} at x = {x}",
            m.u[k]
        );
        assert!(m.v[k].abs() < tol(m.se_v[k]), "v {} at x = {x}", m.v[k]);
    }
    let rep = r.open_boundary_report();
    eprintln!("{rep:?}");
    assert_eq!(r.particles(), n0);
    assert_eq!(rep.inserted, rep.deleted);
    check_usher(&rep);
    let total = settle + windows as u64 * steps;
    assert!(
        (rep.pending.abs() as f64) < pending_bound(10, total),
        "{rep:?}"
    );
    // a failed insertion leaves its particle in place: the count falls short by at most that
    let mu = DENSITY * u0 * 5.0 * DEPTH * total as f64 * DT;
    let tol = pending_bound(10, total) + 4.0 * mu.sqrt() + rep.failed_insertions as f64;
    assert!(
        (rep.net_in[0] as f64 - mu).abs() < tol,
        "{rep:?}, expected {mu}"
    );
}

/// Plane stagnation flow u = (a x, -a y), a = 0.1, on all four coupled sides of [-4, 4]².
#[test]
fn md_stagnation_flow_on_four_sides() {
    let a = 0.1;
    let cell = [1.5, 1.5];
    let c = open_box([-4.0, 4.0], [-4.0, 4.0], [Side::Coupled; 4], cell, 5).case();
    let mut r: CoupledParticles<LjForce> = OpenBox::region::<MdFluid>(&c);
    open_box::impose(&mut r, &c, |x, y| [a * x, -a * y]);
    let (settle, windows, steps) = (2000, 20, 1000);
    r.advance(settle).unwrap();
    let s = [-2.5, -1.25, 0.0, 1.25, 2.5];
    let pts: Vec<[f64; 2]> = s
        .iter()
        .flat_map(|&x| s.iter().map(move |&y| [x, y]))
        .collect();
    let m = measure(&mut r, &pts, windows, steps);
    let se0 = se_predicted(cell, (windows as u64 * steps) as f64 * DT);
    for (k, &[x, y]) in pts.iter().enumerate() {
        let (ue, ve) = (a * x, -a * y);
        eprintln!(
            "({x:5.2},{y:5.2}): u {:.4} ({ue:.3}) ± {:.4}  v {:.4} ({ve:.3}) ± {:.4}  n {:.4}",
            m.u[k], m.se_u[k], m.v[k], m.se_v[k], m.n[k]
        );
        let tol = |se: f64| 4.0 * se.max(se0);
        assert!(
            (m.u[k] - ue).abs() < tol(m.se_u[k]),
            "u {} at ({x}, {y})",
            m.u[k]
        );
        assert!(
            (m.v[k] - ve).abs() < tol(m.se_v[k]),
            "v {} at ({x}, {y})",
            m.v[k]
        );
        assert!(
            (m.n[k] / DENSITY - 1.0).abs() < 0.03,
            "density {} at ({x}, {y})",
            m.n[k]
        );
    }
    let rep = r.open_boundary_report();
    eprintln!("{rep:?}");
    assert_eq!(rep.particles, rep.initial_particles);
    check_usher(&rep);
    let total = settle + windows as u64 * steps;
    let bins = 32;
    assert!(
        (rep.pending.abs() as f64) < pending_bound(bins, total),
        "{rep:?}"
    );
    let mu = DENSITY * a * 4.0 * 8.0 * DEPTH * total as f64 * DT;
    let tol = pending_bound(bins, total) + 4.0 * mu.sqrt() + rep.failed_insertions as f64;
    for (slot, sign) in [(0, -1.0), (1, -1.0), (2, 1.0), (3, 1.0)] {
        let q = rep.net_in[slot] as f64;
        assert!(
            (q - sign * mu).abs() < tol,
            "face {slot}: {q}, expected {}",
            sign * mu
        );
    }
}

/// The MD open box with USHER gives the same bits on 1 and 2 threads for a seed.
#[test]
fn md_open_box_is_reproducible_across_threads() {
    particles::cli::testing::assert_reproducible(|threads, seed| {
        let mut spec = open_box(
            [-3.0, 3.0],
            [-3.0, 3.0],
            [Side::Coupled; 4],
            [1.5, 1.5],
            seed,
        );
        spec.threads = threads;
        let c = spec.case();
        let mut r: CoupledParticles<LjForce> = OpenBox::region::<MdFluid>(&c);
        open_box::impose(&mut r, &c, |x, y| [0.1 * x, -0.1 * y]);
        r.advance(200).unwrap();
        let rep = r.open_boundary_report();
        assert!(rep.inserted > 0);
        (particles::cli::testing::state_bits(r.system()), rep)
    });
}
