//! Open coupled sides of a DPD region (Table 1 fluid, dt 0.005), driven through its
//! `proto::Solver` impl without the coupler: the open-box flow tests every particle solver
//! passes (`particles::cli::open_box`: plug flow through the box, plane stagnation flow
//! u = (a x, -a y) on all four sides, an exact Navier–Stokes solution with normal and
//! tangential components and four corners; reproducibility across threads), and the mass-flux
//! correction. The statistical error of a probe is explained in `particles::cli::open_box`
//! (docs/boundaries.md).

use dpd_solver::{DpdFluid, DpdForce};
use open_box::{pending_bound, OpenBox, Side, DEPTH, TABLE1_DENSITY as DENSITY, TABLE1_DT as DT};
use particles::cli::open_box;
use particles::coupled::CoupledParticles;
use proto::case::Case;
use proto::Solver;

fn region(c: &Case) -> CoupledParticles<DpdForce> {
    OpenBox::region::<DpdFluid>(c)
}

fn impose(r: &mut CoupledParticles<DpdForce>, c: &Case, f: impl Fn(f64, f64) -> [f64; 2]) {
    open_box::impose(r, c, f)
}

/// Plug flow u = (U, 0), U = 0.5, entering at the left, leaving at the right, y periodic:
/// velocity U and density n everywhere (also inside the insertion layers), N constant, the
/// inflow count n U A T; the random placement never fails, and what enters at the left leaves
/// at the right.
#[test]
fn plug_flow_through_left_and_right() {
    let rep = open_box::assert_plug_flow::<DpdFluid>("dpd", true);
    assert_eq!(rep.failed_insertions, 0);
    assert_eq!(rep.net_in[0] + rep.net_in[1], 0);
}

/// A high insertion flux (issue 15's stability suite): the plug flow at U = 2, four times
/// the flux of the test above (n U A = 120 particles per time unit through each face; a
/// particle crosses the box in 5 time units), with the same bounds beyond the inflow's
/// relaxation layer r_c + U τ_v = 1.9: velocity U within 4 standard errors, density uniform
/// within ±3%, N constant. Inside that layer the inflow is compressed (measured at U = 2:
/// n 3.33 and u 1.21 at 0.25 from the side, n 3.11 and u 1.92 at 1.25; docs/stability.md).
#[test]
fn plug_flow_at_a_high_insertion_flux() {
    let rep = open_box::assert_plug_flow_at::<DpdFluid>("dpd", false, 2.0);
    assert_eq!(rep.failed_insertions, 0);
    assert_eq!(rep.net_in[0] + rep.net_in[1], 0);
}

/// Plane stagnation flow u = (a x, -a y), a = 0.1, on all four coupled sides of [-4, 4]²;
/// the field is divergence-free, so the mass-flux correction stays 0.
#[test]
fn stagnation_flow_on_four_sides() {
    let rep = open_box::assert_stagnation_flow::<DpdFluid>("dpd");
    assert_eq!(rep.failed_insertions, 0);
    assert!(
        rep.last_flux_correction.abs() < 1e-12,
        "the field is divergence-free"
    );
}

/// Unequal inflow (0.5 at the left) and outflow (0.6 at the right): the correction removes the
/// net inward flux A (0.5 - 0.6) by a uniform inward velocity -0.05 on both faces, so both
/// carry 0.55 and the counts through them balance.
#[test]
fn mass_flux_correction_zeroes_the_net_flux() {
    let sides = [Side::Coupled, Side::Coupled, Side::Periodic, Side::Periodic];
    let mut spec = OpenBox::table1("dpd", [0.0, 10.0], [0.0, 5.0], sides, [1.0, 5.0], 4);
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

/// The open box [-4, 4]² (stagnation flow on four coupled sides: insertions, deletions and
/// corner exits every step) gives the same bits on 1 and 2 threads for a seed, and other bits
/// for another (300 steps).
#[test]
fn open_box_is_reproducible_across_threads() {
    open_box::assert_open_box_reproducible::<DpdFluid>("dpd", 4.0, 300);
}

/// A region asked for its samples before its first step (the coupler's initial sample, whose
/// values the first region of a sweep takes as boundary values) reports the particles as they
/// are, not an empty average of u = 0: a box at rest whose particles all move with (0.7, −0.3)
/// reports that velocity in every cell, from the particles in it (one step's count), and the
/// fluid's density. Bounds: the thermal noise of a cell mean, √(k_BT/(m N)) with N ≈ n V
/// = 3 × 1 × 1 × DEPTH particles, 4 of its standard errors; the density within 4 × √N / V.
#[test]
fn a_sample_before_the_first_step_is_the_particles_as_they_are() {
    let b = OpenBox::table1(
        "dpd",
        [0.0, 4.0],
        [0.0, 4.0],
        [
            Side::Periodic,
            Side::Periodic,
            Side::Wall([0.0, 0.0]),
            Side::Wall([0.0, 0.0]),
        ],
        [1.0, 1.0],
        3,
    );
    let c = b.case();
    let mut r = region(&c);
    r.add_flow(|_, _| [0.7, -0.3]);
    let pts: Vec<[f64; 2]> = (0..4).map(|k| [0.5 + k as f64, 2.0]).collect();
    r.define_probes(0, &pts).expect("probes");
    let mut out = Vec::new();
    r.sample(0, &mut out).expect("sample");
    let n = DENSITY * DEPTH;
    for s in &out {
        assert!(
            (s.count - n).abs() < 4.0 * n.sqrt(),
            "count {} of ~{n}",
            s.count
        );
        let se = (1.0 / s.count).sqrt();
        assert!(
            (s.u - 0.7).abs() < 4.0 * se && (s.v + 0.3).abs() < 4.0 * se,
            "({}, {}) at ({}, {}), se {se}",
            s.u,
            s.v,
            s.x,
            s.y
        );
        assert!(
            (s.density - DENSITY).abs() < 4.0 * n.sqrt() / DEPTH,
            "{}",
            s.density
        );
    }
}

/// The adaptive shear force started from a known flow: in the shear flow u = (γ̇ y, 0) of a
/// fluid of viscosity ν the traction across the bottom face is −m n ν γ̇ and across the top
/// +m n ν γ̇ (the fluid outside pulls the slower side back and the faster side on), so
/// C = ∓ n ν γ̇ / (n r_c / (p + 1)) = ∓ 5 ν γ̇ at p = 4, r_c = 1 in every bin; exact, the flow
/// being linear.
#[test]
fn the_shear_force_starts_at_the_stress_of_the_initial_flow() {
    let b = OpenBox::table1(
        "dpd",
        [0.0, 4.0],
        [0.0, 4.0],
        [Side::Periodic, Side::Periodic, Side::Coupled, Side::Coupled],
        [1.0, 1.0],
        3,
    );
    let c = b.case();
    let mut r = region(&c);
    let (nu, rate) = (0.576, 0.25);
    r.start_boundary_forces(|_, y| [rate * y, 0.0], nu);
    let sys = r.system();
    for (face, sign) in [("y-lo", -1.0), ("y-hi", 1.0)] {
        let f = particles::boundary::Face::parse(face).expect("face");
        let sh = sys.shear(f).expect("adaptive shear at a coupled face");
        for cb in &sh.c {
            let want = sign * 5.0 * nu * rate;
            assert!(
                (cb[0] - want).abs() < 1e-12,
                "{face}: C = {cb:?}, expected {want}"
            );
            assert_eq!(
                (cb[1], cb[2]),
                (0.0, 0.0),
                "{face}: tangential along x only"
            );
        }
    }
}
