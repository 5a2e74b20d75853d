//! A walled DPD region is bit-for-bit reproducible for a fixed seed, on 1 and 2 threads.

use dpd_solver::{DpdFluid, DpdRegion, DpdRegionSpec};
use particles::cli::testing::{
    assert_kernels_agree, assert_reproducible, assert_walled_face_bin_checks,
};
use particles::cli::testing::{
    assert_pair_batch_equals_pair, run_with_kernel, state_bits, StateBits,
};
use particles::rng::StreamRng;
use particles::Face;
use particles::RegionFluid;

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

/// A walled region refuses bins of a face it lacks and a wrong bin count.
#[test]
fn set_face_bins_checks_face_and_bin_count() {
    assert_walled_face_bin_checks(DpdFluid::table1());
}

/// The batched pair force (one weight branch per batch, vector code where the CPU has it) is
/// `pair` bit for bit, for every weight kind, over r up to the last double below r_c.
#[test]
fn pair_batch_equals_pair_bit_for_bit() {
    let mut rng = StreamRng::new(4, 4);
    for k in [1.0, 0.5, 0.25, 0.221, 1.7] {
        let mut fluid = DpdFluid::table1();
        fluid.k = k;
        let what = format!("k {k}");
        assert_pair_batch_equals_pair(&fluid.force(), &mut rng, |u| u.max(1e-6), &what);
    }
}

/// A walled, sheared DPD region runs to the same bits with every kernel this CPU runs (AVX2,
/// AVX-512, NEON) as with the scalar one, for the k = 1, Table 1 (k = 0.221) and Table 2
/// (k = 1/4) weights.
#[test]
fn vector_and_scalar_kernels_agree_bit_for_bit() {
    for (name, fluid) in [
        ("k=1", {
            let mut f = DpdFluid::table1();
            f.k = 1.0;
            f
        }),
        ("table1", DpdFluid::table1()),
        ("table2", DpdFluid::table2()),
    ] {
        assert_kernels_agree(name, |kernel| {
            let mut spec = DpdRegionSpec::new(fluid.clone(), [4.0, 5.0, 4.0])
                .with_y_walls([0.0; 3], [1.0, 0.0, 0.0]);
            spec.threads = 2;
            let mut r = DpdRegion::new(spec).unwrap();
            run_with_kernel(&mut r.sys, kernel, 100)
        });
    }
}
