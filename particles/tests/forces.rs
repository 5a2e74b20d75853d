//! The Verlet-list force loop: agrees with direct summation, is antisymmetric, conserves
//! momentum to round-off and is bit-for-bit deterministic across thread counts.

mod common;
use common::TestDpd;
use particles::force::{direct_force_on, GatherParams, PairForce};
use particles::{Face, FaceSpec, SimBox, System, SystemConfig};

fn periodic_system(len: [f64; 3], threads: usize, seed: u64) -> System<TestDpd> {
    let cfg = SystemConfig {
        seed,
        threads,
        ..SystemConfig::default()
    };
    let mut s = System::new(TestDpd::default(), SimBox::periodic(len), vec![], cfg).unwrap();
    s.fill_density();
    s
}

/// A box periodic except along `wall_axis` (x or y), walls at rest there, filled at the
/// fluid's density.
fn walled_system(
    len: [f64; 3],
    wall_axis: Option<usize>,
    threads: usize,
) -> (System<TestDpd>, SimBox) {
    let mut periodic = [true; 3];
    let faces = match wall_axis {
        Some(a) => {
            periodic[a] = false;
            let (lo, hi) = [(Face::XLo, Face::XHi), (Face::YLo, Face::YHi)][a];
            vec![FaceSpec::wall(lo, [0.0; 3]), FaceSpec::wall(hi, [0.0; 3])]
        }
        None => vec![],
    };
    let bx = SimBox::new(len, periodic);
    let cfg = SystemConfig {
        threads,
        ..SystemConfig::default()
    };
    let mut s = System::new(TestDpd::default(), bx, faces, cfg).unwrap();
    s.fill_density();
    (s, bx)
}

/// The Verlet-list force loop (each pair once, slab colours, minimum image) equals the direct
/// O(N^2) sum, also after the particles have moved without a rebuild, on boxes with an even
/// and an odd number of periodic slabs, a box too small for the skin, and walls across and
/// along the slab axis.
#[test]
fn verlet_forces_match_direct_sum() {
    for (len, wall_axis, threads) in [
        ([5.0, 4.0, 3.0], None, 2),
        ([6.0, 4.0, 3.0], None, 3),
        ([2.5, 6.0, 2.0], None, 2),
        ([4.0, 5.0, 3.0], Some(1), 2),
        ([7.9, 3.0, 3.0], Some(0), 2),
    ] {
        let (mut s, bx) = walled_system(len, wall_axis, threads);
        s.run(1);
        let builds = s.nlist.builds();
        s.run(3);
        let moved_without_rebuild = s.nlist.builds() == builds;
        let gp = GatherParams {
            seed: 3,
            step: 17,
            dt: 0.005,
        };
        let vx = s.p.vx.clone();
        let vy = s.p.vy.clone();
        let vz = s.p.vz.clone();
        s.nlist
            .forces(&s.pf, &mut s.p, [&vx, &vy, &vz], gp.seed, gp.step, gp.dt);
        let mut maxf: f64 = 0.0;
        let mut maxerr: f64 = 0.0;
        for i in 0..s.p.len() {
            let d = direct_force_on(&s.pf, &bx, &s.p, [&vx, &vy, &vz], i, gp);
            let g = [s.p.fx[i], s.p.fy[i], s.p.fz[i]];
            for a in 0..3 {
                maxf = maxf.max(d[a].abs());
                maxerr = maxerr.max((d[a] - g[a]).abs());
            }
        }
        assert!(maxf > 1.0, "forces should be non-trivial");
        assert!(
            maxerr < 1e-9 * maxf,
            "verlet vs direct: {maxerr} (max force {maxf}) for {len:?}, walls {wall_axis:?}, \
             moved without rebuild: {moved_without_rebuild}"
        );
    }
}

#[test]
fn pair_force_is_antisymmetric_exactly() {
    use particles::{PairForce, PairNoise};
    let f = TestDpd::default();
    let dr = [0.3, -0.2, 0.45];
    let dv = [1.1, 0.3, -0.7];
    let r2 = dr.iter().map(|x| x * x).sum::<f64>();
    let nij = PairNoise::new(5, 9, 11, 4);
    let nji = PairNoise::new(5, 9, 4, 11);
    let a = f.pair(r2, dr, dv, nij, 0.005f64.sqrt());
    let b = f.pair(r2, dr.map(|x| -x), dv.map(|x| -x), nji, 0.005f64.sqrt());
    for d in dr {
        assert_eq!((a.f_over_r * d).to_bits(), (-(b.f_over_r * -d)).to_bits());
    }
}

