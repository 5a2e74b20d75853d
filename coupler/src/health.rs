//! Health of the particle regions per phase (docs/health.md): every `Done` status carries a
//! region's [`Health`]; this module checks each one against the case's `[health]` bounds as
//! it arrives (before the region's samples are forwarded), and sums them per phase into a
//! verdict for `summary.json` and the run's text output.

use crate::error::{CouplerError, Result};
use proto::case::{Case, HealthBounds};
use proto::payload::{Health, HEALTH_DENSITY_TIME, HEALTH_ENERGY, HEALTH_PRESENT};
use serde::Serialize;
use std::collections::BTreeMap;

/// A temperature this far from the fluid's (relative) stops the run whatever `health.stop`
/// says: the region's values would corrupt every region it feeds.
pub const RUNAWAY_TEMPERATURE: f64 = 0.5;
/// Standard errors a single snapshot may exceed a bound by before `stop` acts on it.
const SNAPSHOT_SIGMAS: f64 = 4.0;
/// Standard errors by which a phase mean must lie outside its bound to fail (inside them on
/// either side of it: a warning).
const PHASE_SIGMAS: f64 = 3.0;

/// Verdict of one region in one phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Inside every bound, by more than 3 standard errors.
    Ok,
    /// Within 3 standard errors of a bound (the statistics cannot tell on which side), or a
    /// quantity without a bound looks wrong (temperature drift, a depleted block).
    Warn,
    /// Outside a bound (by more than 3 standard errors for the temperature): the phase's result
    /// is not to be trusted, and the run is not reported as converged.
    Fail,
    /// The solver reports no health.
    Unknown,
}

/// Health of one region over one phase (region units; ratios are dimensionless).
#[derive(Debug, Clone, Serialize)]
pub struct PhaseHealth {
    /// Phase name.
    pub phase: String,
    /// ok / warn / fail / unknown.
    pub verdict: Verdict,
    /// Why (the quantities that decided the verdict).
    pub reason: String,
    /// Exchanges with health in the phase.
    pub exchanges: u64,
    /// Mean kinetic k_BT of the exchanges' snapshots.
    pub temperature: Option<f64>,
    /// The fluid's k_BT.
    pub temperature_target: Option<f64>,
    /// temperature / temperature_target − 1.
    pub temperature_error: Option<f64>,
    /// Standard error of temperature_error: sqrt(2/Σ dof) (sqrt(2/dof) per snapshot).
    pub temperature_se: Option<f64>,
    /// (mean of the second half − mean of the first half of the snapshots) / target.
    pub temperature_drift: Option<f64>,
    /// Energy change per particle over the phase / k_BT (energy-conserving regions only).
    pub energy_drift: Option<f64>,
    /// Largest block density / mean density over the phase's block averages.
    pub density_max: Option<f64>,
    /// Smallest block density / mean density.
    pub density_min: Option<f64>,
    /// Centre of the block of `density_max`, case units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density_max_at: Option<[f64; 2]>,
    /// Centre of the block of `density_min`, case units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density_min_at: Option<[f64; 2]>,
    /// Particles inserted during the phase.
    pub inserted: u64,
    /// Particles deleted during the phase.
    pub deleted: u64,
    /// Insertions asked for during the phase that the region could not place.
    pub failed_insertions: u64,
    /// failed_insertions / (inserted + failed_insertions) of the phase.
    pub insertion_failure_fraction: Option<f64>,
    /// Particles at the start (last exchange before the phase) and end of the phase.
    pub particles_start: Option<u64>,
    pub particles_end: Option<u64>,
    /// particles_end / particles_start − 1.
    pub particle_drift: Option<f64>,
    /// Most particles with non-finite values at one exchange.
    pub nonfinite: u64,
}

/// Running sums of one region in the current phase.
#[derive(Debug, Clone, Default)]
struct Acc {
    temps: Vec<f64>,
    dof: f64,
    target: f64,
    energy: Option<f64>,
    /// Largest and smallest block density / mean, each with its block's centre (region units).
    dmax: Option<(f64, [f64; 2])>,
    dmin: Option<(f64, [f64; 2])>,
    density_complete: bool,
    first: Option<Health>,
    last: Option<Health>,
    nonfinite: u64,
}

