//! The L-shaped cavity of the DPD–NS corner case (issue 12): the unit cavity at Re = 100 minus
//! the lid-corner square [0.8, 1]², whose two inner edges x = 0.8 and y = 0.8 take Dirichlet
//! velocity from the full cavity (as they take it from the particle region in a coupled run).
//! The L-shaped solution must be the full one restricted to the L.

mod common;

use ns_solver::{NsConfig, NsError, NsSolver, Side, SideKind};

const RE: f64 = 100.0;
/// The excluded square [C, 1]².
const C: f64 = 0.8;

/// Steady when the largest change of the cell velocities per unit time is below `rate`: the
/// flow relaxes at λ ≈ 0.3 per unit time, so what is left of the transient is ~rate/λ.
fn full(n: usize, rate: f64) -> NsSolver {
    let mut s = common::cavity(n, RE, 0.6 / n as f64);
    common::run_to_steady(&mut s, rate, 1.0, 200.0);
    s
}

/// `m` equally spaced samples `[x, y, u, v]` of `s` on the segment a–b.
fn samples(s: &NsSolver, a: [f64; 2], b: [f64; 2], m: usize) -> Vec<[f64; 4]> {
    (0..m)
        .map(|k| {
            let t = k as f64 / (m - 1) as f64;
            let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            let [u, v] = s.velocity_at(x, y);
            [x, y, u, v]
        })
        .collect()
}

/// The L-shaped cavity on n² cells with its inner edges set from `source`, sampled at `m`
/// points per edge, run from rest to steady (as [`full`]).
fn l_shape(n: usize, source: &NsSolver, m: usize, rate: f64) -> NsSolver {
    let cfg = NsConfig {
        nx: n,
        ny: n,
        x: [0.0, 1.0],
        y: [0.0, 1.0],
        nu: 1.0 / RE,
        dt: 0.6 / n as f64,
        body_force: [0.0, 0.0],
        sides: [SideKind::Wall; 4],
    };
    let mut s = NsSolver::new(cfg).unwrap();
    s.set_excluded([C, 1.0], [C, 1.0], SideKind::Coupled)
        .unwrap();
    s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
    s.set_inner_samples(Side::Left, &samples(source, [C, C], [C, 1.0], m))
        .unwrap();
    s.set_inner_samples(Side::Bottom, &samples(source, [C, C], [1.0, C], m))
        .unwrap();
    common::run_to_steady(&mut s, rate, 1.0, 200.0);
    s
}

/// Largest difference of the two velocity components of `a` and `b` over a 101² lattice of
/// points in the closed L (its inner edges included), leaving out the points within `r` of the
/// singular lid corner (0, 1).
fn max_diff_in_l(a: &NsSolver, b: &NsSolver, r: f64) -> (f64, [f64; 2]) {
    let mut worst = (0.0f64, [0.0, 0.0]);
    for k in 0..=100 {
        for m in 0..=100 {
            let (x, y) = (k as f64 / 100.0, m as f64 / 100.0);
            if (x > C + 1e-12 && y > C + 1e-12) || x.hypot(1.0 - y) < r {
                continue;
            }
            let (p, q) = (a.velocity_at(x, y), b.velocity_at(x, y));
            let d = (p[0] - q[0]).abs().max((p[1] - q[1]).abs());
            if d > worst.0 {
                worst = (d, [x, y]);
            }
        }
    }
    worst
}

/// Same grid, edge data at the L's own face and centre positions (2·8 + 1 points per edge of
/// 8 cells): the steady L-shaped equations are then a subset of the full cavity's, with the
/// full solution's values as their data, so the two agree to the steady tolerance (RATE/λ ≈
/// 3e-8) and the linear solvers' (1e-6 of each step's correction): 1e-6 of the lid speed, as
/// for the masked cavity (tests/mask.rs). A wrong ghost or face on an edge is an O(h) change.
#[test]
fn l_shape_with_edge_data_from_the_cavity_equals_the_cavity_on_the_same_grid() {
    let n = 40;
    let f = full(n, 1e-8);
    let l = l_shape(n, &f, 17, 1e-8);
    let (d, at) = max_diff_in_l(&l, &f, 0.0);
    println!("L-shape vs full cavity, {n}²: max difference {d:.2e} at {at:?}");
    assert!(d < 1e-6, "max difference {d} at {at:?}");
    assert!(l.max_divergence() / n as f64 <= 1e-8);
    assert_eq!(l.active_cells(), n * n - 8 * 8);
    // The inner edges carry the full cavity's flow, not a wall at rest.
    let edge = l.velocity_at(C, 0.9);
    assert!(edge[1].abs() > 0.05, "v on x = 0.8: {edge:?}");
    // No net flux through the edges: their data come from a divergence-free field.
    assert!(l.last_flux_correction().abs() < 1e-9);
}

