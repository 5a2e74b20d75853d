//! The NS region's own keys of a case: `nu` and `[region.ns]`, parsed from the keys the case
//! hands the region's solver and checked here (`ns-solver validate`, docs/protocol.md §1).
//! Errors name the file, the full key and the reason.

use proto::case::{Case, Region};
use proto::solver::RegionInfo;
use serde::Deserialize;

/// Bytes per NS cell: the MAC fields (u, v, p and their right-hand sides, work arrays, about 16
/// values of 8 bytes) and the multigrid hierarchy over them (a third more); rounded up.
const NS_BYTES_PER_CELL: f64 = 256.0;

/// `[region.ns]`: the grid.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NsParams {
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    /// The excluded rectangle as case format 1 wrote it, read by the case as the region's
    /// geometry ([`Region::exclude`]).
    #[serde(default, rename = "exclude")]
    _exclude: Option<toml::Value>,
}

/// An NS region's keys: its grid and its kinematic viscosity ν (region units).
#[derive(Debug, Clone)]
pub struct NsKeys {
    /// The grid.
    pub ns: NsParams,
    /// Kinematic viscosity.
    pub nu: f64,
}

/// Region `index`'s `nu` and `[region.ns]`, parsed and checked (the excluded rectangle on grid
/// lines, the grid within the machine's memory).
pub fn ns_keys(case: &Case, index: usize) -> proto::Result<NsKeys> {
    let r = &case.regions[index];
    let key = |k: &str| format!("region[{index}] ({}).{k}", r.name);
    let keys = &r.solver_keys;
    let Some(section) = keys.get("ns") else {
        return Err(case.invalid(key("ns"), "an ns region needs [region.ns] with nx and ny"));
    };
    let ns: NsParams = case.parse_key(key("ns"), section)?;
    if ns.nx < 2 || ns.ny < 2 {
        return Err(case.invalid(key("ns"), "nx and ny must be at least 2"));
    }
    let nu = match keys.get("nu") {
        None => {
            return Err(case.invalid(key("nu"), "an ns region needs its kinematic viscosity nu"))
        }
        Some(v) => match v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) {
            Some(nu) if nu.is_finite() && nu > 0.0 => nu,
            Some(nu) => {
                return Err(
                    case.invalid(key("nu"), format!("must be a finite number > 0, got {nu}"))
                )
            }
            None => {
                return Err(case.invalid(
                    key("nu"),
                    format!("invalid type: {}, expected f64", v.type_str()),
                ))
            }
        },
    };
    for k in keys.keys() {
        match k.as_str() {
            "ns" | "nu" => {}
            "particles" => {
                return Err(case.invalid(
                    key("particles"),
                    "only dpd and md regions take [region.particles]",
                ))
            }
            other => {
                return Err(case.invalid(
                    key(other),
                    format!(
                        "unknown field `{other}`: an ns region takes `nu` and [region.ns] besides \
                         the keys of every region"
                    ),
                ))
            }
        }
    }
    exclude_on_grid(case, index, r, &ns)?;
    let cells = ns.nx as f64 * ns.ny as f64;
    if let Some(mem) = proto::case::sizes::machine_memory() {
        let bytes = cells * NS_BYTES_PER_CELL;
        if bytes.is_nan() || bytes > mem {
            return Err(case.invalid(
                key("ns"),
                format!(
                    "{} × {} = {cells:.3e} cells need about {} of memory, more than this machine's {}: make the region smaller",
                    ns.nx,
                    ns.ny,
                    proto::case::sizes::gib(bytes),
                    proto::case::sizes::gib(mem)
                ),
            ));
        }
    }
    Ok(NsKeys { ns, nu })
}

/// The excluded rectangle's edges on grid lines of the region, at least two cells wide.
fn exclude_on_grid(case: &Case, ri: usize, r: &Region, ns: &NsParams) -> proto::Result<()> {
    let Some(x) = r.exclude() else {
        return Ok(());
    };
    let key = |k: &str| r.exclude_key(ri, k);
    for (k, e, ext, n) in [("x", x.x, r.x, ns.nx), ("y", x.y, r.y, ns.ny)] {
        let h = (ext[1] - ext[0]) / n as f64;
        let cells = |c: f64| (c - ext[0]) / h;
        for c in e {
            if (cells(c) - cells(c).round()).abs() > 1e-6 {
                return Err(case.invalid(
                    key(k),
                    format!(
                        "{k} = {c} is not on a grid line of the region ({k} = {} + k·{h}); \
                         move it or change n{k}",
                        ext[0]
                    ),
                ));
            }
        }
        if (cells(e[1]) - cells(e[0])).round() < 2.0 {
            return Err(case.invalid(
                key(k),
                format!("{e:?} is less than two cells wide (h = {h}); widen it or refine"),
            ));
        }
    }
    Ok(())
}