/// Health of every region, per phase.
pub struct Monitor {
    bounds: HealthBounds,
    names: Vec<String>,
    /// dt of each region (whether a block average is complete).
    dt: Vec<f64>,
    /// Region length per case length (Eq. 13), to report positions in case units.
    length: Vec<f64>,
    particle: Vec<bool>,
    /// Per region: the usual causes of a breach there ([`cause`]).
    causes: Vec<String>,
    /// Regions that have sent health at least once.
    reported: Vec<bool>,
    phase_names: Vec<String>,
    phase: Option<usize>,
    acc: Vec<Acc>,
    /// Last health before the phase (start of the insertion balance).
    before: Vec<Option<Health>>,
    /// Per region: one entry per finished phase.
    done: Vec<Vec<PhaseHealth>>,
}

/// The usual causes of a breach in region `r`, naming the keys that change them: its time step,
/// a boundary it cannot follow, and with a zero-overlap interface side an interface stress
/// that overshoots (docs/stability.md).
fn cause(r: &proto::case::Region) -> String {
    let interface = proto::Side::ALL
        .into_iter()
        .any(|s| matches!(r.side(s), proto::case::Boundary::Interface { .. }));
    let mut c = format!(
        "the cause is usually too large a dt or a boundary the region cannot follow (lower \
         region.{}.dt or check its coupled sides)",
        r.name
    );
    if interface {
        c.push_str(
            ", or here an interface stress that overshoots (lower schedule.interface_gain: \
             the loop is stable for β < 1 / Σ H/(ρν), README)",
        );
    }
    c
}

fn rel(v: f64, mean: f64) -> f64 {
    if mean > 0.0 {
        v / mean
    } else {
        0.0
    }
}

impl Monitor {
    /// A monitor for the regions of `case`; `particle`: per region, whether it samples
    /// particles ([`crate::plan::Plan::is_particle`]), the regions whose health is judged.
    pub fn new(case: &Case, particle: Vec<bool>) -> Self {
        let n = case.regions.len();
        Monitor {
            bounds: case.health,
            names: case.regions.iter().map(|r| r.name.clone()).collect(),
            dt: case.regions.iter().map(|r| r.dt).collect(),
            length: case
                .regions
                .iter()
                .map(|r| proto::units::UnitMap::between(case.units, r.units_or(case.units)).length)
                .collect(),
            particle,
            causes: case.regions.iter().map(cause).collect(),
            reported: vec![false; n],
            phase_names: case.phases.iter().map(|p| p.name.clone()).collect(),
            phase: None,
            acc: vec![Acc::default(); n],
            before: vec![None; n],
            done: vec![Vec::new(); n],
        }
    }

    /// Start phase `pi`: new sums.
    pub fn start_phase(&mut self, pi: usize) {
        self.phase = Some(pi);
        for (a, b) in self.acc.iter_mut().zip(self.before.iter_mut()) {
            if let Some(l) = a.last {
                *b = Some(l);
            }
            *a = Acc::default();
        }
    }

    fn breach(
        &self,
        r: usize,
        quantity: &str,
        value: f64,
        bound: String,
        iteration: u64,
    ) -> CouplerError {
        CouplerError::Unhealthy {
            region: self.names[r].clone(),
            quantity: quantity.into(),
            value,
            bound,
            iteration,
            cause: self.causes[r].clone(),
        }
    }

    /// Record the health region `r` sent with its `Done` of `iteration`. Non-finite particles
    /// and a runaway temperature stop the run always; with `health.stop`, so does a snapshot
    /// beyond a bound by more than its noise.
    pub fn record(&mut self, r: usize, h: &Health, iteration: u64) -> Result<()> {
        if h.flags & HEALTH_PRESENT == 0 {
            return Ok(());
        }
        self.reported[r] = true;
        self.accumulate(r, h);
        self.check(r, h, iteration)
    }

