//! Transport stage of a run: the coupler's channel ends of every region, waiting on the wake
//! event, draining and validating every incoming message before it is stored, naming the
//! sender of anything wrong (docs/protocol.md).

use crate::error::{CouplerError, Result};
use crate::health::Monitor;
use crate::launch::Fleet;
use crate::output::RegionReport;
use crate::plan::Plan;
use proto::case::{Case, SolverKind};
use proto::channel::{create_node, CouplerWake, RegionLink, SampleMessage};
use proto::payload::{BcKind, CommandKind, PointValue, StatusKind};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the status messages report besides answers: per-region cost and model, and health.
pub(crate) struct Heard<'h> {
    /// Per region, in case order.
    pub regions: &'h mut [RegionReport],
    /// The `[health]` monitor, fed every `Done`.
    pub health: &'h mut Monitor,
}

/// The coupler's end of every region's channels and the solver processes.
pub(crate) struct Transport<'a> {
    case: &'a Case,
    plan: &'a Plan,
    /// Per region, in case order.
    pub links: Vec<RegionLink>,
    wake: CouplerWake,
    /// The solver processes.
    pub fleet: Fleet,
    /// Latest validated samples per region and probe set.
    pub latest: Vec<Vec<Option<SampleMessage>>>,
    /// When each region was last heard from.
    pub last_heard: Vec<Instant>,
    interrupted: Option<Arc<AtomicBool>>,
}

impl<'a> Transport<'a> {
    /// Open the coupler's channel ends of every region of run `run_id`, then spawn the solvers.
    pub(crate) fn open(
        case: &'a Case,
        plan: &'a Plan,
        run_id: &str,
        out: &Path,
        interrupted: Option<Arc<AtomicBool>>,
    ) -> Result<Self> {
        let node = create_node(run_id, "td-coupler")?;
        let wake = CouplerWake::open(&node, run_id, case.regions.len())?;
        let max_bc = plan
            .regions
            .iter()
            .flat_map(|p| p.probe_sets.iter().map(Vec::len))
            .chain(plan.exchanges.iter().map(|e| e.points.len()))
            .max()
            .unwrap_or(1);
        let mut links = Vec::new();
        for (i, r) in case.regions.iter().enumerate() {
            links.push(RegionLink::open(&node, run_id, &r.name, i as u32, max_bc)?);
        }
        let fleet = Fleet::spawn(case, plan, run_id, out)?;
        Ok(Transport {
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
            last_heard: vec![Instant::now(); case.regions.len()],
            interrupted,
        })
    }

    /// Send `kind` to region `r`; returns its sequence number.
    pub(crate) fn command(
        &mut self,
        r: usize,
        kind: CommandKind,
        flags: u32,
        iteration: u64,
        steps: u64,
        tau: f64,
    ) -> Result<u64> {
        Ok(self.links[r].command(kind, flags, iteration, steps, tau)?)
    }

    /// Send region `r` one boundary message (`kind`, `index`: side or probe set) in its units
    /// (`map`: length and velocity factors).
    pub(crate) fn send_bc(
        &mut self,
        r: usize,
        kind: BcKind,
        index: u32,
        iteration: u64,
        map: (f64, f64),
        recs: &[PointValue],
    ) -> Result<()> {
        Ok(self.links[r].send_bc(kind, index, iteration, map, recs)?)
    }

    /// Read every waiting status message of region `r`, recording what it reports and removing
    /// it from `pending` when it is the awaited `kind`.
    fn drain_status(
        &mut self,
        heard: &mut Heard<'_>,
        r: usize,
        kind: StatusKind,
        pending: &mut Vec<(usize, u64)>,
    ) -> Result<()> {
        while let Some(st) = self.links[r].next_status()? {
            self.last_heard[r] = Instant::now();
            let got = StatusKind::try_from(st.kind).map_err(|_| {
                CouplerError::Proto(proto::ProtoError::Protocol(format!(
                    "region `{}` sent a status with unknown field `kind` = {}; not applied",
                    self.case.regions[r].name, st.kind
                )))
            })?;
            let answers = matches!(
                got,
                StatusKind::Done | StatusKind::Heartbeat | StatusKind::Finished
            );
            let (seq, _) = self.links[r].last_command();
            if answers && st.seq != seq {
                return Err(CouplerError::Proto(proto::ProtoError::Protocol(format!(
                    "region `{}` sent a {:?} status with field `seq` = {}, expected {seq} (the last command); not applied",
                    self.case.regions[r].name,
                    got,
                    st.seq
                ))));
            }
            match got {
                StatusKind::Error => {
                    return Err(CouplerError::SolverFailed {
                        region: self.case.regions[r].name.clone(),
                        reason: st.text(),
                    })
                }
                StatusKind::Heartbeat => {}
                k => {
                    let rep = &mut heard.regions[r];
                    if k == StatusKind::Ready {
                        rep.describe = st.text();
                        let expected = &self.case.regions[r].solver;
                        let announced = SolverKind::from_u32(st.solver);
                        rep.solver = announced.map_or("not stated", |k| k.as_str()).into();
                        // a third-party solver's model is its own: only a known name is checked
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
                        heard.health.record(r, &st.health, iteration)?;
                    }
                    if k == kind {
                        pending.retain(|&(pr, ps)| !(pr == r && (ps == 0 || ps == st.seq)));
                    }
                }
            }
        }
        Ok(())
    }

    /// Wait until every region in `who` reports `kind` for its `seqs` entry (0 = any), while
    /// storing samples, watching exits, deadlines and Ctrl-C.
    pub(crate) fn wait_for(
        &mut self,
        heard: &mut Heard<'_>,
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
                self.drain_status(heard, r, kind, &mut pending)?;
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
                self.drain_status(heard, i, kind, &mut pending)?;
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
}