/// Newton's third law holds pair by pair (exactly), so the total force and the change of total
/// momentum are round-off: bounded by 1e-12 of the sum of |F| (about N * 1e-16 relative).
#[test]
fn total_momentum_is_conserved_to_round_off() {
    let mut s = periodic_system([6.0, 6.0, 6.0], 2, 11);
    s.run(1);
    let p0 = s.p.momentum();
    let mut fabs = 0.0;
    for _ in 0..200 {
        s.run(1);
        let tot: [f64; 3] = [
            s.p.fx.iter().sum(),
            s.p.fy.iter().sum(),
            s.p.fz.iter().sum(),
        ];
        fabs = s.p.fx.iter().map(|x| x.abs()).sum::<f64>();
        for t in tot {
            assert!(t.abs() < 1e-12 * fabs, "total force {t} vs sum|F| {fabs}");
        }
    }
    let p1 = s.p.momentum();
    for a in 0..3 {
        assert!(
            (p1[a] - p0[a]).abs() < 1e-10,
            "momentum drift {} (sum|F| {fabs})",
            p1[a] - p0[a]
        );
    }
}

fn state_bits(s: &System<TestDpd>) -> Vec<(u64, [u64; 6])> {
    let mut v: Vec<_> = (0..s.p.len())
        .map(|i| {
            (
                s.p.tag[i],
                [
                    s.p.x[i].to_bits(),
                    s.p.y[i].to_bits(),
                    s.p.z[i].to_bits(),
                    s.p.vx[i].to_bits(),
                    s.p.vy[i].to_bits(),
                    s.p.vz[i].to_bits(),
                ],
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn deterministic_for_seed_and_across_thread_counts() {
    let run = |threads, seed| {
        let mut s = periodic_system([5.0, 5.0, 4.0], threads, seed);
        s.run(150);
        state_bits(&s)
    };
    let a = run(1, 5);
    assert!(a == run(1, 5), "same seed, same threads");
    assert!(a == run(2, 5), "1 vs 2 threads");
    assert!(a == run(3, 5), "1 vs 3 threads");
    assert!(a != run(1, 6), "different seed must differ");
}

/// Groot–Warren with lambda != 1/2 uses separate predicted velocities (permuted with the
/// particles by the cell list): momentum is still conserved to round-off, results are still
/// thread-count independent, and lambda changes the trajectory.
#[test]
fn groot_warren_lambda_is_configurable() {
    let run = |threads, lambda| {
        let cfg = SystemConfig {
            seed: 2,
            threads,
            integrator: particles::GrootWarren::new(0.01).with_lambda(lambda),
            ..SystemConfig::default()
        };
        let mut s = System::new(
            TestDpd::default(),
            SimBox::periodic([5.0, 5.0, 5.0]),
            vec![],
            cfg,
        )
        .unwrap();
        s.fill_density();
        let p0 = s.p.momentum();
        s.run(100);
        let p1 = s.p.momentum();
        for a in 0..3 {
            assert!(
                (p1[a] - p0[a]).abs() < 1e-10,
                "lambda {lambda}: momentum drift {}",
                p1[a] - p0[a]
            );
        }
        state_bits(&s)
    };
    let a = run(1, 0.65);
    assert!(a == run(2, 0.65), "lambda 0.65: 1 vs 2 threads");
    assert!(a != run(1, 0.5), "lambda must matter");
}

/// Every kernel this CPU runs (AVX2, AVX-512, NEON) and the scalar one give bit-identical
/// trajectories (same IEEE operations in the same order), on a periodic box and a walled one.
#[test]
fn vector_and_scalar_kernels_agree_bit_for_bit() {
    use particles::simd::Kernel;
    let vector: Vec<Kernel> = Kernel::available()
        .into_iter()
        .filter(|&k| k != Kernel::Scalar)
        .collect();
    if vector.is_empty() {
        eprintln!("skipped: this CPU has only the scalar kernel");
        return;
    }
    for walled in [false, true] {
        let run = |kernel: Kernel| {
            let (bx, faces) = if walled {
                (
                    SimBox::new([5.0, 4.0, 4.0], [true, false, true]),
                    vec![
                        FaceSpec::wall(Face::YLo, [0.0; 3]),
                        FaceSpec::wall(Face::YHi, [1.0, 0.0, 0.0]),
                    ],
                )
            } else {
                (SimBox::periodic([5.0, 5.0, 4.0]), vec![])
            };
            let cfg = SystemConfig {
                seed: 8,
                threads: 2,
                ..SystemConfig::default()
            };
            let mut s = System::new(TestDpd::default(), bx, faces, cfg).unwrap();
            s.nlist.set_kernel(kernel);
            assert_eq!(s.nlist.kernel(), kernel);
            s.fill_density();
            s.run(150);
            state_bits(&s)
        };
        let scalar = run(Kernel::Scalar);
        for &k in &vector {
            assert!(run(k) == scalar, "walled {walled}: {k:?} vs scalar kernel");
        }
    }
}

/// `run(n)` (one hand-over to the worker threads, as the coupled solvers' `advance`) gives the
/// state of n single steps, bit for bit.
#[test]
fn run_equals_single_steps() {
    let mut a = periodic_system([5.0, 5.0, 4.0], 2, 3);
    let mut b = periodic_system([5.0, 5.0, 4.0], 2, 3);
    a.run(60);
    for _ in 0..60 {
        b.step_once();
    }
    assert!(state_bits(&a) == state_bits(&b));
}

/// Particles moved to new places after the build ([`particles::VerletList::relocated`], what an
/// insertion does) keep the force loop exact without a rebuild: each of their pairs is taken
/// once, from the list or from the cells, so the forces equal the direct sum (to round-off,
/// 1e-9 of the largest force as above). The moves include one to a spot near its old
/// place, two next to each other, one across a periodic seam and one next to a wall; a
/// small periodic axis (two cells) reaches the same cell from both sides. `for_each_pair`
/// visits each pair within r_c once, as the direct count. Past `MAX_JUMPED` moves the list is
/// rebuilt.
#[test]
fn jumped_particles_keep_the_forces_exact_without_a_rebuild() {
    for (len, wall_axis) in [([5.0, 4.0, 3.0], None), ([6.0, 5.0, 2.6], Some(1))] {
        let (mut s, bx) = walled_system(len, wall_axis, 2);
        s.run(2);
        let builds = s.nlist.builds();
        let moves: [(usize, [f64; 3]); 6] = [
            (3, [s.p.x[3] + 0.4, s.p.y[3], s.p.z[3]]),
            (10, [1.0, 1.5, 1.0]),
            (20, [1.3, 1.6, 1.2]),
            (30, [len[0] - 0.05, 2.0, 0.02]),
            (40, [2.5, 0.05, 1.5]),
            (50, [0.5, len[1] - 0.1, len[2] - 0.1]),
        ];
        for &(i, pos) in &moves {
            s.p.set_pos(i, pos);
            s.nlist.relocated(i, pos);
        }
        assert_eq!(s.nlist.jumped(), moves.len());
        let gp = GatherParams {
            seed: 3,
            step: 17,
            dt: 0.005,
        };
        let (vx, vy, vz) = (s.p.vx.clone(), s.p.vy.clone(), s.p.vz.clone());
        s.nlist
            .forces(&s.pf, &mut s.p, [&vx, &vy, &vz], gp.seed, gp.step, gp.dt);
        assert_eq!(s.nlist.builds(), builds, "no rebuild for the moves");
        let (mut maxf, mut maxerr): (f64, f64) = (0.0, 0.0);
        for i in 0..s.p.len() {
            let d = direct_force_on(&s.pf, &bx, &s.p, [&vx, &vy, &vz], i, gp);
            for (a, g) in [s.p.fx[i], s.p.fy[i], s.p.fz[i]].into_iter().enumerate() {
                maxf = maxf.max(d[a].abs());
                maxerr = maxerr.max((d[a] - g).abs());
            }
        }
        assert!(maxf > 1.0, "forces should be non-trivial");
        assert!(
            maxerr < 1e-9 * maxf,
            "with jumped particles: {maxerr} (max force {maxf}) for {len:?}"
        );
        let rc = s.pf.cutoff();
        let mut listed = 0usize;
        s.for_each_pair(rc, |_, _, _, _| listed += 1);
        let mut direct = 0usize;
        for i in 0..s.p.len() {
            for j in i + 1..s.p.len() {
                let d = [0, 1, 2].map(|a| bx.min_image(a, s.p.pos(i)[a] - s.p.pos(j)[a]));
                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rc * rc {
                    direct += 1;
                }
            }
        }
        assert_eq!(listed, direct, "pairs within r_c for {len:?}");
    }
    let mut s = periodic_system([10.0, 10.0, 4.0], 2, 5);
    s.run(1);
    let builds = s.nlist.builds();
    for i in 0..=particles::verlet::MAX_JUMPED {
        let pos = s.p.pos(i);
        s.nlist.relocated(i, pos);
    }
    s.run(1);
    assert!(
        s.nlist.builds() > builds,
        "past MAX_JUMPED the list is rebuilt"
    );
}