    /// The checks of [`Monitor::record`] on one report.
    fn check(&self, r: usize, h: &Health, iteration: u64) -> Result<()> {
        let b = self.bounds;
        if h.nonfinite > 0 {
            return Err(self.breach(
                r,
                "particles with non-finite position or velocity",
                h.nonfinite as f64,
                "0".into(),
                iteration,
            ));
        }
        let t_err = rel(h.temperature, h.temperature_target) - 1.0;
        if !t_err.is_finite() || t_err.abs() > RUNAWAY_TEMPERATURE {
            return Err(self.breach(
                r,
                "kinetic temperature k_BT",
                h.temperature,
                format!(
                    "k_BT within {:.0}% of the fluid's {} (runaway: always stops)",
                    100.0 * RUNAWAY_TEMPERATURE,
                    h.temperature_target
                ),
                iteration,
            ));
        }
        let se = if h.dof > 0.0 {
            (2.0 / h.dof).sqrt()
        } else {
            0.0
        };
        let complete = h.density_steps as f64 * self.dt[r] >= 0.999 * HEALTH_DENSITY_TIME;
        let dmax = rel(h.density_max, h.density_mean);
        let drift = (h.initial_particles > 0).then(|| {
            rel(
                (h.initial_particles + h.inserted) as f64 - h.deleted as f64,
                h.initial_particles as f64,
            ) - 1.0
        });
        if b.stop {
            if t_err.abs() > b.temperature_tolerance + SNAPSHOT_SIGMAS * se {
                return Err(self.breach(
                    r,
                    "kinetic temperature k_BT",
                    h.temperature,
                    format!("{} × (1 ± {}) (health.temperature_tolerance, plus {SNAPSHOT_SIGMAS} snapshot standard errors {se:.1e})", h.temperature_target, b.temperature_tolerance),
                    iteration,
                ));
            }
            if complete && dmax > b.density_max {
                return Err(self.breach(
                    r,
                    "largest block density / mean density",
                    dmax,
                    format!("{} (health.density_max)", b.density_max),
                    iteration,
                ));
            }
            if let Some(d) = drift.filter(|d| d.abs() > b.particle_drift) {
                return Err(self.breach(
                    r,
                    "particle number N/N₀ − 1",
                    d,
                    format!("± {} (health.particle_drift)", b.particle_drift),
                    iteration,
                ));
            }
        }
        Ok(())
    }

    /// Add one report to the current phase's sums (before a phase: the start of its balance).
    fn accumulate(&mut self, r: usize, h: &Health) {
        let complete = h.density_steps as f64 * self.dt[r] >= 0.999 * HEALTH_DENSITY_TIME;
        let dmax = rel(h.density_max, h.density_mean);
        if self.phase.is_none() {
            self.before[r] = Some(*h);
            return;
        }
        let a = &mut self.acc[r];
        a.temps.push(h.temperature);
        a.dof += h.dof;
        a.target = h.temperature_target;
        if h.flags & HEALTH_ENERGY != 0 {
            *a.energy.get_or_insert(0.0) += h.energy_drift;
        }
        if h.density_steps > 0 {
            let dmin = rel(h.density_min, h.density_mean);
            // the largest complete block average of the phase; a running (incomplete) one
            // only until the first complete one arrives
            if complete && a.density_complete {
                if a.dmax.is_none_or(|(m, _)| dmax > m) {
                    a.dmax = Some((dmax, h.density_max_at));
                }
                if a.dmin.is_none_or(|(m, _)| dmin < m) {
                    a.dmin = Some((dmin, h.density_min_at));
                }
            } else if complete || !a.density_complete {
                a.dmax = Some((dmax, h.density_max_at));
                a.dmin = Some((dmin, h.density_min_at));
            }
            a.density_complete |= complete;
        }
        a.first.get_or_insert(*h);
        a.last = Some(*h);
        a.nonfinite = a.nonfinite.max(h.nonfinite);
    }

