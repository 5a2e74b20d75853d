//! Shared helpers of the ns-solver tests and examples: reference tables and the lid-driven
//! cavity driver.
#![allow(dead_code)]

use ns_solver::{NsConfig, NsSolver, Side, SideKind};
use std::path::PathBuf;

/// The repository's copy of the published tables, `reference/...` (see `reference/README.md`).
pub fn reference_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../reference")
        .join(rel)
}

/// Reads the named columns of a reference CSV (`# source:` comment lines, then a header row).
pub fn read_columns(rel: &str, cols: &[&str]) -> Vec<Vec<f64>> {
    let path = reference_path(rel);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read reference table {}: {e}", path.display()));
    let mut lines = text
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .expect("header row")
        .split(',')
        .map(str::trim)
        .collect();
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| {
            header
                .iter()
                .position(|h| h == c)
                .unwrap_or_else(|| panic!("column {c} not in {}", path.display()))
        })
        .collect();
    let mut out = vec![Vec::new(); cols.len()];
    for l in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        for (o, &k) in out.iter_mut().zip(&idx) {
            o.push(
                f[k].parse::<f64>()
                    .unwrap_or_else(|e| panic!("bad number {:?} in {}: {e}", f[k], path.display())),
            );
        }
    }
    out
}

/// Unit lid-driven cavity, lid speed 1 at y = 1 moving in +x, ν = 1/Re.
pub fn cavity(n: usize, re: f64, dt: f64) -> NsSolver {
    let cfg = NsConfig {
        nx: n,
        ny: n,
        x: [0.0, 1.0],
        y: [0.0, 1.0],
        nu: 1.0 / re,
        dt,
        body_force: [0.0, 0.0],
        sides: [SideKind::Wall; 4],
    };
    let mut s = NsSolver::new(cfg).expect("valid cavity config");
    s.set_side_uniform(Side::Top, 1.0, 0.0)
        .expect("top is a wall");
    s
}

/// Runs until the maximum change of the cell-centred velocity per unit time, measured over
/// windows of `window` time units, falls below `rate`, or until `t_max`. Returns the final rate.
pub fn run_to_steady(s: &mut NsSolver, rate: f64, window: f64, t_max: f64) -> f64 {
    let k = ((window / s.config().dt).round() as u64).max(1);
    let mut last = s.cell_fields();
    loop {
        s.advance(k).expect("cavity step");
        let now = s.cell_fields();
        let change = (0..2)
            .map(|c| {
                now[c]
                    .iter()
                    .zip(&last[c])
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            })
            .fold(0.0, f64::max);
        let r = change / (k as f64 * s.config().dt);
        last = now;
        if r < rate || s.time() >= t_max {
            return r;
        }
    }
}

/// Max |u − u_ref| along x = 0.5 and max |v − v_ref| along y = 0.5.
pub fn centreline_errors(
    s: &NsSolver,
    ys: &[f64],
    us: &[f64],
    xs: &[f64],
    vs: &[f64],
) -> (f64, f64) {
    let eu = ys
        .iter()
        .zip(us)
        .map(|(&y, &u)| (s.velocity_at(0.5, y)[0] - u).abs())
        .fold(0.0, f64::max);
    let ev = xs
        .iter()
        .zip(vs)
        .map(|(&x, &v)| (s.velocity_at(x, 0.5)[1] - v).abs())
        .fold(0.0, f64::max);
    (eu, ev)
}
