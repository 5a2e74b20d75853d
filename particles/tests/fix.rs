//! Boundary models as plug-ins: a region builds the registered models its faces use, in hook
//! order, and no insertion model without a coupled face; a checkpoint of a region with other
//! models is refused, naming both sets.

mod common;
use common::TestDpd;
use particles::fix::Setup;
use particles::fix_insertion::Insertion;
use particles::fix_pressure::PressureForce;
use particles::system::planned_models;
use particles::{
    AdaptiveShearParams, Face, FaceBoundary, FaceSpec, Model, SimBox, System, SystemConfig,
};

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
        ["Reflection", "AdaptiveShear", "PressureForce"]
    );
    let plain = build(walls(false));
    assert_eq!(names(&plain), ["Reflection"]);
    assert!(plain.model::<PressureForce>().is_none());
    assert!(plain.shear(Face::YLo).is_none());
    // walls carry no normal flux: no insertion model, an empty balance
    assert!(plain.model::<Insertion>().is_none());
    assert!(plain.flux().open.is_empty());
}

/// The models of a setup as `Model::build_all` builds them (what `System::new` uses).
fn built(faces: Vec<FaceSpec>) -> Vec<&'static str> {
    let bx = SimBox::new([4.0, 6.0, 4.0], [true, false, true]);
    let fb: Vec<FaceBoundary> = faces
        .into_iter()
        .map(|f| FaceBoundary::new(f, &bx))
        .collect();
    let mut face_slot = [[None; 2]; 3];
    for (i, f) in fb.iter().enumerate() {
        face_slot[f.face().axis()][usize::from(!f.face().is_lo())] = Some(i);
    }
    let setup = Setup {
        bx: &bx,
        faces: &fb,
        face_slot: &face_slot,
        rc: 1.0,
        seed: 1,
    };
    Model::build_all(&setup).iter().map(Model::name).collect()
}

/// A channel (periodic along x) bounded by a wall and a zero-overlap interface (a wall whose
/// tangential force the coupler sets) has no side with normal flux: no insertion model. A
/// coupled side gets one; it is open, the wall is not.
#[test]
fn a_channel_without_coupled_sides_builds_no_insertion() {
    let mut interface = FaceSpec::wall(Face::YHi, [0.0; 3]);
    interface.shear = Some(AdaptiveShearParams {
        alpha: 0.0,
        ..AdaptiveShearParams::default()
    });
    let channel = vec![FaceSpec::wall(Face::YLo, [0.0; 3]), interface];
    assert_eq!(
        built(channel),
        ["Reflection", "AdaptiveShear", "PressureForce"]
    );
    let open = vec![
        FaceSpec::wall(Face::YLo, [0.0; 3]),
        FaceSpec::coupled(Face::YHi, 2),
    ];
    assert_eq!(
        built(open.clone()),
        ["Reflection", "AdaptiveShear", "PressureForce", "Insertion"]
    );
    let s = build(open);
    assert_eq!(s.flux().open, [false, true]);
    let planned = planned_models(&s.bx, s.faces.iter().map(|f| f.spec.clone()).collect(), 1.0)
        .expect("faces");
    let ins = planned
        .iter()
        .find(|m| m.name == "Insertion")
        .expect("insertion");
    assert_eq!(ins.at, [Face::YHi]);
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
        msg.contains("AdaptiveShear") && msg.contains("this region has [Reflection]"),
        "{msg}"
    );
}
