//! Conservation and robustness: discrete divergence, exactness of uniform flow, noisy coupled
//! boundary data with a net flux, and the VTK output.

use ns_solver::{NsConfig, NsSolver, Side, SideKind};

fn cfg(n: usize, sides: [SideKind; 4], dt: f64) -> NsConfig {
    NsConfig {
        nx: n,
        ny: n,
        x: [0.0, 1.0],
        y: [0.0, 1.0],
        nu: 0.01,
        dt,
        body_force: [0.0, 0.0],
        sides,
    }
}

/// After each projection |∇·u| is the Poisson residual / c: the solver stops at a relative
/// residual of 1e-10 of c |∇·ũ| (|∇·ũ| ≲ U/h), so |∇·u| h / U < 1e-8 leaves a margin of 100.
#[test]
fn projection_is_divergence_free_to_solver_tolerance() {
    let n = 48;
    let mut s = NsSolver::new(cfg(n, [SideKind::Wall; 4], 0.4 / n as f64)).unwrap();
    s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
    for _ in 0..20 {
        s.advance(10).unwrap();
        let d = s.max_divergence() / n as f64;
        assert!(d < 1e-8, "max |div u| h / U = {d:e} at step {}", s.steps());
    }
}

/// A uniform velocity satisfies the discrete equations exactly (all differences vanish), with
/// Dirichlet inflow/outflow sides or periodic ones; only round-off may appear.
#[test]
fn uniform_flow_stays_exact() {
    let (u0, v0) = (0.7, -0.3);
    for sides in [
        [SideKind::Coupled; 4],
        [SideKind::Periodic; 4],
        [
            SideKind::Periodic,
            SideKind::Periodic,
            SideKind::Wall,
            SideKind::Wall,
        ],
    ] {
        let n = 24;
        let mut s = NsSolver::new(cfg(n, sides, 0.01)).unwrap();
        let v_wall = if sides[2] == SideKind::Wall { 0.0 } else { v0 };
        for side in [Side::Left, Side::Right, Side::Bottom, Side::Top] {
            if sides[side as usize] != SideKind::Periodic {
                s.set_side_uniform(side, u0, v_wall).unwrap();
            }
        }
        s.set_velocity(|_, _| [u0, v_wall]);
        s.advance(100).unwrap();
        assert_eq!(s.last_flux_correction(), 0.0, "{sides:?}");
        for k in 0..=20 {
            let (x, y) = (k as f64 / 20.0, (k as f64 * 0.37).fract());
            let [u, v] = s.velocity_at(x, y);
            assert!(
                (u - u0).abs() < 1e-12 && (v - v_wall).abs() < 1e-12,
                "{sides:?}: ({u}, {v}) at ({x}, {y})"
            );
        }
    }
}

