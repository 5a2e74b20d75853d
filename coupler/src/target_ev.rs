//! τ of a phase from a target statistical error (`phase.target_ev`, paper Eqs. 1–2): a window
//! of N steps of a particle region has E_v = 0.05 √(M_v^c(5%) / N), so E_v ≤ E takes
//! N ≥ M_v^c(5%) (0.05 / E)² steps, i.e. τ_r = N dt_r; the phase's τ is the smallest common
//! multiple of every region's dt that is at least the largest τ_r.

use crate::error::{CouplerError, Result};
use crate::sampling_error::{of_region, E_V_TARGET};
use crate::solvers::Solvers;
use proto::case::Case;
use proto::units::UnitMap;

/// Most multiples of the smallest dt tried when looking for a common multiple of all of them.
const MAX_MULTIPLES: u64 = 10_000_000;

/// How one phase's τ was set.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// Phase name.
    pub phase: String,
    /// The target E_v.
    pub target: f64,
    /// The τ set.
    pub tau: f64,
    /// The region that needs the longest window, and its steps.
    pub region: String,
    /// Steps that region needs for the target.
    pub steps: f64,
}

impl Resolved {
    /// The line `coupler check` and `coupler run` print.
    pub fn describe(&self) -> String {
        format!(
            "phase {}: tau = {} from target_ev = {} (Eqs. 1–2: region {} needs {:.0} steps per window)\n",
            self.phase, self.tau, self.target, self.region, self.steps
        )
    }
}

/// The case with the τ of every `target_ev` phase set (as a `phase.NAME.tau` override, so that
/// the solvers, which load the case themselves, see the same τ), and how each was set; `None`
/// when no phase has a target.
pub fn resolve(case: &Case, solvers: &Solvers) -> Result<Option<(Case, Vec<Resolved>)>> {
    if case.phases.iter().all(|p| p.target_ev.is_none()) {
        return Ok(None);
    }
    // M_v^c(5%) × dt of every particle region that states its τ_v: its time per window at 5%
    let mut needs = Vec::new();
    for (i, (r, info)) in case.regions.iter().zip(&solvers.info).enumerate() {
        let map = UnitMap::between(case.units, r.units_or(case.units));
        if let Some(e) = of_region(case, i, info, map) {
            // K replicas each need 1/K of the steps
            needs.push((r.name.clone(), e.steps_for(E_V_TARGET), r.dt));
        }
    }
    let mut sets = case.overrides.clone();
    let mut done = Vec::new();
    for ph in case.phases.iter() {
        let Some(target) = ph.target_ev else { continue };
        let invalid = |reason: String| {
            CouplerError::Proto(proto::ProtoError::CaseInvalid {
                path: case.source_path.clone(),
                key: format!("phase.{}.target_ev", ph.name),
                reason,
            })
        };
        let scale = (E_V_TARGET / target).powi(2);
        let Some((region, steps, tau_r)) = needs
            .iter()
            .map(|(n, m, dt)| (n.clone(), m * scale, (m * scale).ceil() * dt))
            .max_by(|a, b| a.2.total_cmp(&b.2))
        else {
            return Err(invalid(
                "needs at least one particle region with particles.autocorrelation_time (τ_v \
                 of Eq. 2) to compute the window from"
                    .into(),
            ));
        };
        let dts: Vec<f64> = case.regions.iter().map(|r| r.dt).collect();
        let tau = common_multiple(&dts, tau_r).ok_or_else(|| {
            invalid(format!(
                "no common multiple of the regions' dt ({dts:?}) within {MAX_MULTIPLES} steps \
                 of the smallest: give the phase a tau instead"
            ))
        })?;
        sets.push(format!("phase.{}.tau={tau}", ph.name));
        done.push(Resolved {
            phase: ph.name.clone(),
            target,
            tau,
            region,
            steps,
        });
    }
    // the case keeps what the coupler set in memory; only the phases' τ comes from the file
    // read with the new keys
    let resolved = case.with_sets(sets, |resolved, reloaded| {
        for ph in resolved.phases.iter_mut() {
            if let Some(r) = reloaded.phases.iter().find(|r| r.name == ph.name) {
                ph.tau = r.tau;
            }
        }
    })?;
    Ok(Some((resolved, done)))
}

/// The smallest n × min(dts) ≥ `at_least` that is an integer multiple of every dt (relative
/// tolerance 1e-9, as the case's own multiple test).
fn common_multiple(dts: &[f64], at_least: f64) -> Option<f64> {
    let d0 = dts.iter().copied().fold(f64::INFINITY, f64::min);
    if !(d0.is_finite() && d0 > 0.0) {
        return None;
    }
    let first = (at_least / d0 - 1e-9).ceil().max(1.0) as u64;
    (first..first.saturating_add(MAX_MULTIPLES))
        // n d0 to 10 significant digits: 43.41, not 43.410000000000004
        .map(|n| {
            format!("{:.9e}", n as f64 * d0)
                .parse()
                .unwrap_or(n as f64 * d0)
        })
        .find(|&t| {
            dts.iter().all(|&dt| {
                let k = t / dt;
                (k - k.round()).abs() <= 1e-9 * k.max(1.0)
            })
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 0.005 and 0.015 (the cavity's particle and NS steps): the first multiple of both at
    /// or above 43.4 is 43.41; an exact multiple is kept; 1 and 1.5 give 3 for 2.5.
    #[test]
    fn common_multiples_of_the_time_steps() {
        let t = common_multiple(&[0.005, 0.015], 43.4).expect("a multiple");
        assert!((t - 43.41).abs() < 1e-9, "{t}");
        let t = common_multiple(&[0.005, 0.015], 0.45).expect("a multiple");
        assert!((t - 0.45).abs() < 1e-9, "{t}");
        assert_eq!(common_multiple(&[1.0, 1.5], 2.5), Some(3.0));
        assert_eq!(common_multiple(&[0.0], 1.0), None);
    }
}
