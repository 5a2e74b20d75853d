//! Bad configurations and boundary data are rejected with errors that name the field/side and
//! the reason.

use ns_solver::{NsConfig, NsError, NsSolver, Side, SideKind};

fn good() -> NsConfig {
    NsConfig {
        nx: 8,
        ny: 8,
        x: [0.0, 1.0],
        y: [0.0, 1.0],
        nu: 0.01,
        dt: 0.01,
        body_force: [0.0, 0.0],
        sides: [SideKind::Wall; 4],
    }
}

fn expect_field(cfg: NsConfig, field: &str, words: &[&str]) {
    let err = match NsSolver::new(cfg) {
        Err(e) => e,
        Ok(_) => panic!("config with bad {field} accepted"),
    };
    match &err {
        NsError::InvalidConfig { field: f, .. } => assert_eq!(*f, field),
        other => panic!("wrong error kind {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains(&format!("NsConfig.{field}")), "{msg}");
    for w in words {
        assert!(msg.contains(w), "message {msg:?} lacks {w:?}");
    }
}

#[test]
fn bad_configs_name_field_and_reason() {
    expect_field(NsConfig { nx: 1, ..good() }, "nx", &["at least 2"]);
    expect_field(NsConfig { ny: 0, ..good() }, "ny", &["at least 2"]);
    expect_field(
        NsConfig {
            x: [1.0, 1.0],
            ..good()
        },
        "x",
        &["increasing"],
    );
    expect_field(
        NsConfig {
            y: [0.0, f64::NAN],
            ..good()
        },
        "y",
        &["finite"],
    );
    expect_field(NsConfig { nu: 0.0, ..good() }, "nu", &["> 0"]);
    expect_field(NsConfig { nu: -1.0, ..good() }, "nu", &["> 0"]);
    expect_field(
        NsConfig {
            dt: f64::INFINITY,
            ..good()
        },
        "dt",
        &["finite"],
    );
    expect_field(
        NsConfig {
            body_force: [f64::NAN, 0.0],
            ..good()
        },
        "body_force",
        &["finite"],
    );
    expect_field(
        NsConfig {
            sides: [
                SideKind::Periodic,
                SideKind::Wall,
                SideKind::Wall,
                SideKind::Wall,
            ],
            ..good()
        },
        "sides",
        &["Left", "Right", "pairs"],
    );
    expect_field(
        NsConfig {
            sides: [
                SideKind::Wall,
                SideKind::Wall,
                SideKind::Coupled,
                SideKind::Periodic,
            ],
            ..good()
        },
        "sides",
        &["Bottom", "Top", "pairs"],
    );
    assert!(NsSolver::new(good()).is_ok());
}

#[test]
fn bad_boundary_data_name_side_and_reason() {
    let mut s = NsSolver::new(NsConfig {
        sides: [
            SideKind::Periodic,
            SideKind::Periodic,
            SideKind::Wall,
            SideKind::Coupled,
        ],
        ..good()
    })
    .unwrap();
    let msg = s
        .set_side_uniform(Side::Left, 1.0, 0.0)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("left") && msg.contains("periodic"), "{msg}");
    let msg = s.set_side_samples(Side::Top, &[]).unwrap_err().to_string();
    assert!(msg.contains("top") && msg.contains("at least one"), "{msg}");
    let msg = s
        .set_side_samples(Side::Top, &[[0.5, 0.7, 1.0, 0.0]])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("top") && msg.contains("not on the side") && msg.contains("y = 1"),
        "{msg}"
    );
    let msg = s
        .set_side_samples(Side::Bottom, &[[0.5, 0.0, f64::NAN, 0.0]])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("bottom") && msg.contains("not finite"),
        "{msg}"
    );
    let msg = s
        .set_side_uniform(Side::Bottom, f64::INFINITY, 0.0)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("bottom") && msg.contains("not finite"),
        "{msg}"
    );
    // Valid data still work after the errors.
    // (x periodic: faces at multiples of 1/8 along the top)
    s.set_side_samples(Side::Top, &[[0.7, 1.0, 1.0, 0.0], [0.3, 1.0, 0.0, 0.0]])
        .unwrap();
    assert!((s.velocity_at(0.5, 1.0)[0] - 0.5).abs() < 1e-12);
    assert!(
        (s.velocity_at(0.125, 1.0)[0]).abs() < 1e-12,
        "constant beyond the end points"
    );
    assert!(
        (s.velocity_at(0.75, 1.0)[0] - 1.0).abs() < 1e-12,
        "constant beyond the end points"
    );
}

/// A time step far beyond the advective CFL limit makes the explicit advection blow up; the
/// error says at which step and time and suggests a smaller dt.
#[test]
fn blow_up_is_reported_with_a_suggested_dt() {
    let mut s = NsSolver::new(NsConfig {
        nx: 32,
        ny: 32,
        nu: 1e-4,
        dt: 0.5,
        ..good()
    })
    .unwrap();
    s.set_side_uniform(Side::Top, 1.0, 0.0).unwrap();
    let err = s.advance(2000).unwrap_err();
    let msg = err.to_string();
    match err {
        NsError::NonFinite {
            step,
            suggested_dt,
            dt,
            ..
        } => {
            assert!(step > 0 && suggested_dt < dt, "{msg}");
        }
        NsError::NotConverged { step, .. } => assert!(step > 0, "{msg}"),
        ref other => panic!("unexpected error {other:?}"),
    }
    assert!(msg.contains("step") && msg.contains("reduce dt"), "{msg}");
}