fn noise(seed: &mut u64) -> f64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// Particle data: every step new samples on all four Coupled sides, at the normal-velocity
/// points (cell centres along the side, so the solver's interpolation returns them exactly),
/// with 10 % noise on both components and a bias inflow on the left side. The solver must stay
/// bounded and divergence-free, and report exactly the correction Q / perimeter, Q the net
/// inflow of the data.
#[test]
fn noisy_coupled_data_with_net_flux_is_stable_and_corrected() {
    let n = 32;
    let h = 1.0 / n as f64;
    let mut s = NsSolver::new(cfg(n, [SideKind::Coupled; 4], 0.4 * h)).unwrap();
    let mut seed = 0x9e3779b97f4a7c15u64;
    let (amp, bias) = (0.1, 0.05);
    for step in 0..600 {
        let mut q = 0.0;
        for side in [Side::Left, Side::Right, Side::Bottom, Side::Top] {
            let samples: Vec<[f64; 4]> = (0..n)
                .map(|k| {
                    let a = (k as f64 + 0.5) * h;
                    let (x, y) = match side {
                        Side::Left => (0.0, a),
                        Side::Right => (1.0, a),
                        Side::Bottom => (a, 0.0),
                        Side::Top => (a, 1.0),
                    };
                    let lid = if side == Side::Top { 1.0 } else { 0.0 };
                    let mut u = lid + amp * noise(&mut seed);
                    let v = amp * noise(&mut seed);
                    if side == Side::Left {
                        u += bias;
                    }
                    q += h * match side {
                        Side::Left => u,
                        Side::Right => -u,
                        Side::Bottom => v,
                        Side::Top => -v,
                    };
                    [x, y, u, v]
                })
                .collect();
            s.set_side_samples(side, &samples).unwrap();
        }
        let expected = q / 4.0;
        assert!((s.last_net_inflow() - q).abs() < 1e-13, "step {step}");
        assert!(
            (s.last_flux_correction() - expected).abs() < 1e-13,
            "step {step}: {} vs {expected}",
            s.last_flux_correction()
        );
        s.step().unwrap();
        assert!(
            s.max_divergence() * h < 1e-8,
            "step {step}: div {}",
            s.max_divergence()
        );
    }
    // Bounded: the interior speed stays of the order of the boundary speeds.
    for k in 0..100 {
        let (x, y) = (
            (k % 10) as f64 / 9.0 * 0.9 + 0.05,
            (k / 10) as f64 / 9.0 * 0.9 + 0.05,
        );
        let [u, v] = s.velocity_at(x, y);
        assert!(u.abs() < 1.5 && v.abs() < 1.5, "({u}, {v}) at ({x}, {y})");
    }
}

#[test]
fn vtk_file_has_all_fields() {
    let mut s = NsSolver::new(cfg(8, [SideKind::Wall; 4], 0.05)).unwrap();
    s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
    s.advance(3).unwrap();
    let path = std::env::temp_dir().join(format!("ns-solver-test-{}.vtk", std::process::id()));
    s.write_vtk(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).ok();
    for key in [
        "DATASET STRUCTURED_POINTS",
        "DIMENSIONS 9 9 1",
        "CELL_DATA 64",
        "SCALARS u ",
        "SCALARS v ",
        "SCALARS p ",
        "SCALARS vorticity ",
        "VECTORS velocity",
    ] {
        assert!(text.contains(key), "missing {key}");
    }
    let numbers = text.lines().filter(|l| l.parse::<f64>().is_ok()).count();
    assert_eq!(numbers, 4 * 64);
}

/// Row-parallel loops and per-row partial sums make the result independent of the number of
/// threads: one thread and the default pool must agree bit for bit on a grid large enough to
/// run in parallel (256²).
#[test]
fn results_do_not_depend_on_thread_count() {
    let run = || {
        let n = 256;
        let mut s = NsSolver::new(cfg(n, [SideKind::Wall; 4], 0.4 / n as f64)).unwrap();
        s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
        s.advance(5).unwrap();
        s.cell_fields()
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(run);
    let many = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(run);
    for (a, b) in one.iter().zip(&many) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

/// The smallest admissible grids (2 cells a side) run for every side combination.
#[test]
fn tiny_grids_run() {
    use SideKind::{Coupled, Periodic, Wall};
    for sides in [
        [Wall; 4],
        [Periodic, Periodic, Wall, Coupled],
        [Coupled, Wall, Periodic, Periodic],
        [Periodic; 4],
    ] {
        for (nx, ny) in [(2, 2), (2, 3), (3, 2), (5, 7)] {
            let c = NsConfig {
                nx,
                ny,
                ..cfg(2, sides, 0.05)
            };
            let mut s = NsSolver::new(c).unwrap();
            if sides[3] != Periodic {
                s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
            }
            s.set_velocity(|x, y| [0.1 * y, 0.1 * x]);
            s.advance(20).unwrap();
            assert!(
                s.max_divergence() < 1e-8,
                "{sides:?} {nx}x{ny}: {}",
                s.max_divergence()
            );
        }
    }
}
