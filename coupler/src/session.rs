//! One coupled run: launch, handshake, the Schwarz iteration through the case's phases, final
//! sampling, output and cleanup (ARCHITECTURE.md §5).

use crate::error::{CouplerError, Result};
use crate::output::{RegionReport, RunReport};
use crate::pipeline::schwarz;
use crate::pipeline::timers::Timers;
use crate::pipeline::transport::{Heard, Transport};
use crate::plan::Plan;
use crate::run_options::RunOptions;
use proto::case::{Acceleration, Case};
use proto::payload::*;
use std::path::Path;
use std::time::Duration;

#[path = "pipeline/collect.rs"]
mod collect;
#[path = "pipeline/phases.rs"]
mod phases;
#[path = "session_checkpoint.rs"]
mod session_checkpoint;

pub(crate) fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

pub(crate) struct Session<'a> {
    case: &'a Case,
    plan: &'a Plan,
    /// channels, processes and the latest samples ([`crate::pipeline::transport`])
    t: Transport<'a>,
    /// current boundary values per exchange (case units, [u, v] per point)
    bc: Vec<Option<Vec<[f64; 2]>>>,
    /// sampled values of the previous iteration per region and probe set (case units)
    previous: Vec<Vec<Option<Vec<[f64; 2]>>>>,
    regions: Vec<RegionReport>,
    timeout: Duration,
    stats: crate::tracker::Tracker,
    /// per-window samples of the current phase (errors of the final averages)
    series: crate::window_series::WindowSeries,
    interfaces: crate::interface::Interfaces,
    health: crate::health::Monitor,
    /// Aitken state of the lagged exchanges (`schedule.acceleration`).
    accel: crate::acceleration::Aitken,
    /// IQN-ILS state of the lagged exchanges (`schedule.acceleration = "iqn-ils"`).
    iqn: crate::iqn_ils::IqnIls,
    /// IQN-ILS's values of this sweep for each lagged exchange (taken when it is sent).
    iqn_next: Vec<Option<Vec<[f64; 2]>>>,
    /// ω of the current sweep for the lagged exchanges (None: plain relaxation).
    omega_now: Option<f64>,
    /// Noise / U of the last exchange (largest standard error of a particle mean).
    last_noise: f64,
    /// Wall time per stage.
    timers: Timers,
}

/// A failed run: the error and the report of what ran before it.
pub(crate) type Failure = Box<(CouplerError, Option<RunReport>)>;

