//! Boundary models as plug-ins: a region builds the registered models its faces use, in hook
//! order; a checkpoint of a region with other models is refused, naming both sets.

mod common;
use common::TestDpd;
use particles::fix_pressure::PressureForce;
use particles::{Face, FaceSpec, SimBox, System, SystemConfig};

fn build(faces: Vec<FaceSpec>) -> System<TestDpd> {
    let periodic = [true, faces.is_empty(), true];
    let bx = SimBox::new([4.0, 6.0, 4.0], periodic);
    System::new(TestDpd::default(), bx, faces, SystemConfig::default()).expect("system")
}

fn names(s: &System<TestDpd>) -> Vec<&'static str> {
    s.models().iter().map(|m| m.name()).collect()
}

fn walls(shear_and_pressure: bool) -> Vec<FaceSpec> {
    [Face::YLo, Face::YHi]
        .map(|f| {
            let mut w = FaceSpec::wall(f, [0.0; 3]);
            if !shear_and_pressure {
                w.shear = None;
                w.pressure = false;
            }
            w
        })
        .to_vec()
}

#[test]
fn a_region_builds_the_models_its_faces_use_in_hook_order() {
    assert!(names(&build(Vec::new())).is_empty());
    assert_eq!(
        names(&build(walls(true))),
        ["Reflection", "AdaptiveShear", "PressureForce", "Insertion"]
    );
    let plain = build(walls(false));
    assert_eq!(names(&plain), ["Reflection", "Insertion"]);
    assert!(plain.model::<PressureForce>().is_none());
    assert!(plain.shear(Face::YLo).is_none());
    // the walls take no insertions: the flux balance has their bins but nothing is open
    assert_eq!(plain.flux().open, [false, false]);
}

#[test]
fn a_checkpoint_with_other_models_is_refused() {
    let mut a = build(walls(true));
    a.fill_density();
    a.run(5);
    let mut state = Vec::new();
    a.save_state(&mut state).expect("save");
    let mut b = build(walls(false));
    b.fill_density();
    let err = b.restore_state(&mut &state[..]).expect_err("other models");
    let msg = err.to_string();
    assert!(
        msg.contains("AdaptiveShear") && msg.contains("[Reflection, Insertion]"),
        "{msg}"
    );
}
