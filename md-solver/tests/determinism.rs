//! Bit-for-bit reproducibility for a fixed seed on 1 and 2 threads (walled and coupled regions,
//! the latter with USHER insertions), and momentum conservation to round-off in a periodic box.

use md_solver::{MdFluid, MdRegion, MdRegionSpec};
use particles::cli::testing::{
    assert_kernels_agree, assert_reproducible, assert_walled_face_bin_checks,
};
use particles::cli::testing::{
    assert_pair_batch_equals_pair, run_with_kernel, state_bits, StateBits,
};
use particles::rng::StreamRng;
use particles::RegionFluid;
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

/// A walled region refuses bins of a face it lacks and a wrong bin count.
#[test]
fn set_face_bins_checks_face_and_bin_count() {
    assert_walled_face_bin_checks(MdFluid::table1());
}

/// A walled, sheared MD region (and a periodic one, where the list's minimum image matters)
/// runs to the same bits with every kernel this CPU runs (AVX2, AVX-512, NEON) as with the
/// scalar one, with the thermostat and without it.
#[test]
fn vector_and_scalar_kernels_agree_bit_for_bit() {
    for (walled, thermostat) in [(true, true), (false, true), (false, false)] {
        let what = format!("walled {walled}, thermostat {thermostat}");
        assert_kernels_agree(&what, |kernel| {
            let mut fluid = MdFluid::table1();
            fluid.thermostat = thermostat;
            let mut spec = MdRegionSpec::new(fluid, [4.0, 5.0, 4.0]);
            if walled {
                spec = spec.with_y_walls([0.0; 3], [1.0, 0.0, 0.0]);
            }
            spec.threads = 2;
            spec.seed = 5;
            let mut r = MdRegion::new(spec).unwrap();
            run_with_kernel(&mut r.sys, kernel, 100)
        });
    }
}

/// The batched LJ + thermostat force (thermostat branch once per batch, the cap as a select)
/// is `pair` bit for bit, with and without the thermostat, over r from inside the cap to the
/// last double below r_c (one pair in seven inside the cap radius 0.48, r² < 0.2304).
#[test]
fn pair_batch_equals_pair_bit_for_bit() {
    let mut rng = StreamRng::new(4, 5);
    for thermostat in [true, false] {
        let mut fluid = MdFluid::table1();
        fluid.thermostat = thermostat;
        let what = format!("thermostat {thermostat}");
        assert_pair_batch_equals_pair(&fluid.force(), &mut rng, |u| 0.1 + 0.9 * u, &what);
    }
}