/// Edge data from the full cavity on the finer grid 2n (33 points per edge, the coupler's
/// default for a particle neighbour), the L on n². The L's error is its own O(h²)
/// discretisation error plus that of its data (the 2n grid's, a quarter of it), so with e_n the
/// coarse full cavity's error and |full_n − full_2n| ≈ (3/4) e_n:
/// |L_n − full_2n| ≤ e_n + e_n/4 ≈ (5/3) |full_n − full_2n|. And the L on n² differs from
/// the full cavity on n² only by the response to the change of its edge data (fine instead
/// of coarse values), which is at most the grid change on the edges and decays away from
/// them: |L_n − full_n| ≤ |full_n − full_2n|, "equal to the discretisation error". Linear
/// interpolation of the edge data at spacing 0.2/32 adds (spacing)² u''/8 ~ 1e-5. Steady to
/// ~3e-6 (rate 1e-6), far below the differences compared. Points within 0.2 (eight coarse
/// cells) of the singular lid corner (0, 1) are left out: the corner's own error, O(0.1) at
/// 40², is the same in the L and the full cavity and would hide the rest.
#[test]
fn l_shape_with_edge_data_from_a_finer_cavity_is_within_the_discretisation_error() {
    let n = 40;
    let coarse = full(n, 1e-6);
    let fine = full(2 * n, 1e-6);
    let l = l_shape(n, &fine, 33, 1e-6);
    let r = 0.2;
    let (d_full, at_full) = max_diff_in_l(&coarse, &fine, r);
    let (d_fine, at_fine) = max_diff_in_l(&l, &fine, r);
    let (d_same, at_same) = max_diff_in_l(&l, &coarse, r);
    println!(
        "in the L, more than {r} from (0, 1): |full_{n} - full_{m}| = {d_full:.2e} at {at_full:?}, \
         |L_{n} - full_{m}| = {d_fine:.2e} at {at_fine:?}, |L_{n} - full_{n}| = {d_same:.2e} at {at_same:?}",
        m = 2 * n
    );
    assert!(d_full > 1e-4 && d_full < 0.05, "grid change {d_full}");
    assert!(
        d_fine <= 5.0 / 3.0 * d_full,
        "L-shape differs from the fine cavity by {d_fine} at {at_fine:?}, more than 5/3 of the \
         coarse cavity's {d_full}"
    );
    assert!(
        d_same <= d_full,
        "L-shape differs from the cavity on its grid by {d_same} at {at_same:?}, more than the \
         grid change {d_full}"
    );
}

#[test]
fn bad_excluded_rectangles_are_rejected() {
    let mut s = common::cavity(16, RE, 0.01);
    let e = s
        .set_excluded([0.8, 1.0], [0.8, 1.0], SideKind::Coupled)
        .unwrap_err();
    assert!(e.to_string().contains("not on a grid line"), "{e}");
    let e = s
        .set_excluded([0.9375, 1.0], [0.5, 1.0], SideKind::Coupled)
        .unwrap_err();
    assert!(e.to_string().contains("at least two"), "{e}");
    let e = s
        .set_excluded([0.5, 1.0], [0.5, 1.0], SideKind::Periodic)
        .unwrap_err();
    assert!(matches!(e, NsError::InvalidMask { .. }), "{e}");
    assert_eq!(s.active_cells(), 256, "rejected: the solver is unchanged");
    s.set_excluded([0.5, 1.0], [0.5, 1.0], SideKind::Coupled)
        .unwrap();
    // The edges on the domain's sides take no data of their own.
    let e = s.set_inner_uniform(Side::Right, 0.0, 0.0).unwrap_err();
    assert!(e.to_string().contains("lies on a side"), "{e}");
    let e = s
        .set_inner_samples(Side::Left, &[[0.4, 0.75, 0.0, 0.0]])
        .unwrap_err();
    assert!(e.to_string().contains("not on the side"), "{e}");
    s.set_inner_uniform(Side::Left, 0.0, 0.1).unwrap();
}
