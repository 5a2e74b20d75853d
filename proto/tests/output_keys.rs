//! Load-time validation of the output keys: `length_scale`, a cut's `divergence_h` and
//! `singular`, and `[[map]]`.

use proto::case::Case;
use proto::ProtoError;
use std::path::Path;

const BASE: &str = r#"
version = 1
name = "one"
velocity_scale = 1.0
LENGTH
[schedule]
mode = "sequential"
order = ["a"]
[[phase]]
name = "p"
tau = 0.5
max_iterations = 10
[[region]]
name = "a"
solver = "ns"
dt = 0.05
x = [0.0, 1.0]
y = [0.0, 1.0]
nu = 0.01
left = { kind = "wall" }
right = { kind = "wall" }
bottom = { kind = "wall" }
top = { kind = "wall", velocity = [1.0, 0.0] }
ns = { nx = 8, ny = 8 }
[[cut]]
name = "diag"
from = [0.0, 0.0]
to = [1.0, 1.0]
CUT
MAP
"#;

fn case(length: &str, cut: &str, map: &str) -> Result<Case, ProtoError> {
    let text = BASE
        .replace("LENGTH", length)
        .replace("CUT", cut)
        .replace("MAP", map);
    Case::from_toml(&text, Path::new("test.toml"))
}

fn rejected(length: &str, cut: &str, map: &str) -> (String, String) {
    match case(length, cut, map) {
        Err(ProtoError::CaseInvalid { key, reason, .. }) => (key, reason),
        Err(e) => panic!("expected CaseInvalid, got {e}"),
        Ok(_) => panic!("case was accepted"),
    }
}

const MAP: &str = "[[map]]\nname = \"corner\"\nx = [0.5, 1.0]\ny = [0.5, 1.0]\nnx = 10\nny = 10";

#[test]
fn good_output_keys_load() {
    let c = case(
        "length_scale = 50.0",
        "divergence_h = 0.1\nsingular = { at = [1.0, 1.0], radius = 0.05 }",
        MAP,
    )
    .expect("valid");
    assert_eq!(c.length_scale, Some(50.0));
    assert_eq!(c.cuts[0].divergence_h, Some(0.1));
    assert_eq!(c.maps.len(), 1);
    assert_eq!((c.maps[0].nx, c.maps[0].ny), (10, 10));
}

#[test]
fn bad_output_keys_name_the_key() {
    let (k, r) = rejected("length_scale = 0.0", "", "");
    assert_eq!(k, "length_scale");
    assert!(r.contains("> 0"), "{r}");
    let (k, _) = rejected("", "divergence_h = -1.0", "");
    assert_eq!(k, "cut[0] (diag).divergence_h");
    let (k, _) = rejected("", "singular = { at = [1.0, 1.0], radius = 0.0 }", "");
    assert_eq!(k, "cut[0] (diag).singular");
    let (k, r) = rejected("", "", &MAP.replace("nx = 10", "nx = 0"));
    assert_eq!(k, "map[0] (corner).nx");
    assert!(r.contains("between 1 and"), "{r}");
    let (k, _) = rejected("", "", &MAP.replace("x = [0.5, 1.0]", "x = [1.0, 0.5]"));
    assert_eq!(k, "map[0] (corner).x");
    let (k, r) = rejected("", "", &MAP.replace("y = [0.5, 1.0]", "y = [0.5, 3.0]"));
    assert_eq!(k, "map[0] (corner).x/y");
    assert!(r.contains("lies in no region"), "{r}");
    let (k, r) = rejected("", "", &MAP.replace("\"corner\"", "\"diag\""));
    assert_eq!(k, "map[0] (diag).name");
    assert!(r.contains("unique"), "{r}");
}
