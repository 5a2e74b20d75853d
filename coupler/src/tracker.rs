//! Per-boundary window history of the particle-sourced exchanges: the measured scatter, the
//! drift test of a `settled` phase and the slow Schwarz mode (paper Eqs. 1–2,
//! [`crate::slow_mode`]).

use crate::plan::Plan;
use crate::slow_mode::{relaxation_windows, slow_mode_sd, strongest_mode, LONG_HISTORY};
use crate::statistics::{block_drift, standard_error, successive_variance};
use proto::case::Case;
use proto::channel::SampleMessage;
use proto::payload::SampleRecord;
use std::collections::{BTreeMap, VecDeque};

/// Windows kept per boundary for the measured scatter and the drift test.
const HISTORY: usize = 200;

/// `summary.json` → `statistical_error` → one particle-sourced boundary: the expected (Eqs. 1–2)
/// and measured standard error of its values, case units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BoundaryError {
    /// Source region.
    pub source: String,
    /// Its velocity autocorrelation time τ_v, if given.
    pub tau_v: Option<f64>,
    /// 2τ_v/δt of Eq. (2).
    pub correlation_factor: f64,
    /// Mean |v̄| of the last window (larger component per point).
    pub mean_speed: f64,
    /// Expected standard error of a window, Eqs. (1)–(2).
    pub se_expected: f64,
    /// `se_expected` / |v̄| (None for v̄ = 0).
    pub e_v_expected: Option<f64>,
    /// Measured window-to-window standard error (successive differences).
    pub se_measured: Option<f64>,
    /// `se_measured` / |v̄|.
    pub e_v_measured: Option<f64>,
    /// Windows behind `se_measured`.
    pub windows_measured: usize,
    /// σ_s of the slow Schwarz mode before averaging ([`slow_mode_sd`]).
    pub slow_mode_sd: Option<f64>,
    /// Windows behind `slow_mode_sd`.
    pub slow_mode_windows: Option<usize>,
    /// τ_s in windows ([`relaxation_windows`]).
    pub slow_mode_relaxation_windows: Option<f64>,
    /// Expected standard error of the final (accumulated) samples.
    pub se_final_expected: f64,
    /// `se_final_expected` / their |v̄|.
    pub e_v_final_expected: Option<f64>,
}

/// Per-boundary bookkeeping.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Tracker {
    /// The last ≤ [`LONG_HISTORY`] exchanged windows of each boundary (for [`slow_mode_sd`]);
    /// the newest ≤ [`HISTORY`] of them recorded since the phase began are the phase's
    /// history ([`Tracker::phase_history`]: the measured scatter and the drift test).
    long: Vec<VecDeque<Vec<[f64; 2]>>>,
    /// Windows recorded since the phase began.
    since_phase: Vec<usize>,
    /// `long` as it was when the last averaging phase began.
    before_average: Vec<Option<VecDeque<Vec<[f64; 2]>>>>,
    last_window: Vec<Option<Vec<SampleRecord>>>,
    last: Vec<Option<Vec<SampleRecord>>>,
}

impl Tracker {
    /// One tracker per exchange of the plan.
    pub fn new(plan: &Plan) -> Self {
        let n = plan.exchanges.len();
        Tracker {
            long: vec![VecDeque::new(); n],
            since_phase: vec![0; n],
            before_average: vec![None; n],
            last_window: vec![None; n],
            last: vec![None; n],
        }
    }

    /// Record the samples behind every particle-sourced exchange after an iteration.
    /// `accumulated`: the samples average over several windows (final averaging).
    pub fn record(
        &mut self,
        plan: &Plan,
        latest: &[Vec<Option<SampleMessage>>],
        accumulated: bool,
    ) {
        for (e, x) in plan.exchanges.iter().enumerate() {
            if !plan.is_particle(x.source) {
                continue;
            }
            let Some(msg) = &latest[x.source][x.source_set as usize] else {
                continue;
            };
            if !accumulated {
                self.since_phase[e] += 1;
                let l = &mut self.long[e];
                l.push_back(msg.records.iter().map(|r| [r.u, r.v]).collect());
                if l.len() > LONG_HISTORY {
                    l.pop_front();
                }
                self.last_window[e] = Some(msg.records.clone());
            } else {
                // a new accumulated phase: the earlier scatter no longer describes the flow
            }
            self.last[e] = Some(msg.records.clone());
        }
    }

    /// Keep the window history as it is at the start of an averaging phase: the state of the
    /// slow Schwarz mode there is what the average keeps ([`slow_mode_sd`]).
    pub fn start_average(&mut self) {
        self.before_average = self.long.iter().map(|h| Some(h.clone())).collect();
    }

