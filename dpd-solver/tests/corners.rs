//! Corners of a DPD region (Table 1 fluid, dt 0.005; the rules are in docs/boundaries.md):
//! a wall at rest and a moving wall meeting coupled sides (Couette flow through open ends), and
//! the moving lid meeting the side walls of a closed cavity (the singular corner).
//!
//! Statistical error of a probe as in `particles::cli::open_box`: the larger of the prediction of
//! Eqs. (1)–(2) (N_c T / (2 τ_v) independent samples, τ_v = 0.45) and the spread of 20 window
//! means of 5 time units; each error is bounded by 4 of them.

use dpd_solver::{DpdFluid, DpdForce};
use open_box::{measure, pending_bound, table1_se as se_predicted, OpenBox, Side, DEPTH};
use open_box::{TABLE1_DENSITY as DENSITY, TABLE1_DT as DT};
use particles::cli::open_box;
use particles::coupled::CoupledParticles;
use proto::Solver;

/// The paper's bound on the density in the lid corner of a cavity (Table 2 fluid): 2.5 bulk.
const CORNER_DENSITY_MAX: f64 = 2.5;

fn open_box(x: [f64; 2], y: [f64; 2], sides: [Side; 4], cell: [f64; 2], seed: u64) -> OpenBox {
    OpenBox::table1("dpd", x, y, sides, cell, seed)
}

/// Couette flow u = U y / H between a wall at rest (bottom) and a wall moving with U (top),
/// entering at the left and leaving at the right: four wall–coupled corners, two of them with
/// the moving wall. The profile (cells spanning x in [1.5, 6.5], clear of the insertion
/// layers) against the exact one, the lid–coupled corner densities against the paper's bound,
/// no insertion at a wall, the inflow count n ∫u dy depth T.
#[test]
fn couette_through_open_ends() {
    let (u0, h) = (0.5, 4.0);
    let cell = [5.0, 0.5];
    let sides = [
        Side::Coupled,
        Side::Coupled,
        Side::Wall([0.0, 0.0]),
        Side::Wall([u0, 0.0]),
    ];
    let c = open_box([0.0, 8.0], [0.0, h], sides, cell, 7).case();
    let mut r: CoupledParticles<DpdForce> = OpenBox::region::<DpdFluid>(&c);
    open_box::impose(&mut r, &c, |_, y| [u0 * y / h, 0.0]);
    let (settle, windows, steps) = (4000, 20, 1000);
    r.advance(settle).unwrap();
    let pts: Vec<[f64; 2]> = (0..8).map(|k| [4.0, 0.25 + 0.5 * k as f64]).collect();
    let m = measure(&mut r, &pts, windows, steps);
    let se0 = se_predicted(cell, (windows as u64 * steps) as f64 * DT);
    for (k, &[_, y]) in pts.iter().enumerate() {
        let ue = u0 * y / h;
        eprintln!(
            "y {y:.2}: u {:.4} ({ue:.4}) ± {:.4}  v {:.4} ± {:.4}  n {:.4}",
            m.u[k], m.se_u[k], m.v[k], m.se_v[k], m.n[k]
        );
        let tol = |se: f64| 4.0 * se.max(se0);
        assert!(
            (m.u[k] - ue).abs() < tol(m.se_u[k]),
            "u {} at y = {y}",
            m.u[k]
        );
        assert!(m.v[k].abs() < tol(m.se_v[k]), "v {} at y = {y}", m.v[k]);
    }
    // corner cells of 0.5 × 0.5 over the last window
    let corners = [[0.25, 0.25], [7.75, 0.25], [0.25, 3.75], [7.75, 3.75]];
    let cs = r.system().sample(&corners, [0.5, 0.5]);
    for (q, s) in corners.iter().zip(&cs) {
        eprintln!("corner {q:?}: n {:.3}", s.density);
    }
    for s in &cs[2..] {
        assert!(s.density < CORNER_DENSITY_MAX * DENSITY, "{s:?}");
    }
    let rep = r.open_boundary_report();
    eprintln!("{rep:?}");
    assert_eq!(rep.net_in[2], 0, "insertion at the bottom wall");
    assert_eq!(rep.net_in[3], 0, "insertion at the top wall");
    let total = settle + windows as u64 * steps;
    let mu = DENSITY * (0.5 * u0 * h) * DEPTH * total as f64 * DT;
    let tol = pending_bound(8, total) + 4.0 * mu.sqrt();
    assert!(
        (rep.net_in[0] as f64 - mu).abs() < tol,
        "{rep:?}, expected {mu}"
    );
}

