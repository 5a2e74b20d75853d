//! The solver-specific keys of a region: `ns`, `nu` and `particles`.

use super::rules::positive;
use crate::case::{Case, Region, SolverKind};
use crate::error::Result;

pub(super) fn check(case: &Case, ri: usize, r: &Region) -> Result<()> {
    let key = |k: &str| format!("region[{ri}] ({}).{k}", r.name);
    match r.solver.known() {
        Some(SolverKind::Ns) => {
            let Some(ns) = &r.ns else {
                return Err(
                    case.invalid(key("ns"), "an ns region needs [region.ns] with nx and ny")
                );
            };
            if ns.nx < 2 || ns.ny < 2 {
                return Err(case.invalid(key("ns"), "nx and ny must be at least 2"));
            }
            match r.nu {
                Some(nu) => positive(case, &key("nu"), nu)?,
                None => {
                    return Err(
                        case.invalid(key("nu"), "an ns region needs its kinematic viscosity nu")
                    )
                }
            }
            if r.particles.is_some() {
                return Err(case.invalid(
                    key("particles"),
                    "only dpd and md regions take [region.particles]",
                ));
            }
        }
        Some(SolverKind::Dpd | SolverKind::Md) => {
            let Some(p) = &r.particles else {
                return Err(case.invalid(
                    key("particles"),
                    "a particle region needs [region.particles] with at least `fluid`",
                ));
            };
            positive(case, &key("particles.depth"), p.depth)?;
            positive(case, &key("particles.bin_width"), p.bin_width)?;
            positive(case, &key("particles.sample_cell[0]"), p.sample_cell[0])?;
            positive(case, &key("particles.sample_cell[1]"), p.sample_cell[1])?;
            if let Some(fp) = &p.params {
                for (name, v) in [
                    ("gamma", fp.gamma),
                    ("epsilon", fp.epsilon),
                    ("sigma_lj", fp.sigma_lj),
                    ("a", fp.a),
                    ("k", fp.k),
                ] {
                    if let Some(v) = v {
                        positive(case, &key(&format!("particles.params.{name}")), v)?;
                    }
                }
            }
            if let Some(t) = p.autocorrelation_time {
                positive(case, &key("particles.autocorrelation_time"), t)?;
            }
            if let Some(sh) = &p.shear {
                positive(case, &key("particles.shear.alpha"), sh.alpha)?;
                if sh.m == 0 {
                    return Err(case.invalid(key("particles.shear.m"), "must be at least 1"));
                }
                if let Some(k0) = sh.gain_decay {
                    positive(case, &key("particles.shear.gain_decay"), k0)?;
                }
                if !(1..=8).contains(&sh.weight_power) {
                    return Err(case.invalid(
                        key("particles.shear.weight_power"),
                        "must be an integer from 1 to 8 (paper: 4)",
                    ));
                }
            }
            if r.ns.is_some() {
                return Err(case.invalid(key("ns"), "only ns regions take [region.ns]"));
            }
        }
        None => {
            // a third-party solver: the workspace's own solvers' sections are not its keys
            for (k, present) in [("ns", r.ns.is_some()), ("particles", r.particles.is_some())] {
                if present {
                    return Err(case.invalid(
                        key(k),
                        format!(
                            "[region.{k}] is read by this workspace's solvers, not by solver `{}`",
                            r.solver
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}
