//! A system saved mid-run and restored into a freshly built one continues bit for bit: the
//! same positions, velocities, forces, tags, insertions and adaptive-force strengths as the
//! system that kept running. A state of another box is refused.

mod common;
use common::TestDpd;
use particles::{Face, FaceSpec, SimBox, System, SystemConfig};

fn build(len: [f64; 3]) -> System<TestDpd> {
    let bx = SimBox::new(len, [true, false, true]);
    let mut lo = FaceSpec::coupled(Face::YLo, 2);
    let mut hi = FaceSpec::coupled(Face::YHi, 2);
    lo.velocity = [0.3, 0.5, 0.0];
    hi.velocity = [-0.2, 0.5, 0.0];
    for f in [&mut lo, &mut hi] {
        f.pressure = false;
        f.shear = Some(particles::AdaptiveShearParams {
            m: 20,
            ..Default::default()
        });
    }
    let cfg = SystemConfig {
        threads: 2,
        ..SystemConfig::default()
    };
    System::new(TestDpd::default(), bx, vec![lo, hi], cfg).expect("system")
}

#[test]
fn restored_system_continues_bit_for_bit() {
    let mut a = build([4.0, 6.0, 4.0]);
    a.fill_density();
    a.run(150);
    a.reset_window();
    a.run(7); // mid-window: the sampling accumulators travel too
    let mut state = Vec::new();
    a.save_state(&mut state).expect("save");
    let mut b = build([4.0, 6.0, 4.0]);
    b.fill_density();
    b.restore_state(&mut &state[..]).expect("restore");
    a.run(200);
    b.run(200);
    assert!(a.flux().inserted > 0, "the run must exercise insertion");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (x, y) in [
        (&a.p.x, &b.p.x),
        (&a.p.y, &b.p.y),
        (&a.p.z, &b.p.z),
        (&a.p.vx, &b.p.vx),
        (&a.p.vy, &b.p.vy),
        (&a.p.vz, &b.p.vz),
        (&a.p.fx, &b.p.fx),
        (&a.p.fy, &b.p.fy),
        (&a.p.fz, &b.p.fz),
    ] {
        assert_eq!(bits(x), bits(y));
    }
    assert_eq!(a.p.tag, b.p.tag);
    assert_eq!(a.step, b.step);
    assert_eq!(a.flux().net_in, b.flux().net_in);
    assert_eq!(a.flux().inserted, b.flux().inserted);
    for slot in 0..a.faces.len() {
        let (sa, sb) = (
            a.shear_at(slot).expect("shear"),
            b.shear_at(slot).expect("shear"),
        );
        assert!(sa.updates > 0);
        assert_eq!(sa.c, sb.c);
        assert_eq!(sa.updates, sb.updates);
    }
    let pts = [[1.0, 1.0], [2.0, 3.0], [3.0, 5.5]];
    let (sa, sb) = (a.sample(&pts, [4.0, 0.5]), b.sample(&pts, [4.0, 0.5]));
    for (p, q) in sa.iter().zip(&sb) {
        assert_eq!(
            (p.u.to_bits(), p.v.to_bits(), p.count),
            (q.u.to_bits(), q.v.to_bits(), q.count)
        );
    }
    // a state of another box is refused, and the system is left as it was
    let mut c = build([4.0, 7.0, 4.0]);
    c.fill_density();
    let n = c.p.len();
    let e = c.restore_state(&mut &state[..]).expect_err("another box");
    assert!(e.to_string().contains("box"), "{e}");
    assert_eq!(c.p.len(), n);
}
