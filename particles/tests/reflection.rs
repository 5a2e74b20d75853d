//! Specular reflection kinematics, Eq. (6).

mod common;
use common::NoForce;
use particles::reflection::reflect;
use particles::{Face, FaceSpec, SimBox, System, SystemConfig};

#[test]
fn wall_at_rest_mirrors_position_and_normal_velocity() {
    // x_old = 0.02, v = -10, dt = 0.005 -> x_new = -0.03; hits at t' = 0.002
    let (x, v) = reflect(0.02, -0.03, -10.0, 0.0, 0.0, 0.005).unwrap();
    assert!((x - 0.03).abs() < 1e-15, "{x}");
    assert_eq!(v, 10.0);
}

#[test]
fn moving_boundary_uses_its_frame() {
    // boundary at 1.0 moving with v_bc = 2 (normal); particle at 0.99 with v = 6, dt = 0.01.
    // t' = (x - x_bc)/(v_bc - v) = (0.99 - 1)/(2 - 6) = 0.0025
    // v' = 2 v_bc - v = -2;  x' = 0.99 + t' 6 + (dt - t')(-2) = 0.99 + 0.015 - 0.015 = 0.99
    let (x, v) = reflect(0.99, 0.99 + 0.06, 6.0, 1.0, 2.0, 0.01).unwrap();
    assert!((x - 0.99).abs() < 1e-14, "{x}");
    assert_eq!(v, -2.0);
    // no crossing within the step -> None
    assert!(reflect(0.5, 0.51, 1.0, 1.0, 0.0, 0.01).is_none());
}

/// Free particles in a slab with moving walls: only the normal component changes, the
/// tangential components are untouched and all particles stay inside.
#[test]
fn system_reflection_changes_only_the_normal_component() {
    let bx = SimBox::new([4.0, 3.0, 4.0], [true, false, true]);
    let mut lo = FaceSpec::wall(Face::YLo, [0.0; 3]);
    let mut hi = FaceSpec::wall(Face::YHi, [5.0, 0.0, 0.0]);
    for f in [&mut lo, &mut hi] {
        f.shear = None;
        f.pressure = false;
    }
    let cfg = SystemConfig {
        integrator: particles::GrootWarren::new(0.01),
        ..SystemConfig::default()
    };
    let mut s = System::new(NoForce, bx, vec![lo, hi], cfg).unwrap();
    s.fill_random(200);
    let v0: Vec<_> = (0..s.p.len()).map(|i| (s.p.tag[i], s.p.vel(i))).collect();
    let mut flips = 0;
    s.run(300);
    for (tag, v) in v0 {
        let i = s.p.tag.iter().position(|&t| t == tag).unwrap();
        let w = s.p.vel(i);
        assert_eq!(w[0], v[0]);
        assert_eq!(w[2], v[2]);
        assert_eq!(w[1].abs(), v[1].abs());
        if w[1] != v[1] {
            flips += 1;
        }
        assert!(s.p.y[i] >= 0.0 && s.p.y[i] <= 3.0);
    }
    assert!(flips > 50, "expected many reflections, got {flips}");
}