    /// The slow Schwarz mode before the last averaging phase at the particle-sampled boundary
    /// where it is largest: its [`slow_mode_sd`] (case units) and the relaxation time
    /// (exchange windows) of [`strongest_mode`].
    pub fn slow_mode(&self, plan: &Plan) -> Option<(f64, Option<f64>)> {
        let per: Vec<(f64, Option<f64>)> = plan
            .exchanges
            .iter()
            .enumerate()
            .filter(|(e, _)| self.last_window[*e].is_some())
            .filter_map(|(e, x)| {
                let h = self.before_average[e].as_ref()?;
                Some((
                    slow_mode_sd(h)? / plan.regions[x.source].map.velocity,
                    relaxation_windows(h),
                ))
            })
            .collect();
        strongest_mode(&per)
    }

    /// Forget the window history (at the start of a phase judged by [`Tracker::settled`]).
    pub fn start_phase(&mut self) {
        self.since_phase.iter_mut().for_each(|k| *k = 0);
    }

    /// The newest ≤ [`HISTORY`] windows of boundary `e` recorded since the phase began,
    /// oldest first.
    fn phase_history(&self, e: usize) -> std::collections::vec_deque::Iter<'_, Vec<[f64; 2]>> {
        let l = &self.long[e];
        let k = self.since_phase[e].min(HISTORY).min(l.len());
        l.range(l.len() - k..)
    }

    /// The `settled` test of a phase (see [`block_drift`]): every particle-sampled boundary has
    /// R ≤ tolerance · U + 3 S, U its source region's velocity scale. False until every one
    /// has 2 · `window` windows.
    pub fn settled(&self, plan: &Plan, window: usize, tolerance: f64) -> bool {
        let mut any = false;
        for (e, x) in plan.exchanges.iter().enumerate() {
            if self.last_window[e].is_none() {
                continue;
            }
            let Some((r, s)) = block_drift(self.phase_history(e), window) else {
                return false;
            };
            let vel = plan.regions[x.source].map.velocity;
            if r > tolerance * vel + 3.0 * s {
                return false;
            }
            any = true;
        }
        any
    }

    /// The `statistical_error` section of summary.json.
    pub fn report(&self, case: &Case, plan: &Plan) -> BTreeMap<String, BoundaryError> {
        let mut out = BTreeMap::new();
        for (e, x) in plan.exchanges.iter().enumerate() {
            let (Some(win), Some(last)) = (&self.last_window[e], &self.last[e]) else {
                continue;
            };
            let f = plan.correlation_factor(case, x.source);
            let vel = plan.regions[x.source].map.velocity;
            let mean_abs = |recs: &[SampleRecord]| {
                recs.iter().map(|r| r.u.abs().max(r.v.abs())).sum::<f64>()
                    / recs.len().max(1) as f64
            };
            // tangential and normal errors together: use the larger component per point
            let se_mean = |recs: &[SampleRecord]| {
                recs.iter()
                    .filter_map(|r| standard_error(r, f).map(|s| s[0].max(s[1])))
                    .sum::<f64>()
                    / recs.len().max(1) as f64
            };
            let vbar = mean_abs(win);
            let h: Vec<&Vec<[f64; 2]>> = self.phase_history(e).collect();
            // scatter of successive windows about the slowly moving mean (the von Neumann
            // estimator sigma^2 = sum (x_{k+1} - x_k)^2 / (2 (n - 1))): windows are tau_v-
            // decorrelated, and a residual drift of the Schwarz transient cancels to first order
            let measured = if h.len() >= 5 {
                let npts = h[0].len();
                let mut acc = 0.0;
                for i in 0..npts {
                    let col = |c: usize| h.iter().map(|w| w[i][c]).collect::<Vec<f64>>();
                    let vu = successive_variance(&col(0)).unwrap_or(0.0);
                    let vv = successive_variance(&col(1)).unwrap_or(0.0);
                    acc += vu.max(vv).sqrt();
                }
                Some(acc / npts.max(1) as f64)
            } else {
                None
            };
            let rel = |x: f64, v: f64| (v > 0.0).then(|| x / v);
            let before = self.before_average[e].as_ref();
            out.insert(
                x.label(case),
                BoundaryError {
                    source: case.regions[x.source].name.clone(),
                    tau_v: plan.regions[x.source].info.autocorrelation_time,
                    correlation_factor: f,
                    mean_speed: vbar / vel,
                    se_expected: se_mean(win) / vel,
                    e_v_expected: rel(se_mean(win), vbar),
                    se_measured: measured.map(|m| m / vel),
                    e_v_measured: measured.and_then(|m| rel(m, vbar)),
                    windows_measured: h.len(),
                    slow_mode_sd: before.and_then(slow_mode_sd).map(|m| m / vel),
                    slow_mode_windows: before.map(VecDeque::len),
                    slow_mode_relaxation_windows: before.and_then(relaxation_windows),
                    se_final_expected: se_mean(last) / vel,
                    e_v_final_expected: rel(se_mean(last), mean_abs(last)),
                },
            );
        }
        out
    }
}
