//! Per-window values of the particle regions' probe sets within a phase (the series behind
//! the standard errors of [`crate::statistics::averaged_error`]).

use crate::plan::Plan;
use crate::statistics::window_values;
use proto::channel::SampleMessage;
use proto::payload::SampleRecord;

/// Records as a region sent them, with the steps they average.
type Sent = (u64, Vec<SampleRecord>);

/// Samples summed, and the sums of (u, v) per point.
type Sums = (usize, Vec<[f64; 2]>);

/// Per-window values of every particle region's probe sets: the windows that the latest
/// samples average (all of an averaging phase so far, else the last window alone).
#[derive(serde::Serialize, serde::Deserialize)]
pub struct WindowSeries {
    /// [region][set] → windows (oldest first) of records of that window alone.
    windows: Vec<Vec<Vec<Vec<SampleRecord>>>>,
    /// [region][set] → (steps, records) as last sent.
    last: Vec<Vec<Option<Sent>>>,
    /// [region][set] → command sequence number of the last recorded samples.
    seq: Vec<Vec<Option<u64>>>,
    /// [region][set] → records of the last recorded window alone (kept across phases).
    current: Vec<Vec<Option<Vec<SampleRecord>>>>,
    /// [region][set] → (samples, sums of u and v) of a continuum region's values over the
    /// phase ([`WindowSeries::record_continuum`]).
    continuum: Vec<Vec<Option<Sums>>>,
}

impl WindowSeries {
    /// Empty series for every probe set of the plan.
    pub fn new(plan: &Plan) -> Self {
        fn per_set<T: Clone>(plan: &Plan, empty: T) -> Vec<Vec<T>> {
            plan.regions
                .iter()
                .map(|p| vec![empty.clone(); p.probe_sets.len()])
                .collect()
        }
        WindowSeries {
            windows: per_set(plan, Vec::new()),
            last: per_set(plan, None),
            seq: per_set(plan, None),
            current: per_set(plan, None),
            continuum: per_set(plan, None),
        }
    }

    /// Add the latest values of every continuum region to their sums over the phase (after
    /// each iteration of an averaging phase with `boundary_values = "window"`: the continuum
    /// regions then follow each window's boundary values, and their average over the windows
    /// is the profile that belongs to the particle regions' running averages).
    pub fn record_continuum(&mut self, plan: &Plan, latest: &[Vec<Option<SampleMessage>>]) {
        for (r, sets) in latest.iter().enumerate() {
            if plan.is_particle(r) {
                continue;
            }
            for (set, msg) in sets.iter().enumerate() {
                let Some(msg) = msg else { continue };
                let acc = self.continuum[r][set]
                    .get_or_insert_with(|| (0, vec![[0.0; 2]; msg.records.len()]));
                if acc.1.len() != msg.records.len() {
                    continue;
                }
                acc.0 += 1;
                for (a, s) in acc.1.iter_mut().zip(&msg.records) {
                    a[0] += s.u;
                    a[1] += s.v;
                }
            }
        }
    }

    /// Mean (u, v) of point `idx` of a continuum region's probe set `set` over the phase's
    /// iterations, when [`WindowSeries::record_continuum`] recorded any.
    pub fn continuum_mean(&self, r: usize, set: usize, idx: usize) -> Option<[f64; 2]> {
        let (n, sums) = self.continuum.get(r)?.get(set)?.as_ref()?;
        let s = sums.get(idx)?;
        (*n > 0).then(|| [s[0] / *n as f64, s[1] / *n as f64])
    }

    /// Forget the windows (at the start of every phase: the final cuts average the last one).
    pub fn start_phase(&mut self) {
        self.windows.iter_mut().flatten().for_each(|w| w.clear());
        self.last.iter_mut().flatten().for_each(|l| *l = None);
        self.continuum.iter_mut().flatten().for_each(|c| *c = None);
    }

    /// Record the samples of every particle region after an iteration (or after a region's
    /// advance within it: samples already recorded are skipped); `accumulated`: new samples
    /// average this window together with the earlier ones of the phase.
    pub fn record(
        &mut self,
        plan: &Plan,
        latest: &[Vec<Option<SampleMessage>>],
        accumulated: bool,
    ) {
        for (r, sets) in latest.iter().enumerate() {
            if !plan.is_particle(r) {
                continue;
            }
            for (set, msg) in sets.iter().enumerate() {
                let Some(msg) = msg else { continue };
                if self.seq[r][set] == Some(msg.header.seq) {
                    continue; // not sampled again since the last record
                }
                self.seq[r][set] = Some(msg.header.seq);
                let now = (msg.header.window_steps, msg.records.as_slice());
                let prev = if accumulated {
                    self.last[r][set].as_ref().map(|(w, v)| (*w, v.as_slice()))
                } else {
                    None
                };
                let win = window_values(prev, now);
                if prev.is_none() {
                    // a new window: the samples no longer average the earlier ones
                    self.windows[r][set].clear();
                }
                self.current[r][set] = Some(win.clone());
                self.windows[r][set].push(win);
                self.last[r][set] = Some((msg.header.window_steps, msg.records.clone()));
            }
        }
    }

    /// The values of the last recorded window alone of probe set `set` of region `r` (None
    /// for continuum regions and before the first record).
    pub fn last_window(&self, r: usize, set: usize) -> Option<&[SampleRecord]> {
        self.current.get(r)?.get(set)?.as_deref()
    }

    /// Series of point `idx` of probe set `set` of region `r` over the phase's windows.
    pub fn point(&self, r: usize, set: usize, idx: usize) -> Vec<SampleRecord> {
        self.windows
            .get(r)
            .and_then(|s| s.get(set))
            .map(|w| w.iter().filter_map(|rec| rec.get(idx).copied()).collect())
            .unwrap_or_default()
    }
}