impl<'a> Session<'a> {
    /// Launch the solvers, run every phase and sample the result.
    pub(crate) fn run(
        case: &'a Case,
        plan: &'a Plan,
        run_id: &str,
        out: &Path,
        opts: &RunOptions,
    ) -> std::result::Result<RunReport, Failure> {
        let fail = |e: CouplerError| Box::new((e, None));
        let mut timers = Timers::default();
        timers.startup.start();
        let t = Transport::open(case, plan, run_id, out, opts.interrupted.clone()).map_err(fail)?;
        crate::pipeline::report::write_processes(out, run_id, &t.fleet);
        let mut s = Session {
            case,
            plan,
            t,
            bc: vec![None; plan.exchanges.len()],
            previous: plan
                .regions
                .iter()
                .map(|p| vec![None; p.probe_sets.len()])
                .collect(),
            regions: case
                .regions
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let p = &plan.regions[i];
                    RegionReport::new(r, &p.binary, p.info.cells())
                })
                .collect(),
            timeout: Duration::from_secs_f64(case.schedule.timeout_s),
            stats: crate::tracker::Tracker::new(plan),
            series: crate::window_series::WindowSeries::new(plan),
            interfaces: crate::interface::Interfaces::new(case, plan),
            health: crate::health::Monitor::new(
                case,
                (0..plan.regions.len())
                    .map(|r| plan.is_particle(r))
                    .collect(),
            ),
            accel: crate::acceleration::Aitken::default(),
            iqn: crate::iqn_ils::IqnIls::default(),
            iqn_next: vec![None; plan.exchanges.len()],
            omega_now: None,
            last_noise: 0.0,
            timers,
        };
        let mut report = RunReport::empty(case);
        let r = s.drive(&mut report, opts, out);
        match r {
            Ok(()) => {
                s.t.fleet.wait_all(Duration::from_secs(5));
                report.regions = s.regions.clone();
                report.timers = s.timers.report();
                eprintln!("{}", report.timers.line());
                Ok(report)
            }
            Err(e) => {
                report.failed_at_unix = Some(unix_now());
                // stop everybody, politely first
                for l in s.t.links.iter_mut() {
                    let _ = l.command(CommandKind::Shutdown, 0, 0, 0, 0.0);
                }
                s.t.fleet.wait_all(Duration::from_millis(500));
                report.regions = s.regions.clone();
                report.timers = s.timers.report();
                s.health.stopped();
                report.health = s.health.report();
                Err(Box::new((e, Some(report))))
            }
        }
    }

    /// Send every interface stress: −τ to side a, +τ to side b.
    fn send_interface_stress(&mut self, iteration: u64) -> Result<()> {
        for (k, it) in self.plan.interfaces.iter().enumerate() {
            for (r, side, sign) in [(it.a, it.side_a, -1.0), (it.b, it.side_b, 1.0)] {
                let map = self.plan.regions[r].map;
                let recs = schwarz::to_region(&it.points, &self.interfaces.stress[k], sign, map);
                self.t.send_bc(
                    r,
                    BcKind::Stress,
                    side as u32,
                    iteration,
                    (map.length, map.velocity),
                    &recs,
                )?;
            }
        }
        Ok(())
    }

    /// The source's latest values at exchange `e`'s points ([`schwarz::sampled`]).
    fn sampled(&self, e: usize, windows: bool) -> Result<Vec<[f64; 2]>> {
        schwarz::sampled(
            self.case,
            self.plan,
            &self.t.latest,
            &self.series,
            e,
            windows,
        )
    }

    /// The acceleration of this sweep for the lagged exchanges: Aitken's ω
    /// ([`crate::acceleration`]), or IQN-ILS's values ([`crate::iqn_ils`], kept in `iqn_next`);
    /// `None` for an ω without acceleration.
    fn sweep_omega(&mut self, windows: bool) -> Result<Option<f64>> {
        let case = self.case;
        if case.schedule.acceleration == Acceleration::None {
            return Ok(None);
        }
        let mut pairs = Vec::new();
        for e in (0..self.plan.exchanges.len()).filter(|&e| schwarz::lagged(case, self.plan, e)) {
            if self.bc[e].is_some() {
                pairs.push((e, self.sampled(e, windows)?));
            }
        }
        let active =
            |r: &[f64]| schwarz::acceleration_active(r, case.velocity_scale, self.last_noise);
        if case.schedule.acceleration == Acceleration::IqnIls {
            let (mut x, mut xt) = (Vec::new(), Vec::new());
            for (e, new) in &pairs {
                let Some(old) = self.bc[*e].as_deref() else {
                    continue;
                };
                x.extend(old.iter().flatten());
                xt.extend(new.iter().flatten());
            }
            let r: Vec<f64> = xt.iter().zip(&x).map(|(a, b)| a - b).collect();
            let on = active(&r);
            let next = self.iqn.next(&x, &xt, case.schedule.relaxation, on);
            let mut k = 0;
            for (e, new) in &pairs {
                let n = new.len();
                self.iqn_next[*e] = Some(
                    next[2 * k..2 * (k + n)]
                        .chunks_exact(2)
                        .map(|c| [c[0], c[1]])
                        .collect(),
                );
                k += n;
            }
            return Ok(None);
        }
        let r = schwarz::sweep_residual(
            pairs
                .into_iter()
                .filter_map(|(e, new)| self.bc[e].as_deref().map(|old| (old, new))),
        );
        let on = active(&r);
        Ok(Some(self.accel.omega(&r, case.schedule.relaxation, on)))
    }

    /// Map the latest source samples onto region `r`'s coupled sides (units, relaxation,
    /// mass flux) and send them; with `windows`, a particle source's values of its last window
    /// alone (recorded in `series`) instead of its running averages.
    fn send_boundaries(&mut self, r: usize, iteration: u64, windows: bool) -> Result<()> {
        let case = self.case;
        self.timers.schwarz_update.start();
        let ex: Vec<usize> = (0..self.plan.exchanges.len())
            .filter(|&e| self.plan.exchanges[e].receiver == r)
            .collect();
        for &e in &ex {
            if let Some(v) = self.iqn_next[e].take() {
                self.bc[e] = Some(v);
                continue;
            }
            let sampled = self.sampled(e, windows)?;
            let omega = match self.omega_now {
                Some(w) if schwarz::lagged(case, self.plan, e) => w,
                _ => case.schedule.relaxation,
            };
            self.bc[e] = Some(schwarz::relax(self.bc[e].as_deref(), sampled, omega));
        }
        if case.schedule.mass_flux_correction && !ex.is_empty() {
            crate::flux::correct(self.plan, &ex, &mut self.bc, &case.regions[r]);
        }
        let map = self.plan.regions[r].map;
        let mut out = Vec::with_capacity(ex.len());
        for &e in &ex {
            let x = &self.plan.exchanges[e];
            let Some(vals) = self.bc[e].as_ref() else {
                continue; // set above
            };
            out.push((
                x.side,
                schwarz::to_region(&x.points, vals, map.velocity, map),
            ));
        }
        self.timers.schwarz_update.stop();
        self.timers.transport_send.start();
        for (side, recs) in out {
            self.t.send_bc(
                r,
                BcKind::Values,
                side as u32,
                iteration,
                (map.length, map.velocity),
                &recs,
            )?;
        }
        self.timers.transport_send.stop();
        Ok(())
    }

    /// [`Transport::wait_for`], recording what the status messages report.
    fn wait_for(
        &mut self,
        who: &[usize],
        kind: StatusKind,
        seqs: &[u64],
        deadline: Duration,
    ) -> Result<()> {
        let mut heard = Heard {
            regions: &mut self.regions,
            health: &mut self.health,
        };
        self.timers.transport_wait.start();
        let r = self.t.wait_for(&mut heard, who, kind, seqs, deadline);
        self.timers.transport_wait.stop();
        r
    }
}
