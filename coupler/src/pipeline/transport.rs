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

/// The coupler's end of every solver process's channels, and the processes. A region with
/// `replicas` = K runs as K processes: every command and boundary message goes to all of them,
/// and their samples are merged into the region's ([`merge_replicas`]).
pub(crate) struct Transport<'a> {
    case: &'a Case,
    plan: &'a Plan,
    /// Per process, in case order, a region's replicas together.
    pub links: Vec<RegionLink>,
    /// Region of each process.
    region_of: Vec<usize>,
    /// Processes of each region.
    procs: Vec<Vec<usize>>,
    wake: CouplerWake,
    /// The solver processes.
    pub fleet: Fleet,
    /// Latest validated samples per region and probe set (a replicated region's: the merge of
    /// its replicas' samples of the same command).
    pub latest: Vec<Vec<Option<SampleMessage>>>,
    /// Latest samples per process and probe set (replicated regions only).
    replica_latest: Vec<Vec<Option<SampleMessage>>>,
    /// Particles reported by each process.
    particles: Vec<u64>,
    /// When each process was last heard from.
    last_heard: Vec<Instant>,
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
        let wake = CouplerWake::open(&node, run_id, case.process_count())?;
        let max_bc = plan
            .regions
            .iter()
            .flat_map(|p| p.probe_sets.iter().map(Vec::len))
            .chain(plan.exchanges.iter().map(|e| e.points.len()))
            .max()
            .unwrap_or(1);
        let mut links = Vec::new();
        let mut region_of = Vec::new();
        let mut procs = Vec::new();
        for (i, r) in case.regions.iter().enumerate() {
            let mut mine = Vec::new();
            for k in 0..r.replicas.max(1) {
                let name = r.instance_name(k);
                mine.push(links.len());
                region_of.push(i);
                links.push(RegionLink::open(&node, run_id, &name, i as u32, max_bc)?);
            }
            procs.push(mine);
        }
        let fleet = Fleet::spawn(case, plan, run_id, out)?;
        let n = links.len();
        let replica_latest = (0..n)
            .map(|p| vec![None; plan.regions[region_of[p]].probe_sets.len()])
            .collect();
        Ok(Transport {
            case,
            plan,
            links,
            region_of,
            replica_latest,
            procs,
            wake,
            fleet,
            latest: plan
                .regions
                .iter()
                .map(|p| vec![None; p.probe_sets.len()])
                .collect(),
            particles: vec![0; n],
            last_heard: vec![Instant::now(); n],
            interrupted,
        })
    }

    /// Send `kind` to region `r` (every replica of it); returns its sequence number.
    pub(crate) fn command(
        &mut self,
        r: usize,
        kind: CommandKind,
        flags: u32,
        iteration: u64,
        steps: u64,
        tau: f64,
    ) -> Result<u64> {
        let mut seq = 0;
        for &p in &self.procs[r] {
            seq = self.links[p].command(kind, flags, iteration, steps, tau)?;
        }
        Ok(seq)
    }

    /// Send `kind` to every region; returns the sequence numbers in region order.
    pub(crate) fn command_all(&mut self, kind: CommandKind, iteration: u64) -> Result<Vec<u64>> {
        (0..self.procs.len())
            .map(|r| self.command(r, kind, 0, iteration, 0, 0.0))
            .collect()
    }

    /// The last sequence number of every process (a checkpoint's).
    pub(crate) fn process_seqs(&self) -> Vec<u64> {
        self.links.iter().map(|l| l.seq()).collect()
    }

    /// Continue every process's sequence numbers after `seqs` (a resumed run); false when
    /// `seqs` is not one per process.
    pub(crate) fn continue_after(&mut self, seqs: &[u64]) -> bool {
        if seqs.len() != self.links.len() {
            return false;
        }
        for (l, s) in self.links.iter_mut().zip(seqs) {
            l.continue_after(*s);
        }
        true
    }

    /// Processes of the run.
    pub(crate) fn process_count(&self) -> usize {
        self.links.len()
    }

    /// Restart region `r`'s silence clock (a command with long work follows).
    pub(crate) fn heard_now(&mut self, r: usize) {
        for &p in &self.procs[r] {
            self.last_heard[p] = Instant::now();
        }
    }

    /// Name of process `p` in messages: the region's, or `NAME.rK` for its replica K.
    fn who(&self, p: usize) -> &str {
        self.fleet.name(p)
    }

    /// Send region `r` (every replica) one boundary message (`kind`, `index`: side or probe set) in its units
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
        for &p in &self.procs[r] {
            self.links[p].send_bc(kind, index, iteration, map, recs)?;
        }
        Ok(())
    }

    /// Read every waiting status message of process `p`, recording what it reports and removing
    /// it from `pending` (process, seq) when it is the awaited `kind`.
    fn drain_status(
        &mut self,
        heard: &mut Heard<'_>,
        p: usize,
        kind: StatusKind,
        pending: &mut Vec<(usize, u64)>,
    ) -> Result<()> {
        let r = self.region_of[p];
        while let Some(st) = self.links[p].next_status()? {
            self.last_heard[p] = Instant::now();
            let got = StatusKind::try_from(st.kind).map_err(|_| {
                CouplerError::Proto(proto::ProtoError::Protocol(format!(
                    "region `{}` sent a status with unknown field `kind` = {}; not applied",
                    self.who(p),
                    st.kind
                )))
            })?;
            let answers = matches!(
                got,
                StatusKind::Done | StatusKind::Heartbeat | StatusKind::Finished
            );
            let (seq, _) = self.links[p].last_command();
            if answers && st.seq != seq {
                return Err(CouplerError::Proto(proto::ProtoError::Protocol(format!(
                    "region `{}` sent a {:?} status with field `seq` = {}, expected {seq} (the last command); not applied",
                    self.who(p),
                    got,
                    st.seq
                ))));
            }
            match got {
                StatusKind::Error => {
                    return Err(CouplerError::SolverFailed {
                        region: self.who(p).to_string(),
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
                                region: self.who(p).to_string(),
                                binary: rep.binary.clone(),
                                announced: rep.solver.clone(),
                                describe: rep.describe.clone(),
                                expected: expected.as_str().into(),
                            });
                        }
                    }
                    rep.steps = st.steps.max(rep.steps);
                    self.particles[p] = st.particles;
                    rep.particles = self.procs[r].iter().map(|&q| self.particles[q]).sum();
                    rep.compute_s = st.compute_s.max(rep.compute_s);
                    rep.flux_correction = st.flux_correction;
                    if k == StatusKind::Done {
                        // before the region's samples reach another region
                        let iteration = self.links[p].last_command().1;
                        heard.health.record(r, &st.health, iteration)?;
                    }
                    if k == kind {
                        pending.retain(|&(pp, ps)| !(pp == p && (ps == 0 || ps == st.seq)));
                    }
                }
            }
        }
        Ok(())
    }

    /// Wait until every region in `who` (all its replicas) reports `kind` for its `seqs` entry
    /// (0 = any), while storing samples, watching exits, deadlines and Ctrl-C.
    pub(crate) fn wait_for(
        &mut self,
        heard: &mut Heard<'_>,
        who: &[usize],
        kind: StatusKind,
        seqs: &[u64],
        deadline: Duration,
    ) -> Result<()> {
        let mut pending: Vec<(usize, u64)> = who
            .iter()
            .zip(seqs.iter())
            .flat_map(|(&r, &s)| self.procs[r].iter().map(move |&p| (p, s)))
            .collect();
        for &(p, _) in &pending {
            self.last_heard[p] = Instant::now();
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
            for p in 0..self.links.len() {
                self.drain_status(heard, p, kind, &mut pending)?;
                while let Some(m) = self.links[p].next_samples()? {
                    self.check_samples(p, &m)?;
                    self.store_samples(p, m);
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
                    kind == StatusKind::Finished && !pending.iter().any(|&(pp, _)| pp == i);
                if !finished {
                    return Err(CouplerError::SolverFailed {
                        region: self.who(i).to_string(),
                        reason: why,
                    });
                }
                continue;
            }
            for &(p, _) in &pending {
                let quiet = self.last_heard[p].elapsed();
                if quiet > deadline {
                    return Err(CouplerError::SolverFailed {
                        region: self.who(p).to_string(),
                        reason: format!(
                            "no message for {:.1} s while waiting for {:?} (hung or stopped?); deadline {deadline_key} = {} (on a loaded or niced machine raise it, e.g. --set {deadline_key}=60){}",
                            quiet.as_secs_f64(),
                            kind,
                            deadline.as_secs_f64(),
                            self.fleet.log_tail(p)
                        ),
                    });
                }
            }
            self.wake.wait(Duration::from_millis(100))?;
        }
    }

    /// Keep a validated samples message of process `p`: the region's own, or, for a replica,
    /// its copy, and the region's merge once every replica has answered the same command.
    fn store_samples(&mut self, p: usize, m: SampleMessage) {
        let r = self.region_of[p];
        let set = m.header.set as usize;
        if self.procs[r].len() == 1 {
            self.latest[r][set] = Some(m);
            return;
        }
        self.replica_latest[p][set] = Some(m);
        let copies: Option<Vec<&SampleMessage>> = self.procs[r]
            .iter()
            .map(|&q| self.replica_latest[q][set].as_ref())
            .collect();
        let Some(copies) = copies else {
            return;
        };
        let h = copies[0].header;
        if copies
            .iter()
            .all(|c| c.header.seq == h.seq && c.header.iteration == h.iteration)
        {
            self.latest[r][set] = Some(merge_replicas(&copies));
        }
    }

    /// A samples message of process `p` before it is used: it answers the last command sent
    /// (`seq`, `iteration`), names a probe set of the region (`set`), holds as many records as
    /// its header says and the set has points (`len`), and finite values. Anything else is a
    /// protocol error that names the region and the field; the message is not applied.
    fn check_samples(&self, p: usize, m: &SampleMessage) -> Result<()> {
        let h = &m.header;
        let (seq, iteration) = self.links[p].last_command();
        let sets = &self.plan.regions[self.region_of[p]].probe_sets;
        let bad = |field: &str, got: String, want: String| {
            CouplerError::Proto(proto::ProtoError::Protocol(format!(
                "region `{}` sent samples with field `{field}` = {got}, expected {want}; not applied",
                self.who(p)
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

/// One region's samples from its K replicas' samples of the same probe set and command: at
/// each point the count-weighted mean velocity ū = Σ n_k u_k / Σ n_k, the pooled single-particle
/// variance Σ n_k (σ_k² + (u_k − ū)²) / Σ n_k, the total count Σ n_k and the mean density, as
/// if one region had held every replica's particles. Continuum records (count 0) are averaged.
pub(crate) fn merge_replicas(copies: &[&SampleMessage]) -> SampleMessage {
    let first = copies[0];
    let records = (0..first.records.len())
        .map(|i| {
            let at = |k: usize| &copies[k].records[i];
            let n: f64 = (0..copies.len()).map(|k| at(k).count).sum();
            let w = |k: usize| {
                if n > 0.0 {
                    at(k).count / n
                } else {
                    1.0 / copies.len() as f64
                }
            };
            let mean = |f: fn(&proto::payload::SampleRecord) -> f64| {
                (0..copies.len()).map(|k| w(k) * f(at(k))).sum::<f64>()
            };
            let (u, v) = (mean(|s| s.u), mean(|s| s.v));
            let pooled = |var: fn(&proto::payload::SampleRecord) -> f64,
                          x: fn(&proto::payload::SampleRecord) -> f64,
                          m: f64| {
                (0..copies.len())
                    .map(|k| w(k) * (var(at(k)) + (x(at(k)) - m).powi(2)))
                    .sum::<f64>()
            };
            proto::payload::SampleRecord {
                x: at(0).x,
                y: at(0).y,
                u,
                v,
                var_u: pooled(|s| s.var_u, |s| s.u, u),
                var_v: pooled(|s| s.var_v, |s| s.v, v),
                count: n,
                density: (0..copies.len()).map(|k| at(k).density).sum::<f64>()
                    / copies.len() as f64,
            }
        })
        .collect();
    SampleMessage {
        header: first.header,
        records,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proto::payload::{SampleHeader, SampleRecord};

    fn msg(u: f64, var_u: f64, count: f64, density: f64) -> SampleMessage {
        SampleMessage {
            header: SampleHeader::default(),
            records: vec![SampleRecord {
                x: 1.0,
                y: 2.0,
                u,
                v: -u,
                var_u,
                var_v: var_u,
                count,
                density,
            }],
        }
    }

    /// The merge of two replicas is the sample of the union of their particles: with n = 100
    /// samples of mean 1 and variance 0.5 and n = 300 of mean 2 and variance 1, the union has
    /// mean (100 + 600)/400 = 1.75 and variance (100 (0.5 + 0.75²) + 300 (1 + 0.25²))/400
    /// = 1.0, from 400 samples; so its standard error √(σ²/n) is that of 400 samples.
    #[test]
    fn merged_replicas_are_the_union_of_their_samples() {
        let (a, b) = (msg(1.0, 0.5, 100.0, 3.0), msg(2.0, 1.0, 300.0, 2.8));
        let m = merge_replicas(&[&a, &b]);
        let s = &m.records[0];
        assert!((s.u - 1.75).abs() < 1e-12 && (s.v + 1.75).abs() < 1e-12);
        let var = (100.0 * (0.5 + 0.75f64.powi(2)) + 300.0 * (1.0 + 0.25f64.powi(2))) / 400.0;
        assert!((s.var_u - var).abs() < 1e-12, "{} vs {var}", s.var_u);
        assert_eq!((s.count, s.x, s.y), (400.0, 1.0, 2.0));
        assert!((s.density - 2.9).abs() < 1e-12);
    }

    /// Continuum-like records (count 0) are averaged with equal weights.
    #[test]
    fn records_without_counts_are_averaged() {
        let (a, b) = (msg(1.0, 0.0, 0.0, 0.0), msg(3.0, 0.0, 0.0, 0.0));
        let s = merge_replicas(&[&a, &b]).records[0];
        assert_eq!((s.u, s.count), (2.0, 0.0));
        assert!((s.var_u - 1.0).abs() < 1e-12);
    }
}
