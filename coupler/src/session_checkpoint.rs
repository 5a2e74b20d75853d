//! Checkpoint and resume of a [`Session`]: at an exchange boundary every solver writes its state
//! (`Checkpoint` command), then the coupler writes its own (where the phase loop stands, its
//! steadiness judgement, the run's totals, the latest samples, boundary values, statistics
//! histories, interface state and the command sequence numbers) and, last, the manifest that
//! commits the checkpoint. A resume restores both sides and continues the phase loop where it
//! stood, so the run goes on bit for bit as if it had not stopped.

use super::Session;
use crate::checkpoint::{self, BinaryRecord, Every, Manifest};
use crate::error::{CouplerError, Result};
use crate::interface::Interfaces;
use crate::output::{PhaseReport, RunStatus};
use crate::plan::Plan;
use crate::steady::Steadiness;
use crate::tracker::Tracker;
use crate::window_series::WindowSeries;
use proto::case::Case;
use proto::channel::SampleMessage;
use proto::checkpoint::FORMAT_VERSION;
use proto::payload::{CommandKind, StatusKind};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Where the phase loop stands.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Position {
    /// Phase in progress.
    pub phase: usize,
    /// Iterations done in it.
    pub done: u64,
    /// Its loop has ended (`Some(true)`: the end condition was met).
    pub ended: Option<bool>,
}

/// The run's totals so far.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Progress {
    pub iteration: u64,
    pub exchange_s: f64,
    pub coupled_s: f64,
    pub status: RunStatus,
    pub residual_log: Vec<(u64, usize, f64, f64)>,
    pub phases: Vec<PhaseReport>,
}

impl Progress {
    pub fn new() -> Self {
        Progress {
            iteration: 0,
            exchange_s: 0.0,
            coupled_s: 0.0,
            status: RunStatus::Converged,
            residual_log: Vec::new(),
            phases: Vec::new(),
        }
    }
}

/// A restored phase-loop position with the steadiness judgement of its phase.
pub(super) struct Resumed {
    pub position: Position,
    pub steady: Steadiness,
}

type PerSet<T> = Vec<Vec<Option<T>>>;

#[derive(Serialize)]
struct StateRef<'a> {
    format: u32,
    position: &'a Position,
    steady: &'a Steadiness,
    progress: &'a Progress,
    latest: &'a PerSet<SampleMessage>,
    bc: &'a Vec<Option<Vec<[f64; 2]>>>,
    previous: &'a PerSet<Vec<[f64; 2]>>,
    stats: &'a Tracker,
    series: &'a WindowSeries,
    interfaces: &'a Interfaces,
    accel: &'a crate::acceleration::Aitken,
    iqn: &'a crate::iqn_ils::IqnIls,
    seqs: Vec<u64>,
}

/// The owned twin of [`StateRef`] (same fields in the same order).
#[derive(Deserialize)]
struct State {
    format: u32,
    position: Position,
    steady: Steadiness,
    progress: Progress,
    latest: PerSet<SampleMessage>,
    bc: Vec<Option<Vec<[f64; 2]>>>,
    previous: PerSet<Vec<[f64; 2]>>,
    stats: Tracker,
    series: WindowSeries,
    interfaces: Interfaces,
    accel: crate::acceleration::Aitken,
    iqn: crate::iqn_ils::IqnIls,
    seqs: Vec<u64>,
}

/// When to write checkpoints, and what every manifest of the run records.
pub(super) struct Checkpointer {
    every: Option<Every>,
    out: PathBuf,
    template: Option<Manifest>,
    last: Instant,
    last_iteration: Option<u64>,
    /// Checkpoints written by this process, their wall time and the size of the last one.
    written: u64,
    seconds: f64,
    bytes: u64,
}

