//! A walled DPD region is bit-for-bit reproducible for a fixed seed, on 1 and 2 threads.

use dpd_solver::{DpdFluid, DpdRegion, DpdRegionSpec};
use particles::cli::testing::{assert_face_bin_checks, assert_reproducible, state_bits, StateBits};
use particles::Face;

/// Final state and top-wall shear force of 200 steps of a sheared walled box.
fn run(threads: usize, seed: u64) -> (StateBits, Vec<u64>) {
    let mut spec = DpdRegionSpec::new(DpdFluid::table2(), [4.0, 5.0, 4.0])
        .with_y_walls([0.0; 3], [1.0, 0.0, 0.0]);
    spec.seed = seed;
    spec.threads = threads;
    for f in spec.faces.iter_mut() {
        f.shear.as_mut().unwrap().m = 20;
    }
    let mut r = DpdRegion::new(spec).unwrap();
    r.step(200);
    let c = r.shear(Face::YHi).unwrap().c[0].map(f64::to_bits).to_vec();
    (state_bits(&r.sys), c)
}

#[test]
fn walled_region_is_deterministic_across_runs_and_thread_counts() {
    // the first run may tabulate F_p(h); later ones read it from the cache
    assert_reproducible(run);
}

#[test]
fn set_face_bins_checks_face_and_bin_count() {
    let spec =
        DpdRegionSpec::new(DpdFluid::table1(), [4.0, 4.0, 4.0]).with_y_walls([0.0; 3], [0.0; 3]);
    let mut r = DpdRegion::new(spec).unwrap();
    assert_face_bin_checks(|face, v| r.set_face_bins(face, v));
}

/// The batched pair force (one weight branch per batch, vector code where the CPU has it) is
/// `pair` bit for bit, for every weight kind, over r up to the last double below r_c.
#[test]
fn pair_batch_equals_pair_bit_for_bit() {
    use particles::force::{BatchOut, PairBatch};
    use particles::rng::StreamRng;
    use particles::{PairForce, PairNoise};
    let mut rng = StreamRng::new(4, 4);
    for k in [1.0, 0.5, 0.25, 0.221, 1.7] {
        let mut fluid = DpdFluid::table1();
        fluid.k = k;
        let f = fluid.force();
        let rc2 = f.rc * f.rc;
        let mut b = PairBatch::default();
        for _ in 0..200 {
            b.len = 1 + rng.below(particles::force::BATCH);
            b.lanes = b.len;
            for q in 0..b.len {
                let r2 = if q == 0 {
                    f64::from_bits(rc2.to_bits() - 1) // s rounds to 0 or 2^-53
                } else {
                    rc2 * rng.uniform().max(1e-6)
                };
                let u = [rng.gaussian(), rng.gaussian(), rng.gaussian()];
                let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                b.r2[q] = r2;
                b.dx[q] = u[0] / norm * r2.sqrt();
                b.dy[q] = u[1] / norm * r2.sqrt();
                b.dz[q] = u[2] / norm * r2.sqrt();
                b.dvx[q] = rng.gaussian();
                b.dvy[q] = rng.gaussian();
                b.dvz[q] = rng.gaussian();
                b.key[q] = rng.next_u64();
                b.other[q] = rng.next_u64();
            }
            let mut out = BatchOut::default();
            f.pair_batch(&b, 0.1, &mut out);
            for q in 0..b.len {
                let o = f.pair(
                    b.r2[q],
                    [b.dx[q], b.dy[q], b.dz[q]],
                    [b.dvx[q], b.dvy[q], b.dvz[q]],
                    PairNoise::from_key(b.key[q], b.other[q]),
                    0.1,
                );
                assert_eq!(o.f_over_r.to_bits(), out.f_over_r[q].to_bits(), "k {k}");
                assert_eq!(o.virial.to_bits(), out.virial[q].to_bits(), "k {k}");
            }
        }
    }
}

/// A walled, sheared DPD region runs to the same bits with every kernel this CPU runs (AVX2,
/// AVX-512, NEON) as with the scalar one, for the k = 1, Table 1 (k = 0.221) and Table 2
/// (k = 1/4) weights.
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
    for (name, fluid) in [
        ("k=1", {
            let mut f = DpdFluid::table1();
            f.k = 1.0;
            f
        }),
        ("table1", DpdFluid::table1()),
        ("table2", DpdFluid::table2()),
    ] {
        let run = |kernel: Kernel| {
            let mut spec = DpdRegionSpec::new(fluid.clone(), [4.0, 5.0, 4.0])
                .with_y_walls([0.0; 3], [1.0, 0.0, 0.0]);
            spec.threads = 2;
            let mut r = DpdRegion::new(spec).unwrap();
            r.sys.nlist.set_kernel(kernel);
            assert_eq!(r.sys.nlist.kernel(), kernel);
            r.step(100);
            state_bits(&r.sys)
        };
        let scalar = run(Kernel::Scalar);
        for &k in &vector {
            assert!(run(k) == scalar, "{name}: {k:?} vs scalar kernel");
        }
    }
}