    /// End phase `pi` (named `name`): verdict per particle region, one line each on stderr.
    /// With `health.stop`, a failed verdict is an error.
    pub fn end_phase(&mut self, name: &str, iteration: u64) -> Result<()> {
        self.phase = None;
        let mut first_fail = None;
        for r in 0..self.names.len() {
            if !self.particle[r] {
                continue;
            }
            let ph = self.phase_health(r, name);
            eprintln!("{}", line(&self.names[r], &ph));
            if ph.verdict == Verdict::Fail && first_fail.is_none() {
                first_fail = Some((r, ph.reason.clone()));
            }
            self.done[r].push(ph);
        }
        match first_fail {
            Some((r, reason)) if self.bounds.stop => Err(CouplerError::UnhealthyPhase {
                region: self.names[r].clone(),
                phase: name.into(),
                reason,
                iteration,
                cause: self.causes[r].clone(),
            }),
            _ => Ok(()),
        }
    }

    fn phase_health(&self, r: usize, phase: &str) -> PhaseHealth {
        let a = &self.acc[r];
        let b = self.bounds;
        let n = a.temps.len();
        let mut ph = PhaseHealth {
            phase: phase.into(),
            verdict: Verdict::Unknown,
            reason: "the solver reports no health".into(),
            exchanges: n as u64,
            temperature: None,
            temperature_target: None,
            temperature_error: None,
            temperature_se: None,
            temperature_drift: None,
            energy_drift: a.energy,
            density_max: a.dmax.map(|(d, _)| d),
            density_min: a.dmin.map(|(d, _)| d),
            density_max_at: a.dmax.map(|(_, at)| at.map(|c| c / self.length[r])),
            density_min_at: a.dmin.map(|(_, at)| at.map(|c| c / self.length[r])),
            inserted: 0,
            deleted: 0,
            failed_insertions: 0,
            insertion_failure_fraction: None,
            particles_start: None,
            particles_end: None,
            particle_drift: None,
            nonfinite: a.nonfinite,
        };
        let (Some(first), Some(last)) = (a.first, a.last) else {
            if self.reported[r] {
                ph.reason = "no exchange of the phase finished".into();
            }
            return ph;
        };
        let start = self.before[r].unwrap_or(first);
        let t = a.temps.iter().sum::<f64>() / n as f64;
        let half = n / 2;
        let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len().max(1) as f64;
        let err = rel(t, a.target) - 1.0;
        // one snapshot: Var(k_BT)/k_BT² = 2/dof (a χ² of dof degrees); snapshots one exchange
        // apart are independent (exchange interval ≫ velocity autocorrelation time)
        let se = (2.0 / a.dof.max(1.0)).sqrt();
        ph.temperature = Some(t);
        ph.temperature_target = Some(a.target);
        ph.temperature_error = Some(err);
        ph.temperature_se = Some(se);
        ph.temperature_drift =
            (half > 0).then(|| (mean(&a.temps[half..]) - mean(&a.temps[..half])) / a.target);
        let count = |h: &Health| (h.initial_particles + h.inserted).saturating_sub(h.deleted);
        ph.inserted = last.inserted.saturating_sub(start.inserted);
        ph.deleted = last.deleted.saturating_sub(start.deleted);
        ph.failed_insertions = last
            .failed_insertions
            .saturating_sub(start.failed_insertions);
        let asked = ph.inserted + ph.failed_insertions;
        ph.insertion_failure_fraction =
            (asked > 0).then(|| ph.failed_insertions as f64 / asked as f64);
        let (n0, n1) = (count(&start), count(&last));
        ph.particles_start = Some(n0);
        ph.particles_end = Some(n1);
        let drift = rel(n1 as f64, n0 as f64) - 1.0;
        ph.particle_drift = Some(drift);
        let mut fail = Vec::new();
        let mut warn = Vec::new();
        let tol = b.temperature_tolerance;
        if err.abs() - PHASE_SIGMAS * se > tol {
            fail.push(format!(
                "k_BT {t:.4} is {:+.2}% off {} (bound ±{}%, standard error {:.2}%)",
                100.0 * err,
                a.target,
                100.0 * tol,
                100.0 * se
            ));
        } else if err.abs() + PHASE_SIGMAS * se > tol {
            warn.push(format!(
                "k_BT {t:.4} ({:+.2}%) not distinguishable from the ±{}% bound within {PHASE_SIGMAS} standard errors ({:.2}%)",
                100.0 * err,
                100.0 * tol,
                100.0 * se
            ));
        }
        if let Some(d) = ph.temperature_drift.filter(|d| d.abs() > tol) {
            warn.push(format!("k_BT drifts by {:+.2}% over the phase", 100.0 * d));
        }
        let at =
            |p: Option<[f64; 2]>| p.map_or(String::new(), |[x, y]| format!(" at ({x:.3}, {y:.3})"));
        if let Some(d) = ph.density_max.filter(|&d| d > b.density_max) {
            fail.push(format!(
                "block density {d:.3} × mean{} (bound {})",
                at(ph.density_max_at),
                b.density_max
            ));
        }
        if let Some(d) = ph.density_min.filter(|&d| d * b.density_max < 1.0) {
            warn.push(format!(
                "block density down to {d:.3} × mean{}",
                at(ph.density_min_at)
            ));
        }
        if let Some(f) = ph
            .insertion_failure_fraction
            .filter(|&f| f > b.insertion_failures)
        {
            fail.push(format!(
                "{} of {} insertions not placed ({:.1}%, bound {}%): the imposed normal flux was not delivered",
                ph.failed_insertions,
                ph.inserted + ph.failed_insertions,
                100.0 * f,
                100.0 * b.insertion_failures
            ));
        }
        if drift.abs() > b.particle_drift {
            fail.push(format!(
                "particle number changed by {:+.2}% (bound ±{}%)",
                100.0 * drift,
                100.0 * b.particle_drift
            ));
        }
        if !err.is_finite() {
            fail.push(format!("k_BT {t} is not finite"));
        }
        if a.nonfinite > 0 {
            fail.push(format!("{} particles non-finite", a.nonfinite));
        }
        (ph.verdict, ph.reason) = if !fail.is_empty() {
            (Verdict::Fail, fail.join("; "))
        } else if !warn.is_empty() {
            (Verdict::Warn, warn.join("; "))
        } else {
            (
                Verdict::Ok,
                format!(
                    "k_BT {:+.2}% ± {:.2}%, inside every bound",
                    100.0 * err,
                    100.0 * se
                ),
            )
        };
        ph
    }

