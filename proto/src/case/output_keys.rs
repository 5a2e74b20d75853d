//! Validation of the output keys: `length_scale`, the cuts' `divergence_h` and `singular`, and
//! the `[[map]]` sections.

use super::Case;
use crate::error::Result;
use std::collections::HashSet;

/// Largest number of grid cells of one map (each is a probe point sampled every exchange).
const MAX_MAP_CELLS: usize = 40_000;

pub(super) fn validate(case: &Case) -> Result<()> {
    if let Some(l) = case.length_scale {
        if !(l.is_finite() && l > 0.0) {
            return Err(case.invalid(
                "length_scale",
                format!("must be a finite number > 0, got {l}"),
            ));
        }
    }
    for (ci, c) in case.cuts.iter().enumerate() {
        let key = |k: &str| format!("cut[{ci}] ({}).{k}", c.name);
        if let Some(h) = c.divergence_h {
            if !(h.is_finite() && h > 0.0) {
                return Err(case.invalid(
                    key("divergence_h"),
                    format!("must be a finite number > 0, got {h}"),
                ));
            }
        }
        if let Some(s) = &c.singular {
            if !(s.radius.is_finite() && s.radius > 0.0 && s.at.iter().all(|v| v.is_finite())) {
                return Err(case.invalid(
                    key("singular"),
                    "needs a finite point `at` and a radius > 0",
                ));
            }
        }
    }
    let mut names: HashSet<&str> = case.cuts.iter().map(|c| c.name.as_str()).collect();
    for (mi, m) in case.maps.iter().enumerate() {
        let key = |k: &str| format!("map[{mi}] ({}).{k}", m.name);
        if m.name.is_empty()
            || !m
                .name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
        {
            return Err(case.invalid(key("name"), "use letters, digits, '_' or '-' only"));
        }
        if !names.insert(m.name.as_str()) {
            return Err(case.invalid(
                key("name"),
                "map and cut names must be unique (each writes <name>.csv and <name>.png)",
            ));
        }
        for (k, e) in [("x", m.x), ("y", m.y)] {
            if !(e[0].is_finite() && e[1].is_finite() && e[1] > e[0]) {
                return Err(case.invalid(key(k), format!("needs [lo, hi] with lo < hi, got {e:?}")));
            }
        }
        if m.nx == 0 || m.ny == 0 || m.nx.saturating_mul(m.ny) > MAX_MAP_CELLS {
            return Err(case.invalid(
                key("nx"),
                format!(
                    "nx × ny must be between 1 and {MAX_MAP_CELLS}, got {} × {}",
                    m.nx, m.ny
                ),
            ));
        }
        for p in [[m.x[0], m.y[0]], [m.x[1], m.y[1]]] {
            if !case.regions.iter().any(|r| r.contains(p)) {
                return Err(case.invalid(key("x/y"), format!("corner {p:?} lies in no region")));
            }
        }
    }
    Ok(())
}
