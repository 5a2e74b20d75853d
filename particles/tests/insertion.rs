//! Insertion and deletion at coupled boundaries keep N constant and realise the flux.

mod common;
use common::TestDpd;
use particles::{Face, FaceKind, FaceSpec, SimBox, System, SystemConfig};

/// Flow through the box along y: inflow v_n = 0.5 at y-lo, outflow 0.5 at y-hi, two bins per
/// face. N must stay exactly constant and the number of insertions must match n dt A v_n per
/// step. Over the run the expected net count through each face is mu = n A v_n T
/// = 3 * 16 * 0.5 * 2.5 = 60; stochastic rounding (Poisson-like, sd <= sqrt(mu)) plus the
/// bounded running balance gives a net count within 5 sqrt(mu) of mu. Particles that leave
/// through the outflow face after the moving-frame reflection count as deletions there.
#[test]
fn insertion_and_deletion_keep_n_and_match_flux() {
    let bx = SimBox::new([4.0, 6.0, 4.0], [true, false, true]);
    let mut lo = FaceSpec::coupled(Face::YLo, 2);
    let mut hi = FaceSpec::coupled(Face::YHi, 2);
    lo.velocity = [0.0, 0.5, 0.0];
    hi.velocity = [0.0, 0.5, 0.0];
    for f in [&mut lo, &mut hi] {
        f.pressure = false;
        f.shear = None;
    }
    assert_eq!(lo.kind, FaceKind::Coupled);
    let mut s = System::new(
        TestDpd::default(),
        bx,
        vec![lo, hi],
        SystemConfig::default(),
    )
    .unwrap();
    s.fill_density();
    // start the fluid moving with the boundary
    for v in s.p.vy.iter_mut() {
        *v += 0.5;
    }
    s.invalidate_forces();
    let n0 = s.p.len();
    let steps = 500;
    for _ in 0..steps {
        s.run(1);
        assert_eq!(s.p.len(), n0);
        for i in 0..s.p.len() {
            assert!(s.p.y[i] >= 0.0 && s.p.y[i] <= 6.0);
        }
    }
    let mu = 3.0 * 16.0 * 0.5 * steps as f64 * 0.005;
    let net_lo: i64 = s.flux().net_in[0].iter().sum();
    let net_hi: i64 = s.flux().net_in[1].iter().sum();
    assert!(
        (net_lo as f64 - mu).abs() < 5.0 * mu.sqrt(),
        "net in at y-lo {net_lo}, expected {mu}"
    );
    assert!(
        (net_hi as f64 + mu).abs() < 5.0 * mu.sqrt(),
        "net in at y-hi {net_hi}, expected -{mu}"
    );
    assert_eq!(net_lo + net_hi, 0);
    assert_eq!(s.flux().inserted, s.flux().deleted);
    // churn stays of the order of the flux
    assert!(
        (s.flux().inserted as f64) < 4.0 * mu,
        "inserted {}",
        s.flux().inserted
    );
    // tags stay unique
    let mut t = s.p.tag.clone();
    t.sort();
    t.dedup();
    assert_eq!(t.len(), n0);
}

/// A particle that leaves through the corner of two outflow faces in one step is one exit and
/// one deletion (counted at the first face, x), not one per face (and is re-inserted once). The particle at (0.001,
/// 0.001) moves with (-2, -2); both faces move outward with 1, so the reflection in their frame
/// (6) leaves it at -0.001 along both axes.
#[test]
fn a_corner_exit_is_one_deletion() {
    let bx = SimBox::new([4.0, 4.0, 4.0], [false, false, true]);
    let mut faces = Vec::new();
    for (face, v) in [
        (Face::XLo, [-1.0, 0.0, 0.0]),
        (Face::XHi, [0.0; 3]),
        (Face::YLo, [0.0, -1.0, 0.0]),
        (Face::YHi, [0.0; 3]),
    ] {
        let mut f = FaceSpec::coupled(face, 1);
        f.velocity = v;
        f.pressure = false;
        f.shear = None;
        faces.push(f);
    }
    let mut s = System::new(TestDpd::default(), bx, faces, SystemConfig::default()).unwrap();
    s.p.push([0.001, 0.001, 2.0], [-2.0, -2.0, 0.0]);
    s.p.push([2.0, 2.0, 2.0], [0.0, 0.0, 0.0]);
    s.invalidate_forces();
    s.run(1);
    assert_eq!((s.flux().deleted, s.flux().inserted), (1, 1));
    assert_eq!(s.p.len(), 2);
    for i in 0..2 {
        let q = s.p.pos(i);
        assert!(
            (0.0..=4.0).contains(&q[0]) && (0.0..=4.0).contains(&q[1]),
            "{q:?}"
        );
    }
}
