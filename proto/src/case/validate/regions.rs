//! Each `[[region]]`'s generic keys: name, dt, initial, extent, body force, units, periodic
//! pairs, and that every phase's τ is a whole number of its steps. The solver's own keys are
//! the solver's to check (`SOLVER validate`).

use super::rules::{positive, REL_EPS};
use crate::case::{Boundary, Case, Region, SolverKind};
use crate::error::Result;
use crate::side::Side;
use std::collections::HashSet;

/// Most replicas of one region (one process each).
pub const MAX_REPLICAS: u32 = 64;

pub(super) fn check(case: &Case) -> Result<()> {
    let mut names = HashSet::new();
    for (ri, r) in case.regions.iter().enumerate() {
        let key = |k: &str| format!("region[{ri}] ({}).{k}", r.name);
        if r.name.is_empty()
            || !r
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(case.invalid(key("name"), "use letters, digits, '_' or '-' only"));
        }
        if !names.insert(r.name.as_str()) {
            return Err(case.invalid(key("name"), "region names must be unique"));
        }
        solver_name(case, &key("solver"), r)?;
        positive(case, &key("dt"), r.dt)?;
        if !(1..=MAX_REPLICAS).contains(&r.replicas) {
            return Err(case.invalid(
                key("replicas"),
                format!(
                    "need 1 to {MAX_REPLICAS} copies of the region, got {}",
                    r.replicas
                ),
            ));
        }
        if let Some(f) = &r.initial {
            crate::initial_field::VelocityField::load(&case.resolve(&f.file))
                .map_err(|e| case.invalid(key("initial.file"), e.to_string()))?;
            if let Some(nu) = f.nu {
                positive(case, &key("initial.nu"), nu)?;
            }
        }
        for (k, [a, b]) in [("x", r.x), ("y", r.y)] {
            if !(a.is_finite() && b.is_finite() && b > a) {
                return Err(case.invalid(
                    key(k),
                    format!("need [lower, upper] with upper > lower, got [{a}, {b}]"),
                ));
            }
        }
        for (k, f) in [("body_force", r.body_force)] {
            if !f.iter().all(|v| v.is_finite()) {
                return Err(case.invalid(key(k), "must be finite"));
            }
        }
        if let Some(u) = r.units {
            positive(case, &key("units.length"), u.length)?;
            positive(case, &key("units.nu"), u.nu)?;
        }
        // periodic sides come in pairs
        for (a, b) in [(Side::Left, Side::Right), (Side::Bottom, Side::Top)] {
            let pa = matches!(r.side(a), Boundary::Periodic);
            let pb = matches!(r.side(b), Boundary::Periodic);
            if pa != pb {
                let (p, q) = if pa { (a, b) } else { (b, a) };
                return Err(case.invalid(
                    key(q.name()),
                    format!("{p} is periodic, so {q} must be periodic too"),
                ));
            }
        }
        for (pi, ph) in case
            .phases
            .iter()
            .enumerate()
            .filter(|(_, p)| !p.tau_pending())
        {
            let steps = ph.tau / r.dt;
            if (steps - steps.round()).abs() > REL_EPS * steps.max(1.0) || steps.round() < 1.0 {
                return Err(case.invalid(
                    format!("phase[{pi}] ({}).tau", ph.name),
                    format!("tau = {} is not an integer multiple of region {}'s dt = {} (tau/dt = {steps:.6})", ph.tau, r.name, r.dt),
                ));
            }
        }
    }
    Ok(())
}

/// `solver` is a known short name, or any name with the solver's `binary`.
fn solver_name(case: &Case, key: &str, r: &Region) -> Result<()> {
    let name = r.solver.as_str();
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(case.invalid(key, "use letters, digits, '_' or '-' only"));
    }
    if r.solver.known().is_none() && r.binary.is_none() {
        let known: Vec<&str> = SolverKind::ALL.iter().map(|k| k.as_str()).collect();
        return Err(case.invalid(
            key,
            format!(
                "`{name}` is not one of this workspace's solvers ({}): a third-party solver \
                 needs its executable: add `binary = \"PATH\"` to region `{}`",
                known.join(", "),
                r.name
            ),
        ));
    }
    Ok(())
}
