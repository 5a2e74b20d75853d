//! A walled DPD region is bit-for-bit reproducible for a fixed seed, on 1 and 2 threads.

use dpd_solver::{DpdFluid, DpdRegion, DpdRegionSpec};
use particles::Face;

fn run(threads: usize, seed: u64) -> (Vec<(u64, [u64; 6])>, Vec<u64>) {
    let mut spec = DpdRegionSpec::new(DpdFluid::table2(), [4.0, 5.0, 4.0])
        .with_y_walls([0.0; 3], [1.0, 0.0, 0.0]);
    spec.seed = seed;
    spec.threads = threads;
    for f in spec.faces.iter_mut() {
        f.shear.as_mut().unwrap().m = 20;
    }
    let mut r = DpdRegion::new(spec).unwrap();
    r.step(200);
    let p = &r.sys.p;
    let mut v: Vec<_> = (0..p.len())
        .map(|i| {
            (
                p.tag[i],
                [
                    p.x[i].to_bits(),
                    p.y[i].to_bits(),
                    p.z[i].to_bits(),
                    p.vx[i].to_bits(),
                    p.vy[i].to_bits(),
                    p.vz[i].to_bits(),
                ],
            )
        })
        .collect();
    v.sort();
    let c = r.shear(Face::YHi).unwrap().c[0].map(f64::to_bits).to_vec();
    (v, c)
}

#[test]
fn walled_region_is_deterministic_across_runs_and_thread_counts() {
    // the first run may tabulate F_p(h); later ones read it from the cache
    let a = run(1, 9);
    assert!(a == run(1, 9), "same seed and threads differ");
    assert!(a == run(2, 9), "1 and 2 threads differ");
    assert!(a.0 != run(2, 10).0, "different seeds agree");
}

#[test]
fn set_face_bins_checks_face_and_bin_count() {
    let spec =
        DpdRegionSpec::new(DpdFluid::table1(), [4.0, 4.0, 4.0]).with_y_walls([0.0; 3], [0.0; 3]);
    let mut r = DpdRegion::new(spec).unwrap();
    assert!(r.set_face_bins(Face::YHi, &[[2.0, 0.0, 0.0]]).is_ok());
    assert!(r.set_face_bins(Face::YHi, &[[2.0, 0.0, 0.0]; 2]).is_err());
    assert!(r.set_face_bins(Face::XLo, &[[0.0; 3]]).is_err());
}
