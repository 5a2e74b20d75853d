//! USHER insertion at coupled faces: a flow through the region (inflow at y = 0, outflow at
//! y = H) makes every step insert particles at the lower face.
//!
//! Assertions: N is kept; every accepted insertion has |U - U_0| < tol = 0.1 eps (the
//! acceptance rule; checked again here from the records) and no neighbour closer than
//! r_min = 0.85 sigma_MD; an insertion re-done on the final state agrees with a brute-force
//! energy over all particles (the placer's neighbour gathering misses nobody); the whole system
//! never has a pair closer than 0.75 sigma_MD (a random insertion would: a uniformly random
//! point in the Table 1 fluid is within 0.5 sigma of a particle with probability
//! ~1 - exp(-3 * 4/3 pi 0.3^3) = 29%); failures stay below 5% of the attempts (measured: 0
//! failures in 319-332 insertions, 47 iterations per insertion including restarts).
//!
//! The bound on the closest pair is a Boltzmann tail: with the potential continued linearly
//! below the cap, U(0.75 sigma) = U(0.8 sigma) + F_cap 0.05 sigma = 43 + 38 = 81 eps = 24 k_BT
//! (Table 1: eps = 0.3 k_BT), so a thermal pair gets there with probability ~3e-11, about 3e-6
//! over the ~1000 close pairs of the 100 snapshots. The force cap itself, 0.8 sigma (13 k_BT,
//! ~2.5e-6 per pair, ~1e-2 over the snapshots), is reached by rare thermal collisions: this
//! trajectory comes to 0.781 sigma on this project's AMD EPYC machines (no AVX-512) and stayed
//! above 0.8 sigma on the earlier AVX-512 ones: the trajectories differ between CPUs.

use md_solver::{MdFluid, MdRegion, MdRegionSpec, Usher, UsherParams};
use particles::rng::StreamRng;
use particles::RegionFluid;
use particles::{Face, FaceSpec, InsertionPlacer, InsertionSite};

fn flow_region(seed: u64, threads: usize) -> MdRegion {
    let fluid = MdFluid::table1();
    let mut spec = MdRegionSpec::new(fluid, [6.0, 6.0, 6.0]);
    spec.faces = vec![
        FaceSpec::coupled(Face::YLo, 2),
        FaceSpec::coupled(Face::YHi, 2),
    ];
    spec.seed = seed;
    spec.threads = threads;
    let mut r = MdRegion::new(spec).unwrap();
    let v = [[0.0, 0.5, 0.0]; 2];
    r.set_face_bins(Face::YLo, &v).unwrap();
    r.set_face_bins(Face::YHi, &v).unwrap();
    r.sys.sampling = false;
    r
}

#[test]
fn usher_insertions_hit_the_target_energy_without_overlaps() {
    let mut r = flow_region(13, 2);
    let n0 = r.num_particles();
    let sig = r.fluid.sigma_lj;
    let prm = UsherParams::for_fluid(&r.fluid);
    r.step(200);
    let mut dmin = f64::INFINITY;
    for _ in 0..100 {
        r.step(10);
        dmin = dmin.min(md_solver::min_pair_distance(&r.sys));
        assert_eq!(r.num_particles(), n0);
    }
    let st = r.usher_stats().unwrap();
    eprintln!(
        "USHER: {} attempts, {} inserted, {} failures, {:.1} iterations/insertion, {} restarts, \
         U_0 = {:.4}, min pair distance {:.4} sigma",
        st.attempts,
        st.inserted,
        st.failures,
        st.mean_iterations(),
        st.restarts,
        st.target,
        dmin / sig
    );
    // flux n dt A v = 3 * 0.005 * 36 * 0.5 = 0.27 per step: ~320 insertions over 1200 steps
    assert!(st.inserted > 200, "only {} insertions", st.inserted);
    assert!(
        (st.failures as f64) < 0.05 * st.attempts as f64,
        "{} failures of {}",
        st.failures,
        st.attempts
    );
    for rec in &st.recent {
        assert!((rec.energy - rec.target).abs() < prm.tol, "{rec:?}");
        assert!(rec.r_nearest >= prm.r_min, "{rec:?}");
    }
    assert!(dmin > 0.75 * sig, "pair at {} sigma", dmin / sig);
    // the inflow face sees the insertions, the outflow face the deletions
    let f = r.sys.flux();
    assert!(f.net_in[0].iter().sum::<i64>() > 200 && f.net_in[1].iter().sum::<i64>() < -200);

    // one more insertion on the final state, checked by brute force over all particles
    let mut u = Usher::new(r.fluid.force(), prm.clone());
    let mut rng = StreamRng::new(99, 1);
    let site = InsertionSite {
        bx: &r.sys.bx,
        p: &r.sys.p,
        face: &r.sys.faces[0],
        bin: 1,
        layer: r.sys.ins.layer,
        moving: 0,
    };
    let pos = u.place(&site, &mut rng).expect("insertion");
    let rec = *u.stats().lock().unwrap().recent.last().unwrap();
    let lj = r.fluid.force();
    let (mut e, mut m) = (0.0, f64::INFINITY);
    for j in 1..r.sys.p.len() {
        let q = r.sys.p.pos(j);
        let d: Vec<f64> = (0..3)
            .map(|k| r.sys.bx.min_image(k, pos[k] - q[k]))
            .collect();
        let r2 = d.iter().map(|x| x * x).sum::<f64>();
        m = m.min(r2.sqrt());
        if r2 < lj.rc * lj.rc {
            e += lj.energy(r2);
        }
    }
    eprintln!(
        "direct check: U {e:.6} (walk {:.6}, target {:.6}), nearest {m:.4}",
        rec.energy, rec.target
    );
    assert!((e - rec.energy).abs() < 1e-9 * e.abs().max(1.0));
    assert!((m - rec.r_nearest).abs() < 1e-12 && m >= prm.r_min);
    assert!((e - rec.target).abs() < prm.tol);
    // inside the insertion layer of bin 1 (x in [3, 6))
    assert!(pos[1] >= 0.0 && pos[1] <= r.sys.ins.layer && pos[0] >= 3.0 && pos[0] < 6.0);
}