/// What the coupler needs of an NS region (`ns-solver validate`, docs/protocol.md §1): its
/// grid, its ν (region units), its cells per step, its memory and the line `coupler check`
/// shows.
pub fn region_info(k: &NsKeys) -> RegionInfo {
    let (nx, ny) = (k.ns.nx, k.ns.ny);
    RegionInfo {
        summary: format!("{nx}×{ny} cells, ν = {}", k.nu),
        nu: Some(k.nu),
        grid: Some([nx, ny]),
        work_per_step: Some((nx * ny) as f64),
        memory_bytes: Some(nx as f64 * ny as f64 * NS_BYTES_PER_CELL),
        ..RegionInfo::default()
    }
}

/// What an NS region models, one line each, for the validate answer
/// ([`RegionInfo::models`]): the excluded rectangle and the body force.
pub fn models(r: &proto::case::Region) -> Vec<String> {
    use proto::case::Boundary;
    let exclude = match r.exclude() {
        None => "no excluded rectangle".to_string(),
        Some(x) => {
            let edge = match &x.boundary {
                Boundary::Coupled { source, .. } => format!("its edges ← {source}"),
                Boundary::Wall { velocity } => format!("its edges a wall {velocity:?}"),
                other => format!("its edges {other:?}"),
            };
            format!(
                "excluded rectangle x∈[{}, {}] y∈[{}, {}]: no cells solved there, {edge}",
                x.x[0], x.x[1], x.y[0], x.y[1]
            )
        }
    };
    let body = if r.body_force == [0.0, 0.0] {
        "no body force".to_string()
    } else {
        format!(
            "body force g = [{}, {}] (case units), uniform",
            r.body_force[0], r.body_force[1]
        )
    };
    vec![exclude, body]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const CASE: &str = r#"
version = 1
name = "one"
velocity_scale = 1.0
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
"#;

    /// The key and reason of the NS solver's verdict on `text`.
    fn refused(text: &str) -> (String, String) {
        let case = Case::from_toml(text, Path::new("test.toml")).expect("the generic keys load");
        match ns_keys(&case, 0) {
            Err(proto::ProtoError::CaseInvalid { key, reason, .. }) => (key, reason),
            Err(e) => panic!("expected CaseInvalid, got {e}"),
            Ok(k) => panic!("accepted: {k:?}"),
        }
    }

    /// The grid and ν of a good region are read as written; a region without either, with a
    /// grid of one cell, a ν ≤ 0, an unknown key or a particle section is refused naming
    /// the key.
    #[test]
    fn grid_and_viscosity_are_checked_with_their_keys() {
        let case = Case::from_toml(CASE, Path::new("test.toml")).expect("loads");
        let k = ns_keys(&case, 0).expect("valid");
        assert_eq!((k.ns.nx, k.ns.ny, k.nu), (8, 8, 0.01));
        let info = region_info(&k);
        assert_eq!((info.grid, info.nu), (Some([8, 8]), Some(0.01)));
        for (text, key, says) in [
            (
                CASE.replace("ns = { nx = 8, ny = 8 }", ""),
                "ns",
                "needs [region.ns]",
            ),
            (CASE.replace("nx = 8", "nx = 1"), "ns", "at least 2"),
            (
                CASE.replace("nx = 8", "nx = 8, nz = 2"),
                "ns",
                "unknown field `nz`",
            ),
            (CASE.replace("nu = 0.01\n", ""), "nu", "kinematic viscosity"),
            (CASE.replace("nu = 0.01", "nu = -1.0"), "nu", "> 0"),
            (
                CASE.replace("nu = 0.01", "nu = 0.01\nviscosity = 3"),
                "viscosity",
                "unknown field `viscosity`",
            ),
            (
                CASE.replace("nu = 0.01", "nu = 0.01\nparticles = { fluid = \"table1\" }"),
                "particles",
                "only dpd and md",
            ),
        ] {
            let (k, reason) = refused(&text);
            assert_eq!(k, format!("region[0] (a).{key}"), "{reason}");
            assert!(reason.contains(says), "{key}: {reason}");
        }
    }

    /// The excluded rectangle must lie on grid lines and be two cells wide.
    #[test]
    fn the_excluded_rectangle_lies_on_grid_lines() {
        let with = |x: &str| {
            CASE.replace(
                "ns = { nx = 8, ny = 8 }",
                &format!("ns = {{ nx = 8, ny = 8, exclude = {{ x = {x}, y = [0.5, 1.0] }} }}"),
            )
        };
        let case = Case::from_toml(&with("[0.5, 1.0]"), Path::new("t.toml")).expect("loads");
        ns_keys(&case, 0).expect("on grid lines");
        let (key, reason) = refused(&with("[0.55, 1.0]"));
        assert!(
            key.ends_with("ns.exclude.x") && reason.contains("grid line"),
            "{key}: {reason}"
        );
        let (key, reason) = refused(&with("[0.875, 1.0]"));
        assert!(
            key.ends_with("ns.exclude.x") && reason.contains("two cells"),
            "{key}: {reason}"
        );
    }
}