    /// The run stopped inside a phase: its health so far, as the phase's entry (not printed).
    pub fn stopped(&mut self) {
        let Some(pi) = self.phase.take() else {
            return;
        };
        let name = format!("{} (stopped)", self.phase_names[pi]);
        for r in 0..self.names.len() {
            if self.particle[r] {
                let ph = self.phase_health(r, &name);
                self.done[r].push(ph);
            }
        }
    }

    /// Whether any finished phase of any region failed.
    pub fn failed(&self) -> bool {
        self.done
            .iter()
            .flatten()
            .any(|p| p.verdict == Verdict::Fail)
    }

    /// Per particle region, its phases' health.
    pub fn report(&self) -> BTreeMap<String, Vec<PhaseHealth>> {
        self.names
            .iter()
            .zip(&self.done)
            .zip(&self.particle)
            .filter(|(_, &p)| p)
            .map(|((n, d), _)| (n.clone(), d.clone()))
            .collect()
    }
}

/// The text line of one region's phase health.
fn line(region: &str, p: &PhaseHealth) -> String {
    let f = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |x| format!("{x:.d$}"));
    format!(
        "  health {region:<8} {:<12} {:<7} k_BT {} (target {}), density {}..{} × mean, N {} → {} (+{} −{}): {}",
        p.phase,
        format!("{:?}", p.verdict).to_lowercase(),
        f(p.temperature, 4),
        f(p.temperature_target, 2),
        f(p.density_min, 2),
        f(p.density_max, 2),
        p.particles_start.map_or("-".into(), |n| n.to_string()),
        p.particles_end.map_or("-".into(), |n| n.to_string()),
        p.inserted,
        p.deleted,
        p.reason
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proto::payload::HEALTH_PRESENT;

    /// A healthy report of a region of 600 particles at k_BT = 1 that has inserted and failed
    /// `inserted` and `failed` particles since it was built.
    fn report(inserted: u64, failed: u64) -> Health {
        Health {
            flags: HEALTH_PRESENT,
            blocks: 10,
            temperature: 1.0,
            dof: 1800.0,
            temperature_target: 1.0,
            energy_drift: 0.0,
            density_mean: 3.0,
            density_max: 3.3,
            density_min: 2.7,
            density_steps: 2000,
            inserted,
            deleted: inserted,
            initial_particles: 600,
            nonfinite: 0,
            failed_insertions: failed,
            density_max_at: [0.0; 2],
            density_min_at: [0.0; 2],
        }
    }

    /// The monitor of `case`, its particle regions by their solver.
    fn monitor(case: &Case) -> Monitor {
        let particle = case
            .regions
            .iter()
            .map(|r| r.solver.is_particle())
            .collect();
        Monitor::new(case, particle)
    }

    /// The insertion-failure bound (default 5% of the insertions asked for in the phase):
    /// 4 failed of 1000 asked is ok, 100 of 1000 (the MD open side at 4 times the tested flux
    /// fails on about half, docs/stability.md) is a failed verdict that names the count, and
    /// the run is then not reported converged.
    #[test]
    fn failed_insertions_beyond_the_bound_fail_the_phase() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../cases/dpd-ns-couette-small.toml");
        let case = proto::Case::load(&path).expect("case loads");
        let r = case.region_index("dpd").expect("dpd region");
        for (failed, verdict) in [(4, Verdict::Ok), (100, Verdict::Fail)] {
            let mut m = monitor(&case);
            m.record(r, &report(0, 0), 0).expect("healthy");
            m.start_phase(0);
            m.record(r, &report(500, failed / 2), 1)
                .expect("not a stop");
            m.record(r, &report(1000 - failed, failed), 2)
                .expect("not a stop");
            m.end_phase("transient", 2).expect("health.stop is off");
            let ph = &m.report()["dpd"][0];
            assert_eq!(ph.failed_insertions, failed, "{ph:?}");
            assert_eq!(ph.verdict, verdict, "{ph:?}");
            assert_eq!(m.failed(), verdict == Verdict::Fail);
            if verdict == Verdict::Fail {
                assert!(
                    ph.reason.contains("100 of 1000 insertions not placed"),
                    "{ph:?}"
                );
            }
        }
    }
    /// A depleted block is placed in case units: the immiscible cavity's MD region has 10 of
    /// its lengths per case length (L_MD = 100, L = 10), so a block centred at (5, 95) in MD
    /// units is at (0.5, 9.5); of two complete averages the phase keeps the thinner one's place.
    #[test]
    fn a_depleted_block_is_placed_in_case_units() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../cases/cavity-immiscible.toml");
        let case = proto::Case::load(&path).expect("case loads");
        let r = case.region_index("md").expect("md region");
        let mut m = monitor(&case);
        let steps = (HEALTH_DENSITY_TIME / case.regions[r].dt).ceil() as u64;
        let thin = |dmin: f64, at: [f64; 2]| Health {
            density_steps: steps,
            density_min: dmin,
            density_min_at: at,
            density_max_at: [55.0, 85.0],
            ..report(0, 0)
        };
        m.record(r, &report(0, 0), 0).expect("healthy");
        m.start_phase(0);
        m.record(r, &thin(0.9, [45.0, 75.0]), 1)
            .expect("not a stop");
        m.record(r, &thin(0.6, [5.0, 95.0]), 2).expect("not a stop");
        m.record(r, &thin(0.8, [25.0, 85.0]), 3)
            .expect("not a stop");
        m.end_phase("transient", 3).expect("health.stop is off");
        let ph = &m.report()["md"][0];
        assert_eq!(ph.density_min_at, Some([0.5, 9.5]), "{ph:?}");
        assert_eq!(ph.density_max_at, Some([5.5, 8.5]), "{ph:?}");
        assert_eq!(ph.verdict, Verdict::Warn, "{ph:?}");
        assert!(
            ph.reason.contains("0.200 × mean at (0.500, 9.500)"),
            "{ph:?}"
        );
    }
}
