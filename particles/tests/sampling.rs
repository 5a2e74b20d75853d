//! Sampling statistics on hand-made particle sets (exact answers).

use particles::{Particles, SampleGrid, SimBox};

#[test]
fn sample_mean_variance_count_density() {
    let bx = SimBox::new([4.0, 2.0, 2.0], [true, false, true]);
    let mut g = SampleGrid::new(&bx, 0.5);
    let mut p = Particles::default();
    // cell around (1, 1) of size 1x1: particles with u = 1, 3 (mean 2, var 1), v = 0, 2
    p.push([0.8, 0.9, 0.5], [1.0, 0.0, 0.0]);
    p.push([1.2, 1.3, 1.5], [3.0, 2.0, 0.0]);
    // far away particle
    p.push([3.5, 0.2, 1.0], [10.0, -4.0, 0.0]);
    g.accumulate(&p);
    g.accumulate(&p);
    let s = g.sample(&[[1.0, 1.0], [3.5, 0.25]], [1.0, 1.0]);
    assert_eq!(s[0].count, 4);
    assert!((s[0].u - 2.0).abs() < 1e-12);
    assert!((s[0].v - 1.0).abs() < 1e-12);
    assert!((s[0].var_u - 1.0).abs() < 1e-12);
    assert!((s[0].var_v - 1.0).abs() < 1e-12);
    // 2 particles in a 1 x 1 x 2 cell
    assert!((s[0].density - 1.0).abs() < 1e-12);
    // cell at (3.5, 0.25) clipped to [3, 4) x [0, 0.75): bins y [0, 0.5) fully and [0.5, 1)
    // half, volume 1.0 x 0.75 x 2 = 1.5; one particle per step
    assert_eq!(s[1].count, 2);
    assert!((s[1].u - 10.0).abs() < 1e-12);
    assert!((s[1].density - 1.0 / 1.5).abs() < 1e-12, "{}", s[1].density);
    // a cell off the bin edges takes bins in proportion to its overlap: centred at y = 1.0
    // with height 0.5 it covers half of the bins [0.5, 1) and [1, 1.5), not one of them whole
    let s = g.sample(&[[1.0, 1.0]], [1.0, 0.5]);
    assert_eq!(s[0].count, 2);
    assert!(
        (s[0].u - 2.0).abs() < 1e-12,
        "both particles count with weight 1/2: {}",
        s[0].u
    );
    g.reset();
    assert_eq!(g.sample(&[[1.0, 1.0]], [1.0, 1.0])[0].count, 0);
}

#[test]
fn pressure_table_interpolates_and_vanishes_at_rc() {
    let t = particles::PressureTable {
        key: "t".into(),
        rc: 1.0,
        dh: 0.5,
        h: vec![0.25, 0.75],
        f: vec![2.0, 1.0],
        err: vec![0.0, 0.0],
        samples: 1,
    };
    assert!((t.eval(0.25) - 2.0).abs() < 1e-12);
    assert!((t.eval(0.5) - 1.5).abs() < 1e-12);
    assert!((t.eval(0.875) - 0.5).abs() < 1e-12);
    assert_eq!(t.eval(1.0), 0.0);
    assert!(
        (t.eval(0.1) - 2.3).abs() < 1e-12,
        "linear extrapolation below the first centre"
    );
    assert_eq!(particles::adaptive_shear::weight(0.5, 1.0), 0.0625);
}
