//! Statistical error of velocities extracted from particles (paper Eqs. 1–2).
//!
//! Eq. (1): M_v = k_BT / (v̄² ρ V E_v²) independent samples give relative error E_v; with
//! samples taken every step and correlated over τ_v, Eq. (2) asks for M_v^c = 2 τ_v/δt · M_v.
//! A sample record carries the single-particle variance s² (≈ k_BT/m) and the number of particle
//! samples N = ρ V · steps, so the expected standard error of a cell mean is
//! se = √(s² · 2τ_v/δt / N) and E_v = se / |v̄|.
//!
//! The measured counterpart is the scatter of the same boundary value from one exchange window
//! to the next while the flow is steady (windows that are not accumulated).

use crate::plan::Plan;
use proto::case::Case;
use proto::channel::SampleMessage;
use proto::payload::SampleRecord;
use std::collections::VecDeque;

/// Windows kept per boundary for the measured scatter.
const HISTORY: usize = 40;

/// Correlation factor 2τ_v/δt of Eq. (2) for a particle region (1 when τ_v is not given).
pub fn correlation_factor(case: &Case, region: usize) -> f64 {
    let r = &case.regions[region];
    match r.particles.as_ref().and_then(|p| p.autocorrelation_time) {
        Some(tv) => (2.0 * tv / r.dt).max(1.0),
        None => 1.0,
    }
}

/// Expected standard error of the mean u and v of one record (region units).
pub fn standard_error(rec: &SampleRecord, factor: f64) -> Option<[f64; 2]> {
    if rec.count > 0.0 {
        Some([
            (rec.var_u * factor / rec.count).sqrt(),
            (rec.var_v * factor / rec.count).sqrt(),
        ])
    } else {
        None
    }
}

/// Per-boundary bookkeeping.
pub struct Tracker {
    history: Vec<VecDeque<Vec<[f64; 2]>>>,
    last_window: Vec<Option<Vec<SampleRecord>>>,
    last: Vec<Option<Vec<SampleRecord>>>,
}

impl Tracker {
    /// One tracker per exchange of the plan.
    pub fn new(plan: &Plan) -> Self {
        let n = plan.exchanges.len();
        Tracker {
            history: vec![VecDeque::new(); n],
            last_window: vec![None; n],
            last: vec![None; n],
        }
    }

    /// Record the samples behind every particle-sourced exchange after an iteration.
    /// `accumulated`: the samples average over several windows (final averaging).
    pub fn record(
        &mut self,
        case: &Case,
        plan: &Plan,
        latest: &[Vec<Option<SampleMessage>>],
        accumulated: bool,
    ) {
        for (e, x) in plan.exchanges.iter().enumerate() {
            if !case.regions[x.source].solver.is_particle() {
                continue;
            }
            let Some(msg) = &latest[x.source][x.source_set as usize] else {
                continue;
            };
            if !accumulated {
                let h = &mut self.history[e];
                h.push_back(msg.records.iter().map(|r| [r.u, r.v]).collect());
                if h.len() > HISTORY {
                    h.pop_front();
                }
                self.last_window[e] = Some(msg.records.clone());
            } else {
                // a new accumulated phase: the earlier scatter no longer describes the flow
            }
            self.last[e] = Some(msg.records.clone());
        }
    }

    /// The `statistical_error` section of summary.json.
    pub fn report(&self, case: &Case, plan: &Plan) -> serde_json::Map<String, serde_json::Value> {
        let mut out = serde_json::Map::new();
        for (e, x) in plan.exchanges.iter().enumerate() {
            let (Some(win), Some(last)) = (&self.last_window[e], &self.last[e]) else {
                continue;
            };
            let f = correlation_factor(case, x.source);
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
            let h = &self.history[e];
            // scatter of successive windows about the slowly moving mean (the von Neumann
            // estimator sigma^2 = sum (x_{k+1} - x_k)^2 / (2 (n - 1))): windows are tau_v-
            // decorrelated, and a residual drift of the Schwarz transient cancels to first order
            let measured = if h.len() >= 5 {
                let n = h.len() as f64;
                let npts = h[0].len();
                let mut acc = 0.0;
                for i in 0..npts {
                    let (mut du2, mut dv2) = (0.0, 0.0);
                    for (w0, w1) in h.iter().zip(h.iter().skip(1)) {
                        du2 += (w1[i][0] - w0[i][0]).powi(2);
                        dv2 += (w1[i][1] - w0[i][1]).powi(2);
                    }
                    let vu = du2 / (2.0 * (n - 1.0));
                    let vv = dv2 / (2.0 * (n - 1.0));
                    acc += vu.max(vv).sqrt();
                }
                Some(acc / npts.max(1) as f64)
            } else {
                None
            };
            let rel = |x: f64, v: f64| {
                if v > 0.0 {
                    serde_json::json!(x / v)
                } else {
                    serde_json::Value::Null
                }
            };
            out.insert(
                x.label(case),
                serde_json::json!({
                    "source": case.regions[x.source].name,
                    "tau_v": case.regions[x.source].particles.as_ref().and_then(|p| p.autocorrelation_time),
                    "correlation_factor": f,
                    "mean_speed": vbar / vel,
                    "se_expected": se_mean(win) / vel,
                    "e_v_expected": rel(se_mean(win), vbar),
                    "se_measured": measured.map(|m| m / vel),
                    "e_v_measured": measured.map(|m| rel(m, vbar)),
                    "windows_measured": h.len(),
                    "se_final_expected": se_mean(last) / vel,
                    "e_v_final_expected": rel(se_mean(last), mean_abs(last)),
                }),
            );
        }
        out
    }
}
