//! Open coupled sides of a DPD region (Table 1 fluid, dt 0.005), driven through its
//! `proto::Solver` impl without the coupler: plug flow through the box (inflow left, outflow
//! right), plane stagnation flow u = (a x, -a y) on all four sides (an exact Navier–Stokes
//! solution with normal and tangential components and four corners), and the mass-flux
//! correction.
//!
//! Statistical error of a probe (Eqs. 1–2 of the paper): a cell holding N_c = n V_c particles
//! averaged over T has se = sqrt(k_BT / (N_c T / (2 τ_v))), τ_v = 0.45 the velocity
//! autocorrelation time of this fluid (§3.1). The tests also measure se from the spread of 20
//! window means of 5 time units (≈ 11 τ_v, nearly independent) and bound each error by 4 times
//! the larger of the two (a false alarm per point ~1e-4; the seeds are fixed).
//!
//! Velocities are probed outside the insertion layer (0.5 r_c next to each face): inside it the
//! inserted particles are a distributed source, so the mean normal velocity ramps from 0 at an
//! inflow face to the target at the layer's inner edge (docs/boundaries.md).

use dpd_solver::{DpdFluid, DpdForce};
use particles::cli::open_box::{self, measure, OpenBox, Side};
use particles::coupled::CoupledParticles;
use proto::case::Case;
use proto::Solver;

/// Velocity autocorrelation time τ_v of the Table 1 DPD fluid (paper §3.1).
const TAU_V: f64 = 0.45;
const DT: f64 = 0.005;
const DENSITY: f64 = 3.0;
const DEPTH: f64 = 4.0;

