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
    let net_lo: i64 = s.flux.net_in[0].iter().sum();
    let net_hi: i64 = s.flux.net_in[1].iter().sum();
    assert!(
        (net_lo as f64 - mu).abs() < 5.0 * mu.sqrt(),
        "net in at y-lo {net_lo}, expected {mu}"
    );
    assert!(
        (net_hi as f64 + mu).abs() < 5.0 * mu.sqrt(),
        "net in at y-hi {net_hi}, expected -{mu}"
    );
    assert_eq!(net_lo + net_hi, 0);
    assert_eq!(s.flux.inserted, s.flux.deleted);
    // churn stays of the order of the flux
    assert!(
        (s.flux.inserted as f64) < 4.0 * mu,
        "inserted {}",
        s.flux.inserted
    );
    // tags stay unique
    let mut t = s.p.tag.clone();
    t.sort();
    t.dedup();
    assert_eq!(t.len(), n0);
}
