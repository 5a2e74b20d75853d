//! Transient channel flows against the exact series of `reference/exact-solutions.md`:
//! impulsively started Couette flow and body-force Poiseuille start-up, periodic in x with a
//! few cells, walls in y.

use ns_solver::{NsConfig, NsSolver, Side, SideKind};

const H: f64 = 1.0;
const NU: f64 = 0.5;

fn channel(ny: usize, dt: f64, g: f64) -> NsSolver {
    let cfg = NsConfig {
        nx: 4,
        ny,
        x: [0.0, 0.25],
        y: [0.0, H],
        nu: NU,
        dt,
        body_force: [g, 0.0],
        sides: [
            SideKind::Periodic,
            SideKind::Periodic,
            SideKind::Wall,
            SideKind::Wall,
        ],
    };
    NsSolver::new(cfg).expect("valid channel config")
}

/// Couette start-up, upper plate U: series with exponentially decaying terms (1e-16 cut-off).
fn couette_exact(y: f64, t: f64, u: f64) -> f64 {
    let tau = NU * t / (H * H);
    let eta = y / H;
    let mut s = 0.0;
    for n in 1..200_000 {
        let nf = n as f64;
        let e = (-nf * nf * std::f64::consts::PI.powi(2) * tau).exp();
        if e < 1e-17 {
            break;
        }
        let sign = if n % 2 == 1 { 1.0 } else { -1.0 };
        s += sign / nf * (nf * std::f64::consts::PI * eta).sin() * e;
    }
    u * (eta - 2.0 / std::f64::consts::PI * s)
}

/// Body-force Poiseuille start-up.
fn poiseuille_exact(y: f64, t: f64, g: f64) -> f64 {
    let tau = NU * t / (H * H);
    let eta = y / H;
    let pi = std::f64::consts::PI;
    let mut s = 0.0;
    for k in 1..100_000 {
        let n = (2 * k - 1) as f64;
        let e = (-n * n * pi * pi * tau).exp();
        if e < 1e-17 {
            break;
        }
        s += (n * pi * eta).sin() / n.powi(3) * e;
    }
    g * H * H / (2.0 * NU) * (eta * (1.0 - eta) - 8.0 / pi.powi(3) * s)
}

/// Relative L2 error of u over the cell centres of the first column.
fn rel_l2(s: &NsSolver, exact: impl Fn(f64) -> f64) -> f64 {
    let ny = s.config().ny;
    let (mut e2, mut r2) = (0.0, 0.0);
    for j in 0..ny {
        let y = (j as f64 + 0.5) * H / ny as f64;
        let d = s.velocity_at(0.0, y)[0] - exact(y);
        e2 += d * d;
        r2 += exact(y).powi(2);
        assert!(s.velocity_at(0.1, y)[1].abs() < 1e-12, "v must stay zero");
    }
    (e2 / r2).sqrt()
}

/// Error budget (second order in space and time): the steady Couette profile is exact on the
/// grid; the decaying modes carry a relative discretisation error of about (π h / H)² / 12
/// (2e-4 on ny = 64) of the transient part, which is ≤ 40 % of the solution at τ = 0.1 and
/// e^{−π²} at τ = 1, plus O((ν dt π² / H²)²) in time. So < 1e-3 at τ = 1 (the brief's bound;
/// in fact ≈ 1e-6) and < 1e-3 at τ = 0.1, where the impulsive start is still felt.
#[test]
fn couette_impulsive_start() {
    let (ny, u_top) = (64, 2.0);
    let t_end = H * H / NU;
    let dt = t_end / 2000.0;
    let mut s = channel(ny, dt, 0.0);
    s.set_side_uniform(Side::Top, u_top, 0.0).unwrap();
    s.advance(200).unwrap();
    let e_early = rel_l2(&s, |y| couette_exact(y, s.time(), u_top));
    s.advance(1800).unwrap();
    assert!((s.time() - t_end).abs() < 1e-9);
    let e_end = rel_l2(&s, |y| couette_exact(y, s.time(), u_top));
    println!("Couette relative L2 error: tau=0.1 {e_early:.2e}, tau=1 {e_end:.2e}");
    assert!(e_early < 1e-3, "tau = 0.1: {e_early}");
    assert!(e_end < 1e-3, "tau = 1: {e_end}");
    // On the moving wall the interpolated velocity is the wall velocity.
    assert!((s.velocity_at(0.1, H)[0] - u_top).abs() < 1e-12);
    assert!(s.velocity_at(0.1, 0.0)[0].abs() < 1e-12);
}

/// The steady parabola is reproduced up to a uniform shift: with ghost walls
/// (`u_ghost = −u_inside`) the discrete solution of ν u'' = −g is exactly the parabola plus
/// g h²/(8ν), a relative L2 error of (h/H)² / (4 √(1/30)) = 1.369 (h/H)², 3.3e-4 on ny = 64.
/// At τ = 1 the remaining transient (e^{−π²}) adds far less, so the error must be < 1e-3 and
/// within 10 % of that prediction.
#[test]
fn poiseuille_body_force_start_up() {
    let (ny, g) = (64, 0.8);
    let t_end = H * H / NU;
    let dt = t_end / 2000.0;
    let mut s = channel(ny, dt, g);
    s.advance(200).unwrap();
    let e_early = rel_l2(&s, |y| poiseuille_exact(y, s.time(), g));
    s.advance(1800).unwrap();
    let e_end = rel_l2(&s, |y| poiseuille_exact(y, s.time(), g));
    println!("Poiseuille relative L2 error: tau=0.1 {e_early:.2e}, tau=1 {e_end:.2e}");
    assert!(e_early < 2e-3, "tau = 0.1: {e_early}");
    assert!(e_end < 1e-3, "tau = 1: {e_end}");
    let predicted = (H / ny as f64).powi(2) / (4.0 * (1.0f64 / 30.0).sqrt());
    assert!(
        (e_end - predicted).abs() < 0.1 * predicted,
        "tau = 1: {e_end} vs predicted {predicted}"
    );
}
