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
