//! Masked domains (inactive cells with no-slip walls on their edges). A mask that cuts a
//! domain down to a smaller rectangle must reproduce the solution on that rectangle (same
//! cells, same walls) to the linear solvers' tolerance; an L-shaped cavity must run
//! divergence-free with the wall velocity on the mask edges.

use ns_solver::{NsConfig, NsError, NsSolver, Side, SideKind};

fn cfg(nx: usize, ny: usize, x: [f64; 2], y: [f64; 2], sides: [SideKind; 4], g: f64) -> NsConfig {
    NsConfig {
        nx,
        ny,
        x,
        y,
        nu: 0.01,
        dt: 0.01,
        body_force: [g, 0.0],
        sides,
    }
}

/// The stopping rules leave per-step differences of ~1e-6 of each step's velocity correction
/// (Helmholtz) and 1e-10 (Poisson) between two solver hierarchies; over a few hundred steps
/// this stays below 1e-6 of the velocity scale.
const SAME: f64 = 1e-6;

#[test]
fn masked_channel_equals_narrow_channel() {
    let sides = [
        SideKind::Periodic,
        SideKind::Periodic,
        SideKind::Wall,
        SideKind::Wall,
    ];
    let mut wide = NsSolver::new(cfg(4, 64, [0.0, 0.25], [0.0, 2.0], sides, 0.1)).unwrap();
    wide.set_inactive(|_, y| y > 1.0).unwrap();
    assert_eq!(wide.active_cells(), 4 * 32);
    let mut narrow = NsSolver::new(cfg(4, 32, [0.0, 0.25], [0.0, 1.0], sides, 0.1)).unwrap();
    wide.advance(300).unwrap();
    narrow.advance(300).unwrap();
    let umax = narrow.velocity_at(0.1, 0.5)[0];
    assert!(umax > 0.05);
    for j in 0..=64 {
        let y = j as f64 / 64.0;
        let (a, b) = (wide.velocity_at(0.1, y), narrow.velocity_at(0.1, y));
        assert!(
            (a[0] - b[0]).abs() < SAME * umax && a[1].abs() < 1e-12,
            "y = {y}: {a:?} vs {b:?}"
        );
    }
    assert_eq!(wide.velocity_at(0.1, 1.5), [0.0, 0.0]);
}

#[test]
fn masked_cavity_equals_cavity() {
    let mut wide = NsSolver::new(cfg(
        48,
        32,
        [0.0, 1.5],
        [0.0, 1.0],
        [SideKind::Wall; 4],
        0.0,
    ))
    .unwrap();
    wide.set_inactive(|x, _| x > 1.0).unwrap();
    let mut cavity = NsSolver::new(cfg(
        32,
        32,
        [0.0, 1.0],
        [0.0, 1.0],
        [SideKind::Wall; 4],
        0.0,
    ))
    .unwrap();
    for s in [&mut wide, &mut cavity] {
        s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
        s.advance(300).unwrap();
    }
    let mut worst = 0.0f64;
    // x < 1: on x = 1 itself the masked solver reports the mask (0) where the plain cavity
    // interpolates to the lid velocity at the corner (1, 1).
    for k in 0..40 {
        for m in 0..=40 {
            let (x, y) = (k as f64 / 40.0, m as f64 / 40.0);
            let (a, b) = (wide.velocity_at(x, y), cavity.velocity_at(x, y));
            worst = worst.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs());
        }
    }
    println!("masked vs plain cavity: max difference {worst:.2e}");
    assert!(worst < SAME, "max difference {worst}");
    assert!(wide.max_divergence() * (1.0 / 32.0) < 1e-8);
}

/// Cavity minus the lower right square [0.5, 1] × [0, 0.5].
#[test]
fn l_shaped_cavity_runs_divergence_free_with_walls_on_the_mask() {
    let n = 32;
    let mut s = NsSolver::new(cfg(n, n, [0.0, 1.0], [0.0, 1.0], [SideKind::Wall; 4], 0.0)).unwrap();
    s.set_inactive(|x, y| x > 0.5 && y < 0.5).unwrap();
    s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
    s.advance(400).unwrap();
    assert!(s.max_divergence() / (n as f64) < 1e-8);
    assert_eq!(s.last_flux_correction(), 0.0);
    // Mask edges: on the top edge y = 0.5 and the left edge x = 0.5 the velocity is zero.
    for k in 1..16 {
        let a = 0.5 + k as f64 / 32.0;
        let top = s.velocity_at(a, 0.5);
        let b = k as f64 / 32.0;
        let left = s.velocity_at(0.5, b);
        assert!(
            top[0].abs() < 1e-12 && top[1].abs() < 1e-12,
            "{top:?} at ({a}, 0.5)"
        );
        assert!(
            left[0].abs() < 1e-12 && left[1].abs() < 1e-12,
            "{left:?} at (0.5, {b})"
        );
    }
    // Flow exists above the mask, none inside.
    assert!(s.velocity_at(0.75, 0.9)[0].abs() > 0.05);
    assert_eq!(s.velocity_at(0.75, 0.25), [0.0, 0.0]);
}

#[test]
fn bad_masks_are_rejected() {
    let mut s = NsSolver::new(cfg(
        16,
        16,
        [0.0, 1.0],
        [0.0, 1.0],
        [SideKind::Wall; 4],
        0.0,
    ))
    .unwrap();
    let e = s.set_inactive(|_, _| true).unwrap_err();
    assert!(
        matches!(e, NsError::InvalidMask { .. }) && e.to_string().contains("at least one cell"),
        "{e}"
    );
    let e = s
        .set_inactive(|x, _| (x - 0.46875).abs() < 0.01)
        .unwrap_err();
    assert!(e.to_string().contains("two cells thick"), "{e}");
    assert_eq!(
        s.active_cells(),
        256,
        "a rejected mask leaves the solver unchanged"
    );
}