/// A closed cavity [0, 8]² with the lid (top) moving with V = 0.5 and walls at rest: the lid's
/// end bins at the side walls (singular corners) take the adaptive force of their neighbours,
/// the other lid bins reach the lid velocity (mean dv_t over the second half of the updates
/// within 4 standard errors of 0), no particle is inserted, the net flux through the vertical
/// centreline vanishes, the lid corners stay below the paper's density bound.
#[test]
fn cavity_lid_meets_side_walls() {
    let (v0, l) = (0.5, 8.0);
    let cell = [0.5, 0.5];
    let rest = Side::Wall([0.0, 0.0]);
    let sides = [rest, rest, rest, Side::Wall([v0, 0.0])];
    let c = open_box([0.0, l], [0.0, l], sides, cell, 8).case();
    let mut r: CoupledParticles<DpdForce> = OpenBox::region::<DpdFluid>(&c);
    let (settle, windows, steps) = (4000, 20, 1000);
    r.advance(settle).unwrap();
    let mut pts: Vec<[f64; 2]> = (0..16).map(|i| [4.0, 0.25 + 0.5 * i as f64]).collect();
    let corners = [[0.25, 0.25], [7.75, 0.25], [0.25, 7.75], [7.75, 7.75]];
    pts.extend(corners);
    let m = measure(&mut r, &pts, windows, steps);
    for (k, &[x, y]) in pts.iter().enumerate() {
        eprintln!(
            "({x:.2},{y:.2}): u {:.4} ± {:.4}  v {:.4} ± {:.4}  n {:.4}",
            m.u[k], m.se_u[k], m.v[k], m.se_v[k], m.n[k]
        );
    }
    // net volume flux through x = 4: Σ n u dy / n, the cells' errors taken as independent
    let se0 = se_predicted(cell, (windows as u64 * steps) as f64 * DT);
    let (mut q, mut var) = (0.0, 0.0);
    for k in 0..16 {
        let w = m.n[k] / DENSITY * 0.5;
        q += w * m.u[k];
        var += (w * m.se_u[k].max(se0)).powi(2);
    }
    eprintln!("centreline flux {q:.4} ± {:.4}", var.sqrt());
    assert!(
        q.abs() < 4.0 * var.sqrt(),
        "net flux {q} through the centreline"
    );
    for k in [18, 19] {
        assert!(
            m.n[k] < CORNER_DENSITY_MAX * DENSITY,
            "lid corner density {}",
            m.n[k]
        );
    }
    let sys = r.system();
    let lid = sys.shear_at(3).expect("lid shear");
    let n = lid.c.len();
    eprintln!("lid C {:?}", lid.c.iter().map(|c| c[0]).collect::<Vec<_>>());
    assert_eq!(lid.follow[0], Some(1));
    assert_eq!(lid.follow[n - 1], Some(n - 2));
    assert_eq!(lid.c[0], lid.c[1]);
    assert_eq!(lid.c[n - 1], lid.c[n - 2]);
    // walls at rest meeting walls at rest adapt every bin
    let bottom = sys.shear_at(2).expect("bottom shear");
    assert!(bottom.follow.iter().all(Option::is_none));
    let late = &lid.history[lid.history.len() / 2..];
    for b in 1..n - 1 {
        let dv: Vec<f64> = late.iter().map(|(_, d)| d[b][0]).collect();
        let k = dv.len() as f64;
        let mean = dv.iter().sum::<f64>() / k;
        let se = (dv.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (k - 1.0) / k).sqrt();
        eprintln!("lid bin {b}: mean dv {mean:.4} ± {se:.4}");
        assert!(mean.abs() < 4.0 * se, "lid bin {b}: dv {mean} ± {se}");
    }
    let rep = r.open_boundary_report();
    assert_eq!((rep.inserted, rep.deleted), (0, 0));
    assert_eq!(rep.particles, rep.initial_particles);
}
