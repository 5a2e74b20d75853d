//! Load-time validation: every malformed case is rejected with its key and reason.

use proto::case::{Boundary, BoundaryValues, Case};
use proto::ProtoError;
use std::path::Path;

const GOOD: &str = r#"
version = 1
name = "two"
velocity_scale = 1.0
[schedule]
mode = "sequential"
order = ["a", "b"]
[[phase]]
name = "p"
tau = 0.5
max_iterations = 10
[[region]]
name = "a"
solver = "ns"
dt = 0.05
x = [0.0, 1.0]
y = [0.0, 0.6]
nu = 0.01
left = { kind = "wall" }
right = { kind = "wall" }
bottom = { kind = "wall" }
top = { kind = "coupled", source = "b" }
ns = { nx = 8, ny = 8 }
[[region]]
name = "b"
solver = "ns"
dt = 0.05
x = [0.0, 1.0]
y = [0.4, 1.0]
nu = 0.01
left = { kind = "wall" }
right = { kind = "wall" }
bottom = { kind = "coupled", source = "a" }
top = { kind = "wall", velocity = [1.0, 0.0] }
ns = { nx = 8, ny = 8 }
[[cut]]
name = "c"
from = [0.5, 0.0]
to = [0.5, 1.0]
"#;

fn load(text: &str) -> Result<Case, ProtoError> {
    Case::from_toml(text, Path::new("test.toml"))
}

fn invalid(text: &str) -> (String, String) {
    match load(text) {
        Err(ProtoError::CaseInvalid { key, reason, .. }) => (key, reason),
        Err(e) => panic!("expected CaseInvalid, got {e}"),
        Ok(_) => panic!("case was accepted"),
    }
}

#[test]
fn good_case_loads() {
    let c = load(GOOD).expect("valid");
    assert_eq!(c.regions.len(), 2);
    assert_eq!(
        c.regions[1].top,
        Boundary::Wall {
            velocity: [1.0, 0.0]
        }
    );
    assert_eq!(c.schedule.relaxation, 1.0);
}

/// An unknown key outside the regions is refused at load with its name and line.
#[test]
fn unknown_key_is_rejected_with_its_name_and_line() {
    let text = GOOD.replace("max_iterations = 10", "max_iterations = 10\nsteps = 3");
    match load(&text) {
        Err(ProtoError::CaseParse { message, .. }) => {
            assert!(message.contains("unknown field `steps`"), "{message}");
            assert!(message.contains("line"), "{message}");
        }
        other => panic!("expected a parse error, got {:?}", other.map(|c| c.name)),
    }
}

/// A region's keys beyond those of every region are its solver's: handed over as written
/// (numbers, tables, a key no solver of this workspace knows), for the solver to parse and
/// check (`SOLVER validate`).
#[test]
fn a_regions_own_keys_are_its_solvers() {
    let text = GOOD.replacen("nu = 0.01\nleft", "nu = 0.01\nviscosity = 3\nleft", 1);
    let c = load(&text).expect("the generic keys are valid");
    let keys = &c.regions[0].solver_keys;
    let mut names: Vec<&str> = keys.keys().map(String::as_str).collect();
    names.sort_unstable();
    assert_eq!(names, ["ns", "nu", "viscosity"]);
    assert_eq!(keys["nu"].as_float(), Some(0.01));
    assert_eq!(keys["ns"].get("nx").and_then(|v| v.as_integer()), Some(8));
    assert_eq!(keys["viscosity"].as_integer(), Some(3));
}

#[test]
fn wrong_version() {
    let (key, reason) = invalid(&GOOD.replace("version = 1", "version = 7"));
    assert_eq!(key, "version");
    assert!(reason.contains('7'));
}

#[test]
fn dt_must_be_positive() {
    let (key, _) = invalid(&GOOD.replacen("dt = 0.05", "dt = -0.05", 1));
    assert_eq!(key, "region[0] (a).dt");
}

#[test]
fn tau_must_be_a_multiple_of_dt() {
    let (key, reason) = invalid(&GOOD.replacen("dt = 0.05", "dt = 0.03", 1));
    assert_eq!(key, "phase[0] (p).tau");
    assert!(reason.contains("integer multiple"), "{reason}");
}

#[test]
fn coupled_source_must_exist() {
    let (key, reason) = invalid(&GOOD.replace("source = \"b\"", "source = \"zz\""));
    assert_eq!(key, "region[0] (a).top.source");
    assert!(reason.contains("zz"));
}

#[test]
fn source_interior_must_cover_the_side() {
    // b starts above a's top: a's top (y = 0.6) is not inside b
    let (key, reason) = invalid(&GOOD.replace("y = [0.4, 1.0]", "y = [0.7, 1.0]"));
    assert_eq!(key, "region[0] (a).top.source");
    assert!(reason.contains("does not cover"), "{reason}");
}

