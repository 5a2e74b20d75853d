//! Measured order of convergence on smooth exact solutions, three grids each:
//! the decaying Taylor–Green vortex on a periodic square, and the same vortex in a closed box
//! [0, π]² whose sides carry its (time-dependent) velocity as Dirichlet data.
//!
//! dt is proportional to h (fixed CFL), so with a scheme of second order in space and time the
//! error must fall by 4 per refinement; the tests require an observed order ≥ 1.8 on both
//! refinements.

use ns_solver::{NsConfig, NsSolver, Side, SideKind};
use std::f64::consts::PI;

const NU: f64 = 0.1;
const T_END: f64 = 1.0;

fn tg(x: f64, y: f64, t: f64) -> [f64; 2] {
    let f = (-2.0 * NU * t).exp();
    [x.sin() * y.cos() * f, -x.cos() * y.sin() * f]
}

/// Max error of the face velocities (each component at its own faces) at the current time.
fn max_face_error(s: &NsSolver, n: usize, l: f64) -> f64 {
    let h = l / n as f64;
    let t = s.time();
    let mut e = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            let (xf, yc) = (i as f64 * h, (j as f64 + 0.5) * h);
            let (xc, yf) = ((i as f64 + 0.5) * h, j as f64 * h);
            e = e.max((s.velocity_at(xf, yc)[0] - tg(xf, yc, t)[0]).abs());
            e = e.max((s.velocity_at(xc, yf)[1] - tg(xc, yf, t)[1]).abs());
        }
    }
    e
}

fn steps_for(n: usize, l: f64) -> (f64, u64) {
    // CFL 0.5 at the initial maximum speed 1 in each direction: dt (1/h + 1/h) = 0.5.
    let h = l / n as f64;
    let steps = (T_END / (0.25 * h)).ceil() as u64;
    (T_END / steps as f64, steps)
}

fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn periodic_error(n: usize) -> f64 {
    let l = 2.0 * PI;
    let (dt, steps) = steps_for(n, l);
    let cfg = NsConfig {
        nx: n,
        ny: n,
        x: [0.0, l],
        y: [0.0, l],
        nu: NU,
        dt,
        body_force: [0.0, 0.0],
        sides: [SideKind::Periodic; 4],
    };
    let mut s = NsSolver::new(cfg).unwrap();
    s.set_velocity(|x, y| tg(x, y, 0.0));
    s.advance(steps).unwrap();
    assert!(s.max_divergence() < 1e-8);
    max_face_error(&s, n, l)
}

/// Samples of the exact velocity at time t along a side, at every half cell (so the solver's
/// interpolation is exact at its boundary points).
fn side_samples(side: Side, n: usize, l: f64, t: f64) -> Vec<[f64; 4]> {
    let h = l / n as f64;
    (0..=2 * n)
        .map(|k| {
            let a = k as f64 * 0.5 * h;
            let (x, y) = match side {
                Side::Left => (0.0, a),
                Side::Right => (l, a),
                Side::Bottom => (a, 0.0),
                Side::Top => (a, l),
            };
            let [u, v] = tg(x, y, t);
            [x, y, u, v]
        })
        .collect()
}

fn box_error(n: usize) -> f64 {
    let l = PI;
    let (dt, steps) = steps_for(n, l);
    let cfg = NsConfig {
        nx: n,
        ny: n,
        x: [0.0, l],
        y: [0.0, l],
        nu: NU,
        dt,
        body_force: [0.0, 0.0],
        sides: [
            SideKind::Wall,
            SideKind::Wall,
            SideKind::Coupled,
            SideKind::Coupled,
        ],
    };
    let mut s = NsSolver::new(cfg).unwrap();
    s.set_velocity(|x, y| tg(x, y, 0.0));
    for _ in 0..steps {
        let t_next = s.time() + dt;
        for side in [Side::Left, Side::Right, Side::Bottom, Side::Top] {
            s.set_side_samples(side, &side_samples(side, n, l, t_next))
                .unwrap();
        }
        // The exact data carry no net flux (round-off aside).
        assert!(s.last_flux_correction().abs() < 1e-12);
        s.step().unwrap();
    }
    assert!(s.max_divergence() < 1e-8);
    max_face_error(&s, n, l)
}

#[test]
fn taylor_green_periodic_second_order() {
    let errors: Vec<f64> = [16, 32, 64].iter().map(|&n| periodic_error(n)).collect();
    let p = orders(&errors);
    println!("Taylor-Green periodic: max errors {errors:?}, orders {p:.3?}");
    assert!(
        p.iter().all(|&p| p >= 1.8),
        "orders {p:?} (errors {errors:?})"
    );
}

#[test]
fn taylor_green_dirichlet_box_second_order() {
    let errors: Vec<f64> = [16, 32, 64].iter().map(|&n| box_error(n)).collect();
    let p = orders(&errors);
    println!("Taylor-Green in a Dirichlet box: max errors {errors:?}, orders {p:.3?}");
    assert!(
        p.iter().all(|&p| p >= 1.8),
        "orders {p:?} (errors {errors:?})"
    );
}