fn open_box(x: [f64; 2], y: [f64; 2], sides: [Side; 4], cell: [f64; 2], seed: u64) -> OpenBox {
    OpenBox {
        solver: "dpd",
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

fn region(c: &Case) -> CoupledParticles<DpdForce> {
    OpenBox::region::<DpdFluid>(c)
}

fn impose(r: &mut CoupledParticles<DpdForce>, c: &Case, f: impl Fn(f64, f64) -> [f64; 2]) {
    open_box::impose(r, c, f)
}

/// Predicted standard error of a cell's mean velocity component (module docs).
fn se_predicted(cell: [f64; 2], time: f64) -> f64 {
    open_box::se_predicted(1.0, DENSITY, cell[0] * cell[1] * DEPTH, time, TAU_V)
}

use open_box::pending_bound;

/// Plug flow u = (U, 0), U = 0.5, entering at the left, leaving at the right, y periodic:
/// velocity U and density n everywhere, N constant, the inflow count n U A T.
#[test]
fn plug_flow_through_left_and_right() {
    let u0 = 0.5;
    let cell = [1.0, 5.0];
    let sides = [Side::Coupled, Side::Coupled, Side::Periodic, Side::Periodic];
    let c = open_box([0.0, 10.0], [0.0, 5.0], sides, cell, 3).case();
    let mut r = region(&c);
    impose(&mut r, &c, |_, _| [u0, 0.0]);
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
        // the uniformity goal (±3%), also inside the insertion layers
        assert!(
            (m.n[k] / DENSITY - 1.0).abs() < 0.03,
            "density {} at x = {x}",
            m.n[k]
        );
        if !(1.0..=9.0).contains(&x) {
            continue; // sampling cell reaches into an insertion layer
        }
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
    let total = settle + windows as u64 * steps;
    assert!(
        (rep.pending.abs() as f64) < pending_bound(10, total),
        "{rep:?}"
    );
    // inflow n U A T through the left (A = 5 × 4): the pending balance and rounding noise apart
    let mu = DENSITY * u0 * 5.0 * DEPTH * total as f64 * DT;
    let tol = pending_bound(10, total) + 4.0 * mu.sqrt();
    assert!(
        (rep.net_in[0] as f64 - mu).abs() < tol,
        "{rep:?}, expected {mu}"
    );
    assert_eq!(rep.net_in[0] + rep.net_in[1], 0);
}

/// Plane stagnation flow u = (a x, -a y), a = 0.1, on all four coupled sides of [-4, 4]²:
/// inflow at the bottom and top, outflow left and right, both components at every side and
/// four coupled–coupled corners. Interior velocity against the exact field (linear, so a
/// cell's mean is its centre value), density within ±3%, N constant, each face's count.
#[test]
fn stagnation_flow_on_four_sides() {
    let a = 0.1;
    let cell = [1.5, 1.5];
    let c = open_box([-4.0, 4.0], [-4.0, 4.0], [Side::Coupled; 4], cell, 5).case();
    let mut r = region(&c);
    impose(&mut r, &c, |x, y| [a * x, -a * y]);
    let (settle, windows, steps) = (2000, 20, 1000);
    r.advance(settle).unwrap();
    // cells up to 3.25 from the centre: clear of the insertion layers [3.5, 4]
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
    assert!(
        rep.last_flux_correction.abs() < 1e-12,
        "the field is divergence-free"
    );
    let total = settle + windows as u64 * steps;
    let bins = 32;
    assert!(
        (rep.pending.abs() as f64) < pending_bound(bins, total),
        "{rep:?}"
    );
    // each face carries n a 4 × 8 × depth per time: out at left and right, in at bottom and top
    let mu = DENSITY * a * 4.0 * 8.0 * DEPTH * total as f64 * DT;
    let tol = pending_bound(bins, total) + 4.0 * mu.sqrt();
    for (slot, sign) in [(0, -1.0), (1, -1.0), (2, 1.0), (3, 1.0)] {
        let q = rep.net_in[slot] as f64;
        assert!(
            (q - sign * mu).abs() < tol,
            "face {slot}: {q}, expected {}",
            sign * mu
        );
    }
}

/// Unequal inflow (0.5 at the left) and outflow (0.6 at the right): the correction removes the
/// net inward flux A (0.5 - 0.6) by a uniform inward velocity -0.05 on both faces, so both
/// carry 0.55 and the counts through them balance.
#[test]
fn mass_flux_correction_zeroes_the_net_flux() {
    let sides = [Side::Coupled, Side::Coupled, Side::Periodic, Side::Periodic];
    let mut spec = open_box([0.0, 10.0], [0.0, 5.0], sides, [1.0, 5.0], 4);
    let c = spec.case();
    let mut r = region(&c);
    impose(&mut r, &c, |x, _| [if x < 5.0 { 0.5 } else { 0.6 }, 0.0]);
    let steps = 400;
    r.advance(steps).unwrap();
    assert!(
        (r.flux_correction() + 0.05).abs() < 1e-12,
        "{}",
        r.flux_correction()
    );
    for fb in &r.system().faces {
        for b in 0..fb.nbins() {
            assert!((fb.inward_velocity(b).abs() - 0.55).abs() < 1e-12);
        }
    }
    let rep = r.open_boundary_report();
    assert_eq!(rep.flux_corrections, 1);
    let mu = DENSITY * 0.55 * 5.0 * DEPTH * steps as f64 * DT;
    let tol = pending_bound(10, steps) + 4.0 * mu.sqrt();
    assert!(
        (rep.net_in[0] as f64 - mu).abs() < tol,
        "{rep:?}, expected {mu}"
    );
    // without the correction (the case's schedule.mass_flux_correction = false) nothing changes
    spec.correct = false;
    let c = spec.case();
    let mut r = region(&c);
    impose(&mut r, &c, |x, _| [if x < 5.0 { 0.5 } else { 0.6 }, 0.0]);
    r.advance(10).unwrap();
    assert_eq!(r.flux_correction(), 0.0);
    assert_eq!(r.system().faces[1].inward_velocity(0), -0.6);
}

/// The open box (stagnation flow on four coupled sides: insertions, deletions and corner exits
/// every step) gives the same bits on 1 and 2 threads for a seed, and other bits for another.
#[test]
fn open_box_is_reproducible_across_threads() {
    particles::cli::testing::assert_reproducible(|threads, seed| {
        let mut spec = open_box(
            [-4.0, 4.0],
            [-4.0, 4.0],
            [Side::Coupled; 4],
            [1.5, 1.5],
            seed,
        );
        spec.threads = threads;
        let c = spec.case();
        let mut r = region(&c);
        impose(&mut r, &c, |x, y| [0.1 * x, -0.1 * y]);
        r.advance(300).unwrap();
        let rep = r.open_boundary_report();
        assert!(rep.inserted > 0);
        (particles::cli::testing::state_bits(r.system()), rep)
    });
}
