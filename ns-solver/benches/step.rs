//! Cost per step and per cell of the lid-driven cavity (Re = 100, CFL 0.6) at 128² and 256²,
//! and of one pressure Poisson solve from zero to a relative residual of 1e-10.
//!
//! `cargo bench -p ns-solver --bench step`
//! (criterion reports time per iteration and elements/s = cells/s).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ns_solver::{Multigrid, NsConfig, NsSolver, Side, SideKind, Stencil};
use std::hint::black_box;
use std::time::Duration;

fn cavity(n: usize) -> NsSolver {
    let cfg = NsConfig {
        nx: n,
        ny: n,
        x: [0.0, 1.0],
        y: [0.0, 1.0],
        nu: 0.01,
        dt: 0.6 / n as f64,
        body_force: [0.0, 0.0],
        sides: [SideKind::Wall; 4],
    };
    let mut s = NsSolver::new(cfg).expect("cavity config");
    s.set_side_uniform(Side::Top, 1.0, 0.0).expect("lid");
    // A developed (not impulsive) flow: one time unit.
    s.advance((n as f64 / 0.6) as u64).expect("spin-up");
    s
}

fn bench_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("cavity_step");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    for n in [128usize, 256] {
        let mut s = cavity(n);
        let st = s.last_solve_stats();
        eprintln!(
            "cavity {n}^2: CG iterations per step u/v/p = {}/{}/{}, pressure levels {}",
            st[0].iterations,
            st[1].iterations,
            st[2].iterations,
            s.pressure_levels()
        );
        g.throughput(Throughput::Elements((n * n) as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| s.step().expect("step"))
        });
    }
    g.finish();
}

fn bench_poisson(c: &mut Criterion) {
    let mut g = c.benchmark_group("poisson_solve_1e-10");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    for n in [128usize, 256, 512] {
        let h = 1.0 / n as f64;
        let mut mg = Multigrid::new(
            Stencil::neumann_laplacian(n, n, [h, h], [false, false]),
            0.0,
        );
        let mut seed = 12345u64;
        let b: Vec<f64> = (0..n * n)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let mut x = vec![0.0; n * n];
        let st = mg.solve(&mut x, &b, 1e-10, 0.0, 100);
        eprintln!(
            "poisson {n}^2: {} levels, {} CG iterations to {:.1e}",
            mg.levels(),
            st.iterations,
            st.rel_residual
        );
        g.throughput(Throughput::Elements((n * n) as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
            bch.iter(|| {
                x.fill(0.0);
                black_box(mg.solve(&mut x, &b, 1e-10, 0.0, 100))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_step, bench_poisson);
criterion_main!(benches);
