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

/// Windows kept per boundary for the measured scatter and the drift test.
const HISTORY: usize = 200;

/// Block-drift test of one boundary's window history (oldest first): with m₁, m₂ the means of
/// the two last blocks of `window` windows at every point and component, and σ² the
/// successive-difference scatter of those 2·`window` windows, returns (R, S): the RMS over the
/// points of m₂ − m₁ and of its standard error √(2σ²/window). A steady boundary has R ≈ S; a
/// drift δ common to the points gives R² ≈ δ² + S². None with fewer than 2·`window` windows.
pub fn block_drift(history: &VecDeque<Vec<[f64; 2]>>, window: usize) -> Option<(f64, f64)> {
    let n = history.len();
    if window < 2 || n < 2 * window {
        return None;
    }
    let recent: Vec<&Vec<[f64; 2]>> = history.iter().skip(n - 2 * window).collect();
    let npts = recent[0].len();
    let (mut r2, mut s2, mut cnt) = (0.0, 0.0, 0.0);
    for i in 0..npts {
        for c in 0..2 {
            let x = |k: usize| recent[k].get(i).map_or(0.0, |p| p[c]);
            let m1 = (0..window).map(x).sum::<f64>() / window as f64;
            let m2 = (window..2 * window).map(x).sum::<f64>() / window as f64;
            let d2: f64 = (1..2 * window).map(|k| (x(k) - x(k - 1)).powi(2)).sum();
            let var = d2 / (2.0 * (2 * window - 1) as f64);
            r2 += (m2 - m1).powi(2);
            s2 += 2.0 * var / window as f64;
            cnt += 1.0;
        }
    }
    if cnt == 0.0 {
        return None;
    }
    Some(((r2 / cnt).sqrt(), (s2 / cnt).sqrt()))
}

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

    /// Forget the window history (at the start of a phase judged by [`Tracker::settled`]).
    pub fn start_phase(&mut self) {
        self.history.iter_mut().for_each(|h| h.clear());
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
            let Some((r, s)) = block_drift(&self.history[e], window) else {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic noise with zero mean and unit variance (a hash of the index).
    fn noise(k: u64) -> f64 {
        let mut z = k.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        1.732_050_8 * (2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0)
    }

    fn history(n: usize, npts: usize, drift: impl Fn(usize) -> f64) -> VecDeque<Vec<[f64; 2]>> {
        (0..n)
            .map(|w| {
                (0..npts)
                    .map(|i| {
                        let k = (w * npts + i) as u64;
                        [drift(w) + noise(2 * k), noise(2 * k + 1)]
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn block_drift_separates_noise_from_a_slow_drift() {
        // pure noise (sd 1): R within a few percent of S
        let (r, s) = block_drift(&history(100, 40, |_| 0.0), 50).unwrap();
        assert!((s - (2.0f64 / 50.0).sqrt()).abs() < 0.03, "S = {s}");
        assert!(r < 1.5 * s, "noise only: R {r} vs S {s}");
        // an exponential approach of amplitude 5 and 60-window time constant: clearly drifting
        let (r, s) =
            block_drift(&history(100, 40, |w| -5.0 * (-(w as f64) / 60.0).exp()), 50).unwrap();
        assert!(r > 3.0 * s, "drift: R {r} vs S {s}");
        // too short a history
        assert!(block_drift(&history(99, 40, |_| 0.0), 50).is_none());
    }
}
