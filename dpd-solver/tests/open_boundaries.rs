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
use particles::coupled::CoupledParticles;
use proto::case::Case;
use proto::payload::{PointValue, SampleRecord};
use proto::units::UnitMap;
use proto::{Solver, SolverContext};
use std::path::Path;

/// A case with the DPD region `dpd` (Table 1 fluid, dt 0.005) on [x0, x1] × [y0, y1] with the
/// given sides, and an NS region around it that is the coupled sides' source.
fn case(
    x: [f64; 2],
    y: [f64; 2],
    sides: [&str; 4],
    cell: [f64; 2],
    seed: u64,
    correct: bool,
) -> Case {
    let depth = DEPTH;
    let side = |s: &str| match s {
        "periodic" => "{ kind = \"periodic\" }".to_string(),
        "wall" => "{ kind = \"wall\" }".to_string(),
        _ => "{ kind = \"coupled\", source = \"ns\" }".to_string(),
    };
    let text = format!(
        r#"
version = 1
name = "open-test"
velocity_scale = 1.0
[schedule]
mode = "sequential"
order = ["dpd", "ns"]
mass_flux_correction = {correct}
[[phase]]
name = "run"
tau = 0.5
max_iterations = 1
until = "iterations"
[[region]]
name = "dpd"
solver = "dpd"
dt = 0.005
x = [{}, {}]
y = [{}, {}]
left = {}
right = {}
bottom = {}
top = {}
[region.particles]
fluid = "table1"
depth = {depth}
seed = {seed}
bin_width = 1.0
sample_cell = [{}, {}]
threads = 1
[[region]]
name = "ns"
solver = "ns"
dt = 0.05
x = [{}, {}]
y = [{}, {}]
nu = 0.576
left = {{ kind = "wall" }}
right = {{ kind = "wall" }}
bottom = {{ kind = "wall" }}
top = {{ kind = "wall" }}
ns = {{ nx = 8, ny = 8 }}
"#,
        x[0],
        x[1],
        y[0],
        y[1],
        side(sides[0]),
        side(sides[1]),
        side(sides[2]),
        side(sides[3]),
        cell[0],
        cell[1],
        x[0] - 1.0,
        x[1] + 1.0,
        y[0] - 1.0,
        y[1] + 1.0,
    );
    Case::from_toml(&text, Path::new("open-test.toml")).expect("test case")
}

/// Velocity autocorrelation time τ_v of the Table 1 DPD fluid (paper §3.1).
const TAU_V: f64 = 0.45;
const DT: f64 = 0.005;
const DENSITY: f64 = 3.0;
const DEPTH: f64 = 4.0;

/// Predicted standard error of a cell's mean velocity component (module docs).
fn se_predicted(cell: [f64; 2], time: f64) -> f64 {
    let n_cell = DENSITY * cell[0] * cell[1] * DEPTH;
    (1.0 / (n_cell * time / (2.0 * TAU_V))).sqrt()
}

/// Bound on |Σ pending| after `steps`: the balance changes each step by the stochastic
/// roundings of all bins (variance ≤ 1/4 each), a random walk; 4 standard deviations.
fn pending_bound(bins: usize, steps: u64) -> f64 {
    4.0 * (bins as f64 * steps as f64 / 4.0).sqrt()
}

fn region(case: &Case) -> CoupledParticles<DpdForce> {
    let ctx = SolverContext {
        case,
        region: &case.regions[0],
        region_index: 0,
        units: UnitMap::IDENTITY,
        region_units: case.units,
        out_dir: None,
        run_id: "open-test",
    };
    particles::cli::coupled::build::<DpdFluid>(&ctx).expect("region")
}

/// Impose the field `u(x, y)` at 41 points along every coupled side (0 left .. 3 top).
fn impose(r: &mut CoupledParticles<DpdForce>, case: &Case, field: impl Fn(f64, f64) -> [f64; 2]) {
    let reg = &case.regions[0];
    for side in 0..4 {
        if !matches!(reg.side(side), proto::case::Boundary::Coupled { .. }) {
            continue;
        }
        let (p0, p1) = reg.side_segment(side);
        let pts: Vec<PointValue> = (0..41)
            .map(|k| {
                let t = k as f64 / 40.0;
                let (x, y) = (p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1]));
                let [u, v] = field(x, y);
                PointValue { x, y, u, v }
            })
            .collect();
        r.set_boundary(side, &pts).expect("boundary");
    }
}

/// Per probe: mean u, v, density over `windows` windows of `steps` steps, and the standard
/// error of u and v from the spread of the window means.
struct Measured {
    u: Vec<f64>,
    v: Vec<f64>,
    n: Vec<f64>,
    se_u: Vec<f64>,
    se_v: Vec<f64>,
}

fn measure(
    r: &mut CoupledParticles<DpdForce>,
    pts: &[[f64; 2]],
    windows: usize,
    steps: u64,
) -> Measured {
    r.define_probes(7, pts).unwrap();
    let np = pts.len();
    let mut all: Vec<Vec<SampleRecord>> = Vec::new();
    let mut out = Vec::new();
    for _ in 0..windows {
        r.begin_window();
        r.advance(steps).unwrap();
        r.sample(7, &mut out).unwrap();
        all.push(out.clone());
    }
    let w = windows as f64;
    let mean =
        |f: &dyn Fn(&SampleRecord) -> f64, k: usize| all.iter().map(|s| f(&s[k])).sum::<f64>() / w;
    let se = |f: &dyn Fn(&SampleRecord) -> f64, k: usize| {
        let m = mean(f, k);
        (all.iter().map(|s| (f(&s[k]) - m).powi(2)).sum::<f64>() / (w - 1.0) / w).sqrt()
    };
    Measured {
        u: (0..np).map(|k| mean(&|s| s.u, k)).collect(),
        v: (0..np).map(|k| mean(&|s| s.v, k)).collect(),
        n: (0..np).map(|k| mean(&|s| s.density, k)).collect(),
        se_u: (0..np).map(|k| se(&|s| s.u, k)).collect(),
        se_v: (0..np).map(|k| se(&|s| s.v, k)).collect(),
    }
}

/// Plug flow u = (U, 0), U = 0.5, entering at the left, leaving at the right, y periodic:
/// velocity U and density n everywhere, N constant, the inflow count n U A T.
#[test]
fn plug_flow_through_left_and_right() {
    let u0 = 0.5;
    let cell = [1.0, 5.0];
    let sides = ["coupled", "coupled", "periodic", "periodic"];
    let c = case([0.0, 10.0], [0.0, 5.0], sides, cell, 3, true);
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
        // the issue's uniformity goal (±3%), also inside the insertion layers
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
    let c = case([-4.0, 4.0], [-4.0, 4.0], ["coupled"; 4], cell, 5, true);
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
    let sides = ["coupled", "coupled", "periodic", "periodic"];
    let c = case([0.0, 10.0], [0.0, 5.0], sides, [1.0, 5.0], 4, true);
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
    let c = case([0.0, 10.0], [0.0, 5.0], sides, [1.0, 5.0], 4, false);
    let mut r = region(&c);
    impose(&mut r, &c, |x, _| [if x < 5.0 { 0.5 } else { 0.6 }, 0.0]);
    r.advance(10).unwrap();
    assert_eq!(r.flux_correction(), 0.0);
    assert_eq!(r.system().faces[1].inward_velocity(0), -0.6);
}
