//! One coupled run: launch, handshake, the Schwarz iteration through the case's phases, final
//! sampling, output and cleanup (ARCHITECTURE.md §5).

use crate::error::{CouplerError, Result};
use crate::launch::Fleet;
use crate::output::{self, CutResult, MapResult, RegionReport, RunReport};
use crate::plan::Plan;
use crate::run_options::RunOptions;
use crate::steady::Steadiness;
use indicatif::{ProgressBar, ProgressStyle};
use proto::case::{Acceleration, BoundaryValues, Case, Mode, SolverKind, Until};
use proto::channel::{create_node, CouplerWake, RegionLink, SampleMessage};
use proto::payload::*;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[path = "session_checkpoint.rs"]
mod session_checkpoint;

pub(crate) fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// [`Session::slow_mode_estimate`], case units.
#[derive(Debug, Clone, Copy)]
struct SlowModeEstimate {
    /// sd of the mode before averaging
    sd: f64,
    /// relaxation time τ_s
    time: Option<f64>,
    /// what the average keeps of it
    se: f64,
}

pub(crate) struct Session<'a> {
    case: &'a Case,
    plan: &'a Plan,
    links: Vec<RegionLink>,
    wake: CouplerWake,
    fleet: Fleet,
    /// latest samples per region and probe set
    latest: Vec<Vec<Option<SampleMessage>>>,
    /// current boundary values per exchange (case units, [u, v] per point)
    bc: Vec<Option<Vec<[f64; 2]>>>,
    /// sampled values of the previous iteration per region and probe set (case units)
    previous: Vec<Vec<Option<Vec<[f64; 2]>>>>,
    last_heard: Vec<Instant>,
    regions: Vec<RegionReport>,
    timeout: Duration,
    interrupted: Option<Arc<AtomicBool>>,
    stats: crate::statistics::Tracker,
    /// per-window samples of the current phase (errors of the final averages)
    series: crate::statistics::WindowSeries,
    interfaces: crate::interface::Interfaces,
    health: crate::health::Monitor,
    /// Aitken state of the lagged exchanges (`schedule.acceleration`).
    accel: crate::acceleration::Aitken,
    /// ω of the current sweep for the lagged exchanges (None: plain relaxation).
    omega_now: Option<f64>,
    /// Noise / U of the last exchange (largest standard error of a particle mean).
    last_noise: f64,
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
        let node = create_node(run_id, "td-coupler").map_err(|e| fail(e.into()))?;
        let wake =
            CouplerWake::open(&node, run_id, case.regions.len()).map_err(|e| fail(e.into()))?;
        let mut links = Vec::new();
        for (i, r) in case.regions.iter().enumerate() {
            let max_bc = plan
                .regions
                .iter()
                .flat_map(|p| p.probe_sets.iter().map(Vec::len))
                .chain(plan.exchanges.iter().map(|e| e.points.len()))
                .max()
                .unwrap_or(1);
            links.push(
                RegionLink::open(&node, run_id, &r.name, i as u32, max_bc)
                    .map_err(|e| fail(e.into()))?,
            );
        }
        let fleet = Fleet::spawn(case, plan, run_id, out).map_err(fail)?;
        let _ = std::fs::write(
            out.join("processes.json"),
            serde_json::to_string_pretty(&serde_json::json!({
                "coupler": std::process::id(),
                "run_id": run_id,
                "regions": fleet.pids().into_iter().map(|(n, p)| (n, p.unwrap_or(0))).collect::<std::collections::BTreeMap<_, _>>(),
            }))
            .unwrap_or_default(),
        );
        let n = case.regions.len();
        let mut s = Session {
            case,
            plan,
            links,
            wake,
            fleet,
            latest: plan
                .regions
                .iter()
                .map(|p| vec![None; p.probe_sets.len()])
                .collect(),
            bc: vec![None; plan.exchanges.len()],
            previous: plan
                .regions
                .iter()
                .map(|p| vec![None; p.probe_sets.len()])
                .collect(),
            last_heard: vec![Instant::now(); n],
            regions: case
                .regions
                .iter()
                .enumerate()
                .map(|(i, r)| RegionReport::new(r, &plan.regions[i].binary))
                .collect(),
            timeout: Duration::from_secs_f64(case.schedule.timeout_s),
            interrupted: opts.interrupted.clone(),
            stats: crate::statistics::Tracker::new(plan),
            series: crate::statistics::WindowSeries::new(plan),
            interfaces: crate::interface::Interfaces::new(case, plan),
            health: crate::health::Monitor::new(case),
            accel: crate::acceleration::Aitken::default(),
            omega_now: None,
            last_noise: 0.0,
        };
        let mut report = RunReport::empty(case);
        let r = s.drive(&mut report, opts, out);
        match r {
            Ok(()) => {
                s.fleet.wait_all(Duration::from_secs(5));
                report.regions = s.regions.clone();
                Ok(report)
            }
            Err(e) => {
                report.failed_at_unix = Some(unix_now());
                // stop everybody, politely first
                for l in s.links.iter_mut() {
                    let _ = l.command(CommandKind::Shutdown, 0, 0, 0, 0.0);
                }
                s.fleet.wait_all(Duration::from_millis(500));
                report.regions = s.regions.clone();
                s.health.stopped();
                report.health = s.health.report();
                Err(Box::new((e, Some(report))))
            }
        }
    }

    fn drive(&mut self, report: &mut RunReport, opts: &RunOptions, out: &Path) -> Result<()> {
        let case = self.case;
        // 1. everybody up
        let all: Vec<usize> = (0..case.regions.len()).collect();
        self.wait_for(
            &all,
            StatusKind::Ready,
            &vec![0; all.len()],
            Duration::from_secs_f64(case.schedule.startup_timeout_s),
        )?;
        // 2. probe sets, then initial samples
        for (ri, p) in self.plan.regions.iter().enumerate() {
            for (set, pts) in p.probe_sets.iter().enumerate() {
                let recs: Vec<PointValue> = pts
                    .iter()
                    .map(|q| PointValue {
                        x: q[0] * p.map.length,
                        y: q[1] * p.map.length,
                        u: 0.0,
                        v: 0.0,
                    })
                    .collect();
                self.links[ri].send_bc(
                    BcKind::Probes,
                    set as u32,
                    0,
                    (p.map.length, p.map.velocity),
                    &recs,
                )?;
            }
        }
        // a resumed run: the solvers take their checkpointed state, the coupler its own
        let mut ckpt = session_checkpoint::Checkpointer::new(self.case, self.plan, out, opts)?;
        let resumed = match &opts.resume {
            Some(m) => Some(self.restore_checkpoint(m, out)?),
            None => {
                let seqs: Vec<u64> = (0..all.len())
                    .map(|ri| self.links[ri].command(CommandKind::Sample, 0, 0, 0, 0.0))
                    .collect::<proto::Result<_>>()?;
                self.wait_for(&all, StatusKind::Done, &seqs, self.timeout)?;
                let _ = self.change_since_last(); // the initial state is the first reference point
                None
            }
        };
        // 3. phases
        let (mut at, mut run) = match resumed {
            Some((at, run)) => (Some(at), run),
            None => (None, session_checkpoint::Progress::new()),
        };
        let t_run = Instant::now();
        let coupled_before = run.coupled_s;
        for (pi, ph) in case.phases.iter().enumerate() {
            if at.as_ref().is_some_and(|a| a.position.phase > pi) {
                continue; // finished before the checkpoint; its report is in `run.phases`
            }
            let bar = progress_bar(opts.progress, ph.max_iterations, &ph.name);
            // without a terminal (a batch job, a log file) a plain line once a minute
            let mut lines = (opts.progress && bar.is_none()).then(|| ProgressLines::new(&ph.name));
            self.health.start_phase(pi);
            let (mut steady, k0, ended) = match at.take() {
                Some(a) => (
                    a.steady
                        .with_settings(ph.tolerance, ph.window, ph.min_iterations),
                    a.position.done,
                    a.position.ended,
                ),
                None => {
                    if ph.until == Until::Settled {
                        self.stats.start_phase();
                    }
                    self.series.start_phase();
                    self.accel.reset();
                    if ph.average {
                        self.stats.start_average();
                    }
                    (
                        Steadiness::new(ph.tolerance, ph.window, ph.min_iterations),
                        0,
                        None,
                    )
                }
            };
            let mut reached = ended.unwrap_or(false);
            if let Some(b) = &bar {
                b.set_position(k0);
            }
            let mut k = k0;
            let mut phase_wall = 0.0;
            while ended.is_none() && k < ph.max_iterations {
                run.iteration += 1;
                let iteration = run.iteration;
                let flags = if ph.average && k > 0 {
                    FLAG_ACCUMULATE
                } else {
                    0
                };
                let t_it = Instant::now();
                let (residual, noise, compute) = self.iterate(pi, iteration, flags)?;
                self.last_noise = noise;
                let wall = t_it.elapsed().as_secs_f64();
                phase_wall += wall;
                run.exchange_s += (wall - compute).max(0.0);
                run.residual_log.push((iteration, pi, residual, noise));
                self.stats
                    .record(case, self.plan, &self.latest, flags & FLAG_ACCUMULATE != 0);
                self.series
                    .record(case, &self.latest, flags & FLAG_ACCUMULATE != 0);
                if ph.average && ph.boundary_values() == BoundaryValues::Window {
                    self.series.record_continuum(case, &self.latest);
                }
                let done = steady.push(residual, noise);
                k += 1;
                if let Some(b) = &bar {
                    b.set_position(k);
                    b.set_message(format!("residual {residual:.2e} (noise {noise:.1e})"));
                }
                if let Some(l) = &mut lines {
                    l.tick(k, ph.max_iterations, residual, noise);
                }
                let stop = (ph.until == Until::Steady && done)
                    || (ph.until == Until::Settled
                        && k >= ph.min_iterations
                        && self
                            .stats
                            .settled(self.plan, ph.window as usize, ph.tolerance));
                if stop {
                    reached = true;
                }
                if ckpt.due(iteration) {
                    run.coupled_s = coupled_before + t_run.elapsed().as_secs_f64();
                    let pos = session_checkpoint::Position {
                        phase: pi,
                        done: k,
                        ended: stop.then_some(true),
                    };
                    self.write_checkpoint(&mut ckpt, &pos, &steady, &run)?;
                }
                if stop {
                    break;
                }
            }
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            if pi + 1 == case.phases.len() && ckpt.enabled() && !ckpt.written(run.iteration) {
                // the final checkpoint: a resume can extend the last phase from here
                run.coupled_s = coupled_before + t_run.elapsed().as_secs_f64();
                let pos = session_checkpoint::Position {
                    phase: pi,
                    done: k,
                    ended: reached.then_some(true),
                };
                self.write_checkpoint(&mut ckpt, &pos, &steady, &run)?;
            }
            let iters = steady.count();
            run.phases.push(output::PhaseReport {
                name: ph.name.clone(),
                iterations: iters,
                steady: ph.until == Until::Iterations || reached,
                final_residual: steady.last(),
            });
            report.phases = run.phases.clone();
            *report.phase_wall_s.entry(ph.name.clone()).or_insert(0.0) += phase_wall;
            if matches!(ph.until, Until::Steady | Until::Settled) && !reached {
                run.status = "max_iterations".into();
            }
            eprintln!(
                "phase {:<12} {:>6} iterations, residual {:.2e}{}",
                ph.name,
                iters,
                steady.last(),
                if matches!(ph.until, Until::Steady | Until::Settled) && !reached {
                    "  (not steady: max_iterations reached)"
                } else {
                    ""
                }
            );
            self.health.end_phase(&ph.name, run.iteration)?;
        }
        if let Some(line) = ckpt.summary() {
            eprintln!("{line}");
        }
        let iteration = run.iteration;
        report.iterations = iteration;
        report.status = run.status;
        report.health = self.health.report();
        if self.health.failed() {
            report.status = "unhealthy".into(); // outside the [health] bounds: never converged
        }
        report.exchange_s = run.exchange_s;
        report.coupled_s = coupled_before + t_run.elapsed().as_secs_f64();
        report.residuals = run.residual_log;
        // 4. cuts
        report.cuts = self.collect_cuts()?;
        report.maps = self.collect_maps()?;
        let slow = self.slow_mode_estimate(&report.phases);
        for c in report.cuts.iter_mut() {
            if let Some(e) = c.errors.as_mut() {
                e.set_slow_mode(slow.map(|s| (s.sd, s.time, s.se)), case.velocity_scale);
            }
        }
        report.statistical_error = self.stats.report(case, self.plan);
        report.interfaces = self.interfaces.report(case, self.plan, &self.latest);
        // 5. output by the solvers, then they exit
        let seqs: Vec<u64> = (0..all.len())
            .map(|ri| self.links[ri].command(CommandKind::Finish, 0, iteration, 0, 0.0))
            .collect::<proto::Result<_>>()?;
        self.wait_for(
            &all,
            StatusKind::Finished,
            &seqs,
            Duration::from_secs(120).max(self.timeout),
        )?;
        Ok(())
    }

    /// The slow Schwarz mode behind the last averaging phase ([`crate::slow_mode`]): its sd
    /// before the phase, its relaxation time (the windows fitted to the start-up × the
    /// exchange interval of the phase before, where that history was recorded) and what the
    /// phase's average keeps of it. None without an averaging phase or a particle-sampled
    /// exchange.
    fn slow_mode_estimate(&self, phases: &[output::PhaseReport]) -> Option<SlowModeEstimate> {
        let case = self.case;
        let last = case.phases.iter().rposition(|p| p.average)?;
        let (sd, windows) = self.stats.slow_mode(self.plan)?;
        let time = windows
            .zip(last.checked_sub(1))
            .map(|(w, p)| w * case.phases[p].tau);
        let t_avg = phases.get(last).map_or(0.0, |p| p.iterations as f64) * case.phases[last].tau;
        let se = match (case.phases[last].boundary_values(), time) {
            (BoundaryValues::Window, Some(t)) if t_avg > 0.0 => {
                sd * crate::slow_mode::averaged_fraction(t / t_avg)
            }
            _ => sd,
        };
        Some(SlowModeEstimate { sd, time, se })
    }

    /// One Schwarz iteration; returns (residual, noise, compute seconds on the critical path).
    /// The residual is the largest change, since the previous iteration, of any sampled value
    /// (exchanged boundary values and cut probes) relative to the velocity scale; the noise is
    /// the largest standard error of a sampled mean on the same scale.
    fn iterate(&mut self, phase: usize, iteration: u64, flags: u32) -> Result<(f64, f64, f64)> {
        let case = self.case;
        let order: Vec<usize> = case
            .schedule
            .order
            .iter()
            .map(|n| case.region_index(n).expect("validated"))
            .collect();
        let before: Vec<f64> = self.regions.iter().map(|r| r.compute_s).collect();
        if !self.plan.interfaces.is_empty() {
            self.interfaces.update(case, self.plan, &self.latest, phase);
            self.send_interface_stress(iteration)?;
        }
        // an averaging phase with `boundary_values = "window"` sends each window's own values of
        // the particle regions, recovered from the running averages as they arrive
        let windows = case.phases[phase].average
            && case.phases[phase].boundary_values() == BoundaryValues::Window;
        let accumulated = flags & FLAG_ACCUMULATE != 0;
        self.omega_now = self.sweep_omega(windows)?;
        match case.schedule.mode {
            Mode::Sequential => {
                for &r in &order {
                    if windows {
                        self.series.record(case, &self.latest, accumulated);
                    }
                    self.send_boundaries(r, iteration, windows)?;
                    let seq = self.advance(r, phase, iteration, flags)?;
                    self.wait_for(&[r], StatusKind::Done, &[seq], self.timeout)?;
                }
            }
            Mode::Concurrent => {
                if windows {
                    self.series.record(case, &self.latest, accumulated);
                }
                for &r in &order {
                    self.send_boundaries(r, iteration, windows)?;
                }
                let mut seqs = Vec::new();
                for &r in &order {
                    seqs.push(self.advance(r, phase, iteration, flags)?);
                }
                self.wait_for(&order, StatusKind::Done, &seqs, self.timeout)?;
            }
        }
        let deltas: Vec<f64> = self
            .regions
            .iter()
            .zip(before)
            .map(|(r, b)| r.compute_s - b)
            .collect();
        let compute = match case.schedule.mode {
            Mode::Sequential => deltas.iter().sum(),
            Mode::Concurrent => deltas.iter().cloned().fold(0.0, f64::max),
        };
        let (residual, noise) = self.change_since_last();
        Ok((residual, noise, compute))
    }

    /// Largest change of any sampled value since the last call, and the largest standard error,
    /// both relative to the velocity scale.
    fn change_since_last(&mut self) -> (f64, f64) {
        let u_scale = self.case.velocity_scale;
        let mut residual: f64 = 0.0;
        let mut noise: f64 = 0.0;
        for (r, sets) in self.latest.iter().enumerate() {
            let vel = self.plan.regions[r].map.velocity;
            for (k, msg) in sets.iter().enumerate() {
                let Some(msg) = msg else { continue };
                let now: Vec<[f64; 2]> =
                    msg.records.iter().map(|s| [s.u / vel, s.v / vel]).collect();
                let f = crate::statistics::correlation_factor(self.case, r);
                for s in &msg.records {
                    if let Some(se) = crate::statistics::standard_error(s, f) {
                        noise = noise.max(se[0].max(se[1]) / vel / u_scale);
                    }
                }
                match &self.previous[r][k] {
                    Some(old) if old.len() == now.len() => {
                        for (o, n) in old.iter().zip(&now) {
                            residual = residual
                                .max((n[0] - o[0]).abs().max((n[1] - o[1]).abs()) / u_scale);
                        }
                    }
                    _ => residual = f64::INFINITY,
                }
                self.previous[r][k] = Some(now);
            }
        }
        (residual, noise)
    }

    /// Send every interface stress: −τ to side a, +τ to side b.
    fn send_interface_stress(&mut self, iteration: u64) -> Result<()> {
        for (k, it) in self.plan.interfaces.iter().enumerate() {
            for (r, side, sign) in [(it.a, it.side_a, -1.0), (it.b, it.side_b, 1.0)] {
                let map = self.plan.regions[r].map;
                let recs: Vec<PointValue> = it
                    .points
                    .iter()
                    .zip(&self.interfaces.stress[k])
                    .map(|(p, t)| PointValue {
                        x: p[0] * map.length,
                        y: p[1] * map.length,
                        u: sign * t[0],
                        v: sign * t[1],
                    })
                    .collect();
                self.links[r].send_bc(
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

    fn advance(&mut self, r: usize, phase: usize, iteration: u64, flags: u32) -> Result<u64> {
        let steps = self.plan.regions[r].steps[phase];
        let tau = steps as f64 * self.case.regions[r].dt;
        self.last_heard[r] = Instant::now();
        Ok(self.links[r].command(CommandKind::Advance, flags, iteration, steps, tau)?)
    }

    /// Map the latest source samples onto region `r`'s coupled sides (units, relaxation,
    /// mass flux) and send them; with `windows`, a particle source's values of its last window
    /// alone (recorded in `series`) instead of its running averages.
    /// The source's latest values at exchange `e`'s points, case units (with `windows`, a
    /// particle source's last window instead of its running average).
    fn sampled(&self, e: usize, windows: bool) -> Result<Vec<[f64; 2]>> {
        let case = self.case;
        let x = &self.plan.exchanges[e];
        let src_map = self.plan.regions[x.source].map;
        let msg = self.latest[x.source][x.source_set as usize]
            .as_ref()
            .ok_or_else(|| {
                CouplerError::Proto(proto::ProtoError::Protocol(format!(
                    "no samples yet from `{}` for {}",
                    case.regions[x.source].name,
                    x.label(case)
                )))
            })?;
        if msg.records.len() != x.points.len() {
            return Err(CouplerError::Proto(proto::ProtoError::Protocol(format!(
                "`{}` sent {} samples for {}, expected {}",
                case.regions[x.source].name,
                msg.records.len(),
                x.label(case),
                x.points.len()
            ))));
        }
        let records = if windows {
            self.series
                .last_window(x.source, x.source_set as usize)
                .unwrap_or(&msg.records)
        } else {
            &msg.records
        };
        Ok(records
            .iter()
            .map(|s| [s.u / src_map.velocity, s.v / src_map.velocity])
            .collect())
    }

    /// Exchanges whose source advances after their receiver in a sweep (all of them when the
    /// regions advance concurrently): the values one sweep hands to the next.
    fn lagged(&self, e: usize) -> bool {
        let case = self.case;
        let x = &self.plan.exchanges[e];
        match case.schedule.mode {
            Mode::Concurrent => true,
            Mode::Sequential => {
                let pos = |r: usize| {
                    case.schedule
                        .order
                        .iter()
                        .position(|n| *n == case.regions[r].name)
                };
                pos(x.source) > pos(x.receiver)
            }
        }
    }

    /// ω of this sweep for the lagged exchanges ([`crate::acceleration`]); `None` without
    /// acceleration.
    fn sweep_omega(&mut self, windows: bool) -> Result<Option<f64>> {
        let case = self.case;
        if case.schedule.acceleration != Acceleration::Aitken {
            return Ok(None);
        }
        let mut r = Vec::new();
        for e in (0..self.plan.exchanges.len()).filter(|&e| self.lagged(e)) {
            let Some(old) = self.bc[e].clone() else {
                continue;
            };
            for (o, n) in old.iter().zip(self.sampled(e, windows)?) {
                r.push(n[0] - o[0]);
                r.push(n[1] - o[1]);
            }
        }
        let u = case.velocity_scale.abs().max(f64::MIN_POSITIVE);
        let active = !r.is_empty()
            && (self.last_noise == 0.0
                || crate::acceleration::rms(&r) / u
                    > crate::acceleration::NOISE_MARGIN * self.last_noise);
        Ok(Some(self.accel.omega(&r, case.schedule.relaxation, active)))
    }

    fn send_boundaries(&mut self, r: usize, iteration: u64, windows: bool) -> Result<()> {
        let case = self.case;
        let ex: Vec<usize> = (0..self.plan.exchanges.len())
            .filter(|&e| self.plan.exchanges[e].receiver == r)
            .collect();
        for &e in &ex {
            let sampled = self.sampled(e, windows)?;
            let omega = match self.omega_now {
                Some(w) if self.lagged(e) => w,
                _ => case.schedule.relaxation,
            };
            let new: Vec<[f64; 2]> = match &self.bc[e] {
                None => sampled,
                Some(old) => old
                    .iter()
                    .zip(&sampled)
                    .map(|(o, s)| {
                        [
                            (1.0 - omega) * o[0] + omega * s[0],
                            (1.0 - omega) * o[1] + omega * s[1],
                        ]
                    })
                    .collect(),
            };
            self.bc[e] = Some(new);
        }
        if case.schedule.mass_flux_correction && !ex.is_empty() {
            crate::flux::correct(self.plan, &ex, &mut self.bc, &case.regions[r]);
        }
        let map = self.plan.regions[r].map;
        for &e in &ex {
            let x = &self.plan.exchanges[e];
            let vals = self.bc[e].as_ref().expect("set above");
            let recs: Vec<PointValue> = x
                .points
                .iter()
                .zip(vals)
                .map(|(p, v)| PointValue {
                    x: p[0] * map.length,
                    y: p[1] * map.length,
                    u: v[0] * map.velocity,
                    v: v[1] * map.velocity,
                })
                .collect();
            self.links[r].send_bc(
                BcKind::Values,
                x.side as u32,
                iteration,
                (map.length, map.velocity),
                &recs,
            )?;
        }
        Ok(())
    }

    /// Read every waiting status message of region `r`, recording what it reports and removing
    /// it from `pending` when it is the awaited `kind`.
    fn drain_status(
        &mut self,
        r: usize,
        kind: StatusKind,
        pending: &mut Vec<(usize, u64)>,
    ) -> Result<()> {
        while let Some(st) = self.links[r].next_status()? {
            self.last_heard[r] = Instant::now();
            let answers = matches!(
                StatusKind::from_u32(st.kind),
                Some(StatusKind::Done | StatusKind::Heartbeat | StatusKind::Finished)
            );
            let (seq, _) = self.links[r].last_command();
            if answers && st.seq != seq {
                return Err(CouplerError::Proto(proto::ProtoError::Protocol(format!(
                    "region `{}` sent a {:?} status with field `seq` = {}, expected {seq} (the last command); not applied",
                    self.case.regions[r].name,
                    StatusKind::from_u32(st.kind).expect("matched above"),
                    st.seq
                ))));
            }
            match StatusKind::from_u32(st.kind) {
                Some(StatusKind::Error) => {
                    return Err(CouplerError::SolverFailed {
                        region: self.case.regions[r].name.clone(),
                        reason: st.text(),
                    })
                }
                Some(StatusKind::Heartbeat) => {}
                Some(k) => {
                    let rep = &mut self.regions[r];
                    if k == StatusKind::Ready {
                        rep.describe = st.text();
                        let expected = &self.case.regions[r].solver;
                        let announced = SolverKind::from_u32(st.solver);
                        rep.solver = announced.map_or("not stated", |k| k.as_str()).into();
                        if expected.known().is_some_and(|k| announced != Some(k)) {
                            return Err(CouplerError::WrongSolver {
                                region: self.case.regions[r].name.clone(),
                                binary: rep.binary.clone(),
                                announced: rep.solver.clone(),
                                describe: rep.describe.clone(),
                                expected: expected.as_str().into(),
                            });
                        }
                    }
                    rep.steps = st.steps.max(rep.steps);
                    rep.particles = st.particles;
                    rep.compute_s = st.compute_s.max(rep.compute_s);
                    rep.flux_correction = st.flux_correction;
                    if k == StatusKind::Done {
                        // before the region's samples reach another region
                        let iteration = self.links[r].last_command().1;
                        self.health.record(r, &st.health, iteration)?;
                    }
                    if k == kind {
                        pending.retain(|&(pr, ps)| !(pr == r && (ps == 0 || ps == st.seq)));
                    }
                }
                None => {
                    return Err(CouplerError::Proto(proto::ProtoError::Protocol(format!(
                        "region `{}` sent a status with unknown field `kind` = {}; not applied",
                        self.case.regions[r].name, st.kind
                    ))))
                }
            }
        }
        Ok(())
    }

    /// Wait until every region in `who` reports `kind` for its `seqs` entry (0 = any), while
    /// storing samples, watching exits, deadlines and Ctrl-C.
    fn wait_for(
        &mut self,
        who: &[usize],
        kind: StatusKind,
        seqs: &[u64],
        deadline: Duration,
    ) -> Result<()> {
        let mut pending: Vec<(usize, u64)> =
            who.iter().cloned().zip(seqs.iter().cloned()).collect();
        for &(r, _) in &pending {
            self.last_heard[r] = Instant::now();
        }
        let deadline_key = match kind {
            StatusKind::Ready => "schedule.startup_timeout_s",
            _ => "schedule.timeout_s",
        };
        loop {
            // first: a Ctrl-C in a terminal also reaches the solvers, whose exits are no failure
            if self
                .interrupted
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed))
            {
                return Err(CouplerError::Interrupted);
            }
            for r in 0..self.links.len() {
                self.drain_status(r, kind, &mut pending)?;
                while let Some(m) = self.links[r].next_samples()? {
                    self.check_samples(r, &m)?;
                    let set = m.header.set as usize;
                    self.latest[r][set] = Some(m);
                }
            }
            if pending.is_empty() {
                return Ok(());
            }
            if let Some((i, why)) = self.fleet.exited() {
                // a solver publishes `Finished` and exits: its last message may have arrived
                // after the reads above, so read again before calling the exit a failure
                self.drain_status(i, kind, &mut pending)?;
                let finished =
                    kind == StatusKind::Finished && !pending.iter().any(|&(pr, _)| pr == i);
                if !finished {
                    return Err(CouplerError::SolverFailed {
                        region: self.case.regions[i].name.clone(),
                        reason: why,
                    });
                }
                continue;
            }
            for &(r, _) in &pending {
                let quiet = self.last_heard[r].elapsed();
                if quiet > deadline {
                    return Err(CouplerError::SolverFailed {
                        region: self.case.regions[r].name.clone(),
                        reason: format!(
                            "no message for {:.1} s while waiting for {:?} (hung or stopped?); deadline {deadline_key} = {} (on a loaded or niced machine raise it, e.g. --set {deadline_key}=60){}",
                            quiet.as_secs_f64(),
                            kind,
                            deadline.as_secs_f64(),
                            self.fleet.log_tail(r)
                        ),
                    });
                }
            }
            self.wake.wait(Duration::from_millis(100))?;
        }
    }

    /// A samples message of region `r` before it is used: it answers the last command sent
    /// (`seq`, `iteration`), names a probe set of the region (`set`), holds as many records as
    /// its header says and the set has points (`len`), and finite values. Anything else is a
    /// protocol error that names the region and the field; the message is not applied.
    fn check_samples(&self, r: usize, m: &SampleMessage) -> Result<()> {
        let h = &m.header;
        let (seq, iteration) = self.links[r].last_command();
        let sets = &self.plan.regions[r].probe_sets;
        let bad = |field: &str, got: String, want: String| {
            CouplerError::Proto(proto::ProtoError::Protocol(format!(
                "region `{}` sent samples with field `{field}` = {got}, expected {want}; not applied",
                self.case.regions[r].name
            )))
        };
        if h.seq != seq {
            return Err(bad(
                "seq",
                h.seq.to_string(),
                format!("{seq} (the last command)"),
            ));
        }
        if h.iteration != iteration {
            return Err(bad(
                "iteration",
                h.iteration.to_string(),
                format!("{iteration} (the last command's)"),
            ));
        }
        let Some(points) = sets.get(h.set as usize) else {
            return Err(bad(
                "set",
                h.set.to_string(),
                format!("a probe set below {}", sets.len()),
            ));
        };
        if h.len as usize != m.records.len() {
            return Err(bad(
                "len",
                h.len.to_string(),
                format!("{} (the records it carries)", m.records.len()),
            ));
        }
        if m.records.len() != points.len() {
            return Err(bad(
                "len",
                m.records.len().to_string(),
                format!("{} (the points of probe set {})", points.len(), h.set),
            ));
        }
        for (k, s) in m.records.iter().enumerate() {
            let fields = [
                ("u", s.u),
                ("v", s.v),
                ("var_u", s.var_u),
                ("var_v", s.var_v),
                ("density", s.density),
                ("count", s.count),
            ];
            // velocities finite; variances, density and count finite and not negative
            if let Some((name, x)) = fields
                .iter()
                .enumerate()
                .find(|(i, (_, x))| !x.is_finite() || (*i >= 2 && *x < 0.0))
                .map(|(_, f)| *f)
            {
                return Err(bad(
                    name,
                    format!(
                        "{x} at point {k} ({}, {}) of probe set {} in iteration {iteration}",
                        s.x, s.y, h.set
                    ),
                    if name == "u" || name == "v" {
                        "a finite velocity".into()
                    } else {
                        "a finite value >= 0".into()
                    },
                ));
            }
        }
        Ok(())
    }

    /// The value a region reports at point `idx` of probe set `set`, in case units.
    fn point_value(&self, r: usize, set: u32, idx: usize, what: &str) -> Result<Sampled> {
        let map = self.plan.regions[r].map;
        let missing = |reason: &str| CouplerError::Reference {
            cut: what.to_string(),
            reason: format!("region `{}` {reason}", self.case.regions[r].name),
        };
        let msg = self.latest[r][set as usize]
            .as_ref()
            .ok_or_else(|| missing("sent no samples for it"))?;
        let s = msg
            .records
            .get(idx)
            .ok_or_else(|| missing("sent too few samples"))?;
        // a continuum region that followed window boundary values: its mean over the
        // averaging phase (None otherwise)
        let (u, v) = match self.series.continuum_mean(r, set as usize, idx) {
            Some([u, v]) => (u, v),
            None => (s.u, s.v),
        };
        Ok(Sampled {
            u: u / map.velocity,
            v: v / map.velocity,
            se: crate::statistics::standard_error(
                s,
                crate::statistics::correlation_factor(self.case, r),
            )
            .map(|e| e[0].max(e[1]) / map.velocity),
            density: (s.count > 0.0).then(|| s.density * map.length.powi(3)),
            averaged: crate::statistics::averaged_error(&self.series.point(r, set as usize, idx))
                .map(|a| crate::statistics::AveragedError {
                    density: a.density.map(|d| d * map.length.powi(3)),
                    window: a.window.map(|w| w / map.velocity),
                    batch: a.batch.map(|b| b / map.velocity),
                    ..a
                }),
        })
    }

    fn collect_cuts(&self) -> Result<Vec<CutResult>> {
        let mut out = Vec::new();
        for cp in &self.plan.cuts {
            let cut = &self.case.cuts[cp.cut];
            let mut res = CutResult::new(cut, &cp.stations);
            for (k, &(r, set, idx)) in cp.owner.iter().enumerate() {
                let p = self.point_value(r, set, idx, &cut.name)?;
                res.u[k] = p.u;
                res.v[k] = p.v;
                res.se[k] = p.se;
                res.density[k] = p.density;
                res.averaged[k] = p.averaged;
                res.region[k] = r;
            }
            if let Some(st) = &cp.stencil {
                let mut nb = Vec::with_capacity(st.owner.len());
                for o in &st.owner {
                    nb.push(match *o {
                        Some((r, set, idx)) => {
                            let p = self.point_value(r, set, idx, &cut.name)?;
                            Some([p.u, p.v])
                        }
                        None => None,
                    });
                }
                res.divergence = Some(output::divergence(&nb, st.h));
            }
            res.compute_errors(self.case.velocity_scale);
            out.push(res);
        }
        Ok(out)
    }

    fn collect_maps(&self) -> Result<Vec<MapResult>> {
        let mut out = Vec::new();
        for mp in &self.plan.maps {
            let m = &self.case.maps[mp.map];
            let mut res = MapResult::new(m, &mp.points);
            for (k, o) in mp.owner.iter().enumerate() {
                if let Some((r, set, idx)) = *o {
                    let p = self.point_value(r, set, idx, &m.name)?;
                    res.u[k] = Some(p.u);
                    res.v[k] = Some(p.v);
                    res.density[k] = p.density;
                    res.region[k] = Some(r);
                }
            }
            out.push(res);
        }
        Ok(out)
    }
}

/// One sampled point in case units (see [`Session::point_value`]).
struct Sampled {
    u: f64,
    v: f64,
    se: Option<f64>,
    density: Option<f64>,
    averaged: Option<crate::statistics::AveragedError>,
}

/// Progress of a phase as plain text lines on stderr, at most one per [`ProgressLines::EVERY`].
struct ProgressLines {
    name: String,
    start: Instant,
    last: Instant,
}

impl ProgressLines {
    const EVERY: Duration = Duration::from_secs(60);
    fn new(name: &str) -> Self {
        let now = Instant::now();
        ProgressLines {
            name: name.to_string(),
            start: now,
            last: now,
        }
    }
    fn tick(&mut self, k: u64, max: u64, residual: f64, noise: f64) {
        if self.last.elapsed() < Self::EVERY {
            return;
        }
        self.last = Instant::now();
        let t = self.start.elapsed().as_secs_f64();
        eprintln!(
            "phase {}: {k}/{max} iterations, residual {residual:.2e} (noise {noise:.1e}), {:.0} s elapsed, {:.1} s per iteration",
            self.name,
            t,
            t / k.max(1) as f64
        );
    }
}

fn progress_bar(show: bool, len: u64, name: &str) -> Option<ProgressBar> {
    if !show || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} it  {msg}  ({elapsed} elapsed, ~{eta} left at most)")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_prefix(name.to_string());
    Some(b)
}