#[test]
fn wall_inside_another_region_is_inconsistent() {
    let (key, reason) = invalid(&GOOD.replace(
        "bottom = { kind = \"coupled\", source = \"a\" }",
        "bottom = { kind = \"wall\" }",
    ));
    assert_eq!(key, "region[1] (b).bottom");
    assert!(reason.contains("inside region `a`"), "{reason}");
}

#[test]
fn periodic_sides_come_in_pairs() {
    let (key, _) = invalid(&GOOD.replacen(
        "left = { kind = \"wall\" }",
        "left = { kind = \"periodic\" }",
        1,
    ));
    assert_eq!(key, "region[0] (a).right");
}

#[test]
fn order_lists_every_region_once() {
    let (key, _) = invalid(&GOOD.replace("order = [\"a\", \"b\"]", "order = [\"a\"]"));
    assert_eq!(key, "schedule.order");
    let (key, _) = invalid(&GOOD.replace("order = [\"a\", \"b\"]", "order = [\"a\", \"a\"]"));
    assert_eq!(key, "schedule.order[1]");
}

#[test]
fn reference_file_must_exist() {
    let text = format!("{GOOD}reference = {{ kind = \"file\", path = \"nope.csv\", coordinate = \"y\", column = \"u\", component = \"u\" }}\n");
    let (key, reason) = invalid(&text);
    assert_eq!(key, "cut[0] (c).reference.path");
    assert!(reason.contains("nope.csv"));
}

#[test]
fn every_case_in_the_repository_is_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("cases dir") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "toml") {
            Case::load(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n > 0);
}

#[test]
fn overrides_set_keys_and_are_validated() {
    let dir = std::env::temp_dir().join(format!("td-ovr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let p = dir.join("c.toml");
    std::fs::write(&p, GOOD).expect("write");
    let c = Case::load_with(
        &p,
        &[
            "schedule.mode=concurrent".into(),
            "region.b.dt=0.025".into(),
            "phase.p.max_iterations=3".into(),
        ],
    )
    .expect("valid");
    assert_eq!(c.schedule.mode, proto::case::Mode::Concurrent);
    assert_eq!(c.regions[1].dt, 0.025);
    assert_eq!(c.phases[0].max_iterations, 3);
    assert_eq!(c.overrides.len(), 3);
    match Case::load_with(&p, &["region.zz.dt=1".into()]) {
        Err(ProtoError::CaseInvalid { reason, .. }) => {
            assert!(reason.contains("no region named `zz`"), "{reason}")
        }
        _ => panic!("unknown region accepted"),
    }
    match Case::load_with(&p, &["region.b.dt=0.07".into()]) {
        Err(ProtoError::CaseInvalid { key, .. }) => assert_eq!(key, "phase[0] (p).tau"),
        _ => panic!("override not validated"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn boundary_values_of_a_phase() {
    // default: each window's values
    let c = load(GOOD).expect("valid");
    assert_eq!(c.phases[0].boundary_values(), BoundaryValues::Window);
    // "running" in an averaging phase, also set from the command line by the phase's name
    let avg = GOOD.replace(
        "max_iterations = 10\n",
        "max_iterations = 10\naverage = true\n",
    );
    let c = load(&avg.replace(
        "average = true\n",
        "average = true\nboundary_values = \"running\"\n",
    ))
    .expect("running in an averaging phase");
    assert_eq!(c.phases[0].boundary_values(), BoundaryValues::Running);
    let c = load(&avg).expect("valid");
    assert_eq!(c.phases[0].boundary_values(), BoundaryValues::Window);
    let dir = std::env::temp_dir().join(format!("td-bv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let p = dir.join("c.toml");
    std::fs::write(&p, &avg).expect("write");
    let c = Case::load_with(&p, &["phase.p.boundary_values=running".into()]).expect("valid");
    assert_eq!(c.phases[0].boundary_values(), BoundaryValues::Running);
    let _ = std::fs::remove_dir_all(&dir);
    // the key, either value, needs `average = true`
    for v in ["window", "running"] {
        let (key, reason) = invalid(&GOOD.replace(
            "max_iterations = 10\n",
            &format!("max_iterations = 10\nboundary_values = \"{v}\"\n"),
        ));
        assert_eq!(key, "phase[0] (p).boundary_values");
        assert!(reason.contains("average = true"), "{reason}");
    }
    // an unknown value is a parse error naming the variants
    match load(&avg.replace(
        "average = true\n",
        "average = true\nboundary_values = \"windows\"\n",
    )) {
        Err(ProtoError::CaseParse { message, .. }) => {
            assert!(
                message.contains("running") && message.contains("window"),
                "{message}"
            )
        }
        other => panic!("unknown value accepted: {:?}", other.map(|c| c.name)),
    }
}
