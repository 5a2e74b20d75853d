//! The excluded rectangle of an NS region (`exclude`; the cases here write it as case format 1
//! did, `ns.exclude`): the L-shaped cavity next to a region over its lid corner, its inner
//! boundary indices, and the rules that reject a bad one.

use proto::case::{Boundary, Case, Region, INNER_BASE};
use proto::ProtoError;
use std::path::Path;

/// The DPD–NS corner cavity's geometry with two NS regions: the L [0,50]² minus [40,50]²
/// (10 × 10 cells of 5) and the square [35,50]² over the lid corner.
const CORNER: &str = r#"
version = 1
name = "corner"
velocity_scale = 1.08
[schedule]
mode = "sequential"
order = ["sq", "l"]
[[phase]]
name = "p"
tau = 1.0
max_iterations = 10
[[region]]
name = "l"
solver = "ns"
dt = 0.1
x = [0.0, 50.0]
y = [0.0, 50.0]
nu = 0.54
left = { kind = "wall" }
right = { kind = "wall" }
bottom = { kind = "wall" }
top = { kind = "wall", velocity = [1.08, 0.0] }
ns = { nx = 10, ny = 10, exclude = { x = [40.0, 50.0], y = [40.0, 50.0], boundary = { kind = "coupled", source = "sq" } } }
[[region]]
name = "sq"
solver = "ns"
dt = 0.1
x = [35.0, 50.0]
y = [35.0, 50.0]
nu = 0.54
left = { kind = "coupled", source = "l" }
right = { kind = "wall" }
bottom = { kind = "coupled", source = "l" }
top = { kind = "wall", velocity = [1.08, 0.0] }
ns = { nx = 6, ny = 6 }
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
fn l_shaped_region_has_two_inner_edges() {
    let c = load(CORNER).expect("valid");
    let l = &c.regions[0];
    // the rectangle's left (x = 40) and bottom (y = 40) edges; right and top lie on the sides
    assert_eq!(
        l.boundary_indices(),
        vec![0, 1, 2, 3, INNER_BASE, INNER_BASE + 2]
    );
    assert_eq!(Region::boundary_name(INNER_BASE), "exclude.left");
    assert_eq!(l.boundary_segment(INNER_BASE), ([40.0, 40.0], [40.0, 50.0]));
    assert_eq!(
        l.boundary_segment(INNER_BASE + 2),
        ([40.0, 40.0], [50.0, 40.0])
    );
    // the fluid lies left of x = 40 and below y = 40
    assert_eq!(l.boundary_normal(INNER_BASE), [1.0, 0.0]);
    assert_eq!(l.boundary_normal(INNER_BASE + 2), [0.0, 1.0]);
    assert!(matches!(l.boundary(INNER_BASE), Boundary::Coupled { source, .. } if source == "sq"));
    // points strictly inside the rectangle are not the region's; its edges are
    assert!(!l.contains([45.0, 45.0]));
    assert!(l.contains([40.0, 45.0]) && l.contains([45.0, 40.0]) && l.contains([45.0, 35.0]));
    // the coupled inner edges count for the owner of overlap points
    assert_eq!(l.distance_to_coupled([37.0, 45.0]), 3.0);
    assert_eq!(l.distance_to_coupled([10.0, 10.0]), 30f64.hypot(30.0));
}

/// The rectangle lies inside its region (on the region's grid lines: `ns-solver validate`,
/// ns-solver/src/case_keys.rs), and stays among the solver's keys as written.
#[test]
fn excluded_rectangle_must_lie_inside_its_region() {
    let (key, reason) = invalid(&CORNER.replace("x = [40.0, 50.0]", "x = [40.0, 55.0]"));
    assert!(key.ends_with("ns.exclude.x"), "{key}");
    assert!(reason.contains("outside"), "{reason}");
    let c = load(CORNER).expect("valid");
    let ns = c.regions[0]
        .solver_keys
        .get("ns")
        .expect("the grid's table");
    assert!(
        ns.get("exclude").is_some() && ns.get("nx").is_some(),
        "{ns}"
    );
}

#[test]
fn inner_edges_must_lie_in_the_source() {
    // the square [45,50]² does not reach the inner edges at x = 40 and y = 40
    let text = CORNER
        .replace(
            "x = [35.0, 50.0]\ny = [35.0, 50.0]",
            "x = [42.5, 50.0]\ny = [42.5, 50.0]",
        )
        .replace("ns = { nx = 6, ny = 6 }", "ns = { nx = 3, ny = 3 }");
    let (key, reason) = invalid(&text);
    assert!(key.ends_with("ns.exclude.boundary.source"), "{key}");
    assert!(reason.contains("does not cover the inner edge"), "{reason}");
    let (key, _) = invalid(&CORNER.replace("source = \"sq\"", "source = \"nowhere\""));
    assert!(key.ends_with("ns.exclude.boundary.source"), "{key}");
    let (_, reason) = invalid(&CORNER.replace(
        "boundary = { kind = \"coupled\", source = \"sq\" }",
        "boundary = { kind = \"periodic\" }",
    ));
    assert!(reason.contains("`wall` or `coupled`"), "{reason}");
}

#[test]
fn a_side_coupled_through_the_excluded_rectangle_is_rejected() {
    // inner walls, and the square's bottom at y = 45 takes values from inside [40,50]²
    let text = CORNER
        .replace(", boundary = { kind = \"coupled\", source = \"sq\" }", "")
        .replace(
            "x = [35.0, 50.0]\ny = [35.0, 50.0]",
            "x = [35.0, 50.0]\ny = [45.0, 50.0]",
        )
        .replace("ns = { nx = 6, ny = 6 }", "ns = { nx = 6, ny = 2 }");
    let (key, reason) = invalid(&text);
    assert!(key.contains("(sq).bottom.source"), "{key}");
    assert!(
        reason.contains("runs through the rectangle excluded"),
        "{reason}"
    );
}

#[test]
fn inner_wall_at_rest_is_the_default() {
    let text = CORNER
        .replace(", boundary = { kind = \"coupled\", source = \"sq\" }", "")
        .replace("order = [\"sq\", \"l\"]", "order = [\"l\"]");
    let text = &text[..text.rfind("[[region]]").expect("two regions")];
    let c = load(text).expect("valid");
    assert_eq!(
        c.regions[0].boundary(INNER_BASE),
        &Boundary::Wall {
            velocity: [0.0, 0.0]
        }
    );
}

/// The region-level spelling `exclude = {...}` gives the same geometry, and its errors name
/// that key.
#[test]
fn the_region_level_key_is_the_same_rectangle() {
    let ns = r#"ns = { nx = 10, ny = 10, exclude = { x = [40.0, 50.0], y = [40.0, 50.0], boundary = { kind = "coupled", source = "sq" } } }"#;
    let own = "ns = { nx = 10, ny = 10 }\nexclude = { x = [40.0, 50.0], y = [40.0, 50.0], boundary = { kind = \"coupled\", source = \"sq\" } }";
    assert!(CORNER.contains(ns));
    let text = CORNER.replace(ns, own);
    let (a, b) = (load(CORNER).expect("valid"), load(&text).expect("valid"));
    assert_eq!(
        a.regions[0].boundary_indices(),
        b.regions[0].boundary_indices()
    );
    assert_eq!(
        format!("{:?}", a.regions[0].exclude()),
        format!("{:?}", b.regions[0].exclude())
    );
    let (key, _) = invalid(&text.replace("x = [40.0, 50.0]", "x = [40.0, 55.0]"));
    assert_eq!(key, "region[0] (l).exclude.x");
}