fn failed(path: &Path, e: impl std::fmt::Display) -> CouplerError {
    CouplerError::Checkpoint {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

impl Checkpointer {
    /// For a run into `out`; without `--checkpoint-every` (and not resumed) it writes nothing.
    pub fn new(case: &Case, plan: &Plan, out: &Path, opts: &super::RunOptions) -> Result<Self> {
        let every = opts.checkpoint.or(opts.resume.as_ref().map(|m| m.every));
        let mut c = Checkpointer {
            every,
            out: out.to_path_buf(),
            template: None,
            last: Instant::now(),
            last_iteration: opts.resume.as_ref().map(|m| m.iteration),
            written: 0,
            seconds: 0.0,
            bytes: 0,
        };
        let Some(every) = every else {
            return Ok(c);
        };
        let case_path = case
            .source_path
            .canonicalize()
            .map_err(|e| failed(&case.source_path, e))?;
        let text = std::fs::read(&case_path).map_err(|e| failed(&case_path, e))?;
        proto::checkpoint::write_plain_atomic(
            &proto::checkpoint::dir(out).join(checkpoint::CASE_COPY),
            &text,
        )?;
        let binaries = case
            .regions
            .iter()
            .zip(&plan.regions)
            .map(|(r, p)| {
                Ok(BinaryRecord {
                    region: r.name.clone(),
                    path: p.binary.clone(),
                    hash: checkpoint::file_hash(&p.binary)?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        c.template = Some(Manifest {
            format: FORMAT_VERSION,
            build: checkpoint::build_id()?,
            binaries,
            case_path,
            case_hash: format!("{:016x}", proto::checkpoint::content_hash(&text)),
            overrides: case.overrides.clone(),
            every,
            iteration: 0,
            phase_index: 0,
            phase: String::new(),
            phase_iterations: 0,
            coupler_file: String::new(),
            region_files: Vec::new(),
            written_unix: 0.0,
        });
        Ok(c)
    }

    /// Whether the run writes checkpoints.
    pub fn enabled(&self) -> bool {
        self.template.is_some()
    }

    /// Whether a checkpoint is due after exchange `iteration`.
    pub fn due(&self, iteration: u64) -> bool {
        self.enabled()
            && self
                .every
                .is_some_and(|e| e.due(iteration, self.last.elapsed()))
    }

    /// One line on what was written, for the end of the run (None if nothing was).
    pub fn summary(&self) -> Option<String> {
        (self.written > 0).then(|| {
            format!(
                "checkpoints: {} written in {:.2} s each on average, the last (exchange {}) {:.1} MB in {}",
                self.written,
                self.seconds / self.written as f64,
                self.last_iteration.unwrap_or(0),
                self.bytes as f64 / 1e6,
                proto::checkpoint::dir(&self.out).display()
            )
        })
    }

    /// Whether the checkpoint of exchange `iteration` is the last one written.
    pub fn written(&self, iteration: u64) -> bool {
        self.last_iteration == Some(iteration)
    }
}

impl Session<'_> {
    /// Write the checkpoint of the current exchange boundary.
    pub(super) fn write_checkpoint(
        &mut self,
        ck: &mut Checkpointer,
        position: &Position,
        steady: &Steadiness,
        progress: &Progress,
    ) -> Result<()> {
        let Some(template) = ck.template.clone() else {
            return Ok(());
        };
        let t0 = Instant::now();
        let iteration = progress.iteration;
        let all: Vec<usize> = (0..self.plan.regions.len()).collect();
        let seqs = self.t.command_all(CommandKind::Checkpoint, iteration)?;
        let deadline = self.timeout.max(Duration::from_secs(120));
        self.wait_for(&all, StatusKind::Done, &seqs, deadline)?;
        let state = StateRef {
            format: FORMAT_VERSION,
            position,
            steady,
            progress,
            latest: &self.t.latest,
            bc: &self.bc,
            previous: &self.previous,
            stats: &self.stats,
            series: &self.series,
            interfaces: &self.interfaces,
            accel: &self.accel,
            iqn: &self.iqn,
            seqs: self.t.process_seqs(),
        };
        let file = checkpoint::coupler_file(iteration);
        let path = proto::checkpoint::dir(&ck.out).join(&file);
        let bytes = bincode::serialize(&state).map_err(|e| failed(&path, e))?;
        proto::checkpoint::write_atomic(&path, &bytes)?;
        let phase = &self.case.phases[position.phase];
        let manifest = Manifest {
            iteration,
            phase_index: position.phase,
            phase: phase.name.clone(),
            phase_iterations: position.done,
            coupler_file: file,
            region_files: self
                .case
                .regions
                .iter()
                .flat_map(|r| (0..r.replicas.max(1)).map(move |k| r.instance_name(k)))
                .map(|name| format!("{name}-{iteration}.state"))
                .collect(),
            written_unix: super::unix_now(),
            ..template
        };
        manifest.store(&ck.out)?;
        checkpoint::remove_stale(&ck.out, iteration);
        ck.written += 1;
        ck.seconds += t0.elapsed().as_secs_f64();
        ck.bytes = std::iter::once(&manifest.coupler_file)
            .chain(&manifest.region_files)
            .filter_map(|f| std::fs::metadata(proto::checkpoint::dir(&ck.out).join(f)).ok())
            .map(|m| m.len())
            .sum();
        ck.last = Instant::now();
        ck.last_iteration = Some(iteration);
        Ok(())
    }

    /// Restore the solvers (just started and ready) and the coupler from the checkpoint that
    /// `m` describes.
    pub(super) fn restore_checkpoint(
        &mut self,
        m: &Manifest,
        out: &Path,
    ) -> Result<(Resumed, Progress)> {
        let path = proto::checkpoint::dir(out).join(&m.coupler_file);
        let refuse = |reason: String| CouplerError::ResumeRefused {
            path: path.clone(),
            reason,
        };
        let bytes = proto::checkpoint::read_verified(&path).map_err(|e| refuse(e.to_string()))?;
        let st: State = bincode::deserialize(&bytes)
            .map_err(|e| refuse(format!("cannot decode the coupler state: {e}")))?;
        let fits = st.format == FORMAT_VERSION
            && st.progress.iteration == m.iteration
            && st.latest.len() == self.t.latest.len()
            && st.bc.len() == self.bc.len()
            && st.seqs.len() == self.t.process_count();
        if !fits {
            return Err(refuse(format!(
                "the coupler state (format {}, exchange {}) does not fit the manifest (exchange {}) or this case's regions and exchanges",
                st.format, st.progress.iteration, m.iteration
            )));
        }
        let all: Vec<usize> = (0..self.plan.regions.len()).collect();
        let seqs = self.t.command_all(CommandKind::Restore, m.iteration)?;
        let deadline = self.timeout.max(Duration::from_secs(120));
        self.wait_for(&all, StatusKind::Done, &seqs, deadline)?;
        self.t.continue_after(&st.seqs);
        self.t.latest = st.latest;
        self.bc = st.bc;
        self.previous = st.previous;
        self.stats = st.stats;
        self.series = st.series;
        self.interfaces = st.interfaces;
        self.accel = st.accel;
        self.iqn = st.iqn;
        eprintln!(
            "resumed at exchange {} (phase {}, {} of its iterations done)",
            m.iteration, m.phase, st.position.done
        );
        Ok((
            Resumed {
                position: st.position,
                steady: st.steady,
            },
            st.progress,
        ))
    }
}
