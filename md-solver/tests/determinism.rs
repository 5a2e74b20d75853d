//! Bit-for-bit reproducibility for a fixed seed on 1 and 2 threads (walled and coupled regions,
//! the latter with USHER insertions), and momentum conservation to round-off in a periodic box.

use md_solver::{MdFluid, MdRegion, MdRegionSpec};
use particles::cli::testing::{assert_face_bin_checks, assert_reproducible, state_bits, StateBits};
use particles::{Face, FaceSpec};

/// Final state and USHER iterations of 200 steps of a walled (or coupled) box.
fn run(threads: usize, seed: u64, coupled: bool) -> (StateBits, u64) {
    let mut spec = MdRegionSpec::new(MdFluid::table1(), [4.0, 5.0, 4.0])
        .with_y_walls([0.0; 3], [1.0, 0.0, 0.0]);
    if coupled {
        spec.faces = vec![
            FaceSpec::coupled(Face::YLo, 2),
            FaceSpec::coupled(Face::YHi, 2),
        ];
    }
    spec.seed = seed;
    spec.threads = threads;
    let mut r = MdRegion::new(spec).unwrap();
    if coupled {
        r.set_face_bins(Face::YLo, &[[0.0, 1.0, 0.0]; 2]).unwrap();
        r.set_face_bins(Face::YHi, &[[0.0, 1.0, 0.0]; 2]).unwrap();
    }
    r.step(200);
    let ins = r.usher_stats().map(|s| s.iterations).unwrap_or(0);
    (state_bits(&r.sys), ins)
}

#[test]
fn md_region_is_deterministic_across_runs_and_thread_counts() {
    for coupled in [false, true] {
        let a = assert_reproducible(|threads, seed| run(threads, seed, coupled));
        assert!(!coupled || a.1 > 0, "no USHER insertions happened");
    }
}

/// The LJ + thermostat pair forces are antisymmetric with symmetric noise, so the total force
/// is round-off (1e-12 of sum |F|) and the momentum drift over 200 steps stays below 1e-10.
#[test]
fn total_momentum_is_conserved_to_round_off() {
    let mut spec = MdRegionSpec::new(MdFluid::table1(), [5.0, 5.0, 5.0]);
    spec.threads = 2;
    spec.seed = 11;
    let mut r = MdRegion::new(spec).unwrap();
    r.step(1);
    let p0 = r.sys.p.momentum();
    for _ in 0..200 {
        r.step(1);
        let fabs = r.sys.p.fx.iter().map(|x| x.abs()).sum::<f64>();
        let tot: f64 = r.sys.p.fx.iter().sum();
        assert!(tot.abs() < 1e-12 * fabs, "total force {tot} vs {fabs}");
    }
    let p1 = r.sys.p.momentum();
    for a in 0..3 {
        assert!(
            (p1[a] - p0[a]).abs() < 1e-10,
            "momentum drift {}",
            p1[a] - p0[a]
        );
    }
}

#[test]
fn set_face_bins_checks_face_and_bin_count() {
    let spec =
        MdRegionSpec::new(MdFluid::table1(), [4.0, 4.0, 4.0]).with_y_walls([0.0; 3], [0.0; 3]);
    let mut r = MdRegion::new(spec).unwrap();
    assert_face_bin_checks(|face, v| r.set_face_bins(face, v));
}
