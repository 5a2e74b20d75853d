//! Zero-overlap interfaces between two particle regions (paper §3.3): both sides reflect at
//! the interface; the coupler drives the tangential velocity jump Δv_t = v_a − v_b (each side's
//! velocity extrapolated to the interface) to zero by an interface stress,
//! τ_{k+1} = τ_k + β Δv_t, applied as −τ on side a and +τ on side b, so that the total force on
//! one side is minus the total on the other and the shear stress is carried across.
//!
//! Two jumps are kept apart:
//! - the *window* jump, the last exchange window alone, which the integral control sees;
//! - the *averaged* jump, of the samples accumulated over the final averaging phase, which is
//!   the one reported (`velocity_jump`): the continuity of the averaged profile is what the
//!   flow is judged by, and its statistical error is √(windows) smaller.
//!
//! The standard error of a jump averaged over the interface points accounts for the points'
//! sampling cells overlapping along the interface (with the default cells of the whole box
//! width all points sample the same particles): two cell means of lengths L_i, L_j sharing a
//! length L_ij are correlated by L_ij/√(L_i L_j).
//!
//! The controlled stress lives where the regions apply it: each side interpolates the point
//! stresses to the centres of its force bins (`bin_width`; the default of the whole side gives
//! one bin), so a point between bin centres has no influence of its own on the flow. An
//! independent integrator per point would let those points' stresses random-walk on their
//! sampling noise (and the reported mean stress with them). The update therefore averages the
//! point jumps over each bin of the coarser side and adds β times that bin jump, interpolated
//! linearly between bin centres, to every point: τ stays the interpolant of the bin-centre
//! values that the flow feeds back on.
//!
//! With a constant gain, τ carries the sampling noise of the windows it integrated: a random
//! walk about its steady value whose spread grows with the gain and shrinks with the window
//! length (about 10% of τ with the test cases' windows of 100 steps). A phase that starts from
//! the last τ of the previous one starts off by that much, and with its longer windows the
//! control needs many of them to recover (the averaged flow then carries the recovery). At the
//! start of every phase τ is therefore restarted from the step-weighted mean of the stress
//! applied over the second half of the previous phase, the better estimate of its steady value.

use crate::interface_settling::{settling, Settling};
use crate::plan::{InterfacePlan, Plan};
use crate::statistics::standard_error;
use proto::case::Case;
use proto::channel::SampleMessage;
use proto::payload::SampleRecord;
use std::collections::BTreeMap;

/// One exchange window of an interface, as seen by the coupler.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Row {
    /// Steps of the window alone (region a).
    steps: u64,
    /// The window continues an accumulated average (final averaging).
    continued: bool,
    /// Mean over the points of the stress applied during the window.
    stress: f64,
    /// Mean over the points of the window jump, and its standard error.
    jump: f64,
    jump_se: f64,
}

/// `summary.json` → `interfaces` → one zero-overlap interface (case units): the tangential
/// stress and velocity jump, averaged over the final span and of the last window.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct InterfaceReport {
    /// Stress applied in the last window, mean over the points.
    pub stress: f64,
    /// Stress averaged over the averaged span, weighted by steps.
    pub stress_averaged: f64,
    /// Velocity jump of the final samples, mean over the points.
    pub velocity_jump: f64,
    /// Its standard error.
    pub velocity_jump_se: f64,
    /// Windows of the averaged span.
    pub averaged_windows: usize,
    /// Steps of the averaged span.
    pub averaged_steps: u64,
    /// Largest |jump| at one point.
    pub max_point_jump: f64,
    /// Jump of the last window.
    pub window_jump: Option<f64>,
    /// Its standard error.
    pub window_jump_se: Option<f64>,
    /// Whether the window jumps of the last phase have settled
    /// ([`crate::interface_settling`]); None with too few windows.
    pub settling: Option<Settling>,
    /// Every window.
    pub history: InterfaceHistory,
}

/// Per window of an interface ([`InterfaceReport::history`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct InterfaceHistory {
    /// Steps.
    pub steps: Vec<u64>,
    /// Mean stress.
    pub stress: Vec<f64>,
    /// Mean jump.
    pub jump: Vec<f64>,
    /// Its standard error.
    pub jump_se: Vec<f64>,
}

/// Stress state of every interface of a run (case units, per exchange point).
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Interfaces {
    /// τ per interface and point: [τ_x, τ_y] on side b (side a gets the opposite).
    pub stress: Vec<Vec<[f64; 2]>>,
    /// Last window's Δv_t per interface and point (case units).
    pub jump: Vec<Vec<f64>>,
    /// Standard error of the last window's Δv_t per point.
    pub jump_se: Vec<Vec<f64>>,
    /// Previous samples of both sides (to take the last window out of accumulated averages).
    previous: Vec<[Option<SampleMessage>; 2]>,
    /// Every window so far, per interface.
    history: Vec<Vec<Row>>,
    /// Sampling-cell interval along the interface of every point, per interface and side.
    cells: Vec<[Vec<(f64, f64)>; 2]>,
    /// Per interface: the coarser side's force bins along the interface, as the bin of every
    /// point and the bin centres (case coordinates).
    bins: Vec<(Vec<usize>, Vec<f64>)>,
    /// Per interface: the stress applied at every point during each window of the current
    /// phase, with the window's steps.
    phase_stress: Vec<Vec<(u64, Vec<[f64; 2]>)>>,
    /// Phase of the iteration the stresses were last sent for.
    phase: Option<usize>,
}

/// Does `now` average over more than the steps run since `before` (an accumulated window)?
fn accumulated(now: &SampleMessage, before: &SampleMessage, dt: f64) -> bool {
    let run = ((now.header.time - before.header.time) / dt).round();
    run >= 0.0 && now.header.window_steps as f64 > run + 0.5
}

/// The samples of the last exchange window alone: when `now` accumulates over more steps than
/// were run since `before` (final averaging), the window mean is (Σ_now − Σ_before)/(N_now −
/// N_before); the integral control of the interface must see the current velocity jump, not a
/// lagging average. (A window that starts afresh is taken as it is, also when it is longer than
/// the previous one, as the first window of the averaging phase is.)
fn last_window(now: &SampleMessage, before: Option<&SampleMessage>, dt: f64) -> Vec<SampleRecord> {
    match before {
        Some(b) if accumulated(now, b, dt) && b.records.len() == now.records.len() => now
            .records
            .iter()
            .zip(&b.records)
            .map(|(n, o)| {
                let c = n.count - o.count;
                if c <= 0.0 {
                    return *n;
                }
                SampleRecord {
                    u: (n.u * n.count - o.u * o.count) / c,
                    v: (n.v * n.count - o.v * o.count) / c,
                    count: c,
                    ..*n
                }
            })
            .collect(),
        _ => now.records.clone(),
    }
}

/// Standard error of the mean over points of values with standard errors `se`, sampled in
/// cells `cells` along the interface (correlated by their shared length).
fn mean_se(se: &[f64], cells: &[(f64, f64)]) -> f64 {
    let n = se.len();
    if n == 0 {
        return 0.0;
    }
    let mut var = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (a, b) = (cells[i], cells[j]);
            let (li, lj) = (b.1 - b.0, a.1 - a.0);
            let shared = (a.1.min(b.1) - a.0.max(b.0)).max(0.0);
            let rho = if li > 0.0 && lj > 0.0 {
                (shared / (li * lj).sqrt()).min(1.0)
            } else if i == j {
                1.0
            } else {
                0.0
            };
            var += rho * se[i] * se[j];
        }
    }
    var.max(0.0).sqrt() / n as f64
}

/// Jump per point (case units) and per-side standard errors of two sides' records.
fn jumps(
    case: &Case,
    plan: &Plan,
    it: &InterfacePlan,
    a: &[SampleRecord],
    b: &[SampleRecord],
) -> (Vec<f64>, [Vec<f64>; 2]) {
    let t = it.tangential;
    let (fa, fb) = (
        plan.correlation_factor(case, it.a),
        plan.correlation_factor(case, it.b),
    );
    let (va, vb) = (
        plan.regions[it.a].map.velocity,
        plan.regions[it.b].map.velocity,
    );
    let n = it.points.len().min(a.len()).min(b.len());
    let mut dv = Vec::with_capacity(n);
    let mut se = [Vec::with_capacity(n), Vec::with_capacity(n)];
    for i in 0..n {
        let (ra, rb) = (&a[i], &b[i]);
        dv.push([ra.u, ra.v][t] / va - [rb.u, rb.v][t] / vb);
        se[0].push(standard_error(ra, fa).map(|s| s[t]).unwrap_or(0.0) / va);
        se[1].push(standard_error(rb, fb).map(|s| s[t]).unwrap_or(0.0) / vb);
    }
    (dv, se)
}

/// Linear interpolation of (s, value) pairs sorted by s, constant beyond the ends.
fn interp(pts: &[(f64, f64)], s: f64) -> f64 {
    let Some(&(s0, v0)) = pts.first() else {
        return 0.0;
    };
    let (s1, v1) = pts[pts.len() - 1];
    if s <= s0 {
        return v0;
    }
    if s >= s1 {
        return v1;
    }
    let k = pts.partition_point(|p| p.0 < s).clamp(1, pts.len() - 1);
    let ((a, va), (b, vb)) = (pts[k - 1], pts[k]);
    va + (s - a) / (b - a) * (vb - va)
}

/// Mean jump over the points and its standard error (both sides independent).
fn mean_jump(dv: &[f64], se: &[Vec<f64>; 2], cells: &[Vec<(f64, f64)>; 2]) -> (f64, f64) {
    let n = dv.len().max(1) as f64;
    let m = dv.iter().sum::<f64>() / n;
    let (sa, sb) = (mean_se(&se[0], &cells[0]), mean_se(&se[1], &cells[1]));
    (m, (sa * sa + sb * sb).sqrt())
}

impl Interfaces {
    /// Zero stress everywhere.
    pub fn new(case: &Case, plan: &Plan) -> Self {
        let cells = plan
            .interfaces
            .iter()
            .map(|it| {
                // along-interface axis: x for a horizontal interface (tangential u), y otherwise
                let along = it.tangential;
                [it.a, it.b].map(|r| {
                    let reg = &case.regions[r];
                    let ext = if along == 0 { reg.x } else { reg.y };
                    // the particle adapter samples an interface point in a cell of the region's
                    // `sample_cell` extent along the side, clipped to the box
                    let c = plan.regions[r]
                        .info
                        .sample_cell
                        .map(|c| c[along] / plan.regions[r].map.length)
                        .unwrap_or(0.0);
                    it.points
                        .iter()
                        .map(|p| {
                            let s = p[along];
                            ((s - 0.5 * c).max(ext[0]), (s + 0.5 * c).min(ext[1]))
                        })
                        .collect()
                })
            })
            .collect();
        let bins = plan
            .interfaces
            .iter()
            .map(|it| {
                let along = it.tangential;
                let reg = &case.regions[it.a];
                let ext = if along == 0 { reg.x } else { reg.y };
                let nb = [it.a, it.b]
                    .iter()
                    .map(|&r| {
                        let len = (ext[1] - ext[0]) * plan.regions[r].map.length;
                        plan.regions[r]
                            .info
                            .bin_width
                            .map(|w| ((len / w).round() as usize).max(1))
                            .unwrap_or(1)
                    })
                    .min()
                    .unwrap_or(1);
                let w = (ext[1] - ext[0]) / nb as f64;
                let of = it
                    .points
                    .iter()
                    .map(|p| (((p[along] - ext[0]) / w).floor().max(0.0) as usize).min(nb - 1))
                    .collect();
                let centres = (0..nb).map(|b| ext[0] + (b as f64 + 0.5) * w).collect();
                (of, centres)
            })
            .collect();
        Interfaces {
            stress: plan
                .interfaces
                .iter()
                .map(|i| vec![[0.0; 2]; i.points.len()])
                .collect(),
            jump: plan
                .interfaces
                .iter()
                .map(|i| vec![0.0; i.points.len()])
                .collect(),
            jump_se: plan
                .interfaces
                .iter()
                .map(|i| vec![0.0; i.points.len()])
                .collect(),
            previous: plan.interfaces.iter().map(|_| [None, None]).collect(),
            history: plan.interfaces.iter().map(|_| Vec::new()).collect(),
            cells,
            bins,
            phase_stress: plan.interfaces.iter().map(|_| Vec::new()).collect(),
            phase: None,
        }
    }

    /// The window row of interface `k` from the latest samples of both sides (None before both
    /// have sampled); also returns the window jump and per-side errors per point.
    #[allow(clippy::type_complexity)]
    fn window(
        &self,
        case: &Case,
        plan: &Plan,
        k: usize,
        latest: &[Vec<Option<SampleMessage>>],
    ) -> Option<(Row, Vec<f64>, [Vec<f64>; 2])> {
        let it = &plan.interfaces[k];
        let (Some(ma), Some(mb)) = (
            &latest[it.a][it.set_a as usize],
            &latest[it.b][it.set_b as usize],
        ) else {
            return None;
        };
        let (dta, dtb) = (case.regions[it.a].dt, case.regions[it.b].dt);
        let pa = self.previous[k][0].as_ref();
        let pb = self.previous[k][1].as_ref();
        let a = last_window(ma, pa, dta);
        let b = last_window(mb, pb, dtb);
        let continued = pa.is_some_and(|p| accumulated(ma, p, dta));
        let steps = match pa {
            Some(p) if continued => ma.header.window_steps - p.header.window_steps,
            _ => ma.header.window_steps,
        };
        let (dv, se) = jumps(case, plan, it, &a, &b);
        let (jump, jump_se) = mean_jump(&dv, &se, &self.cells[k]);
        let t = it.tangential;
        let n = self.stress[k].len().max(1) as f64;
        let row = Row {
            steps,
            continued,
            stress: self.stress[k].iter().map(|s| s[t]).sum::<f64>() / n,
            jump,
            jump_se,
        };
        Some((row, dv, se))
    }

    /// Update every interface stress from the latest samples of both sides, before an
    /// iteration of `phase`.
    pub fn update(
        &mut self,
        case: &Case,
        plan: &Plan,
        latest: &[Vec<Option<SampleMessage>>],
        phase: usize,
    ) {
        let beta = case.schedule.interface_gain;
        let new_phase = self.phase.is_some_and(|p| p != phase);
        self.phase = Some(phase);
        for k in 0..plan.interfaces.len() {
            let Some((row, dv, se)) = self.window(case, plan, k, latest) else {
                continue;
            };
            if row.steps > 0 {
                self.phase_stress[k].push((row.steps, self.stress[k].clone()));
            }
            let it = &plan.interfaces[k];
            self.previous[k] = [
                latest[it.a][it.set_a as usize].clone(),
                latest[it.b][it.set_b as usize].clone(),
            ];
            self.history[k].push(row);
            let t = it.tangential;
            let (of, centres) = &self.bins[k];
            let mut sum = vec![0.0; centres.len()];
            let mut cnt = vec![0.0; centres.len()];
            for i in 0..dv.len() {
                self.jump[k][i] = dv[i];
                self.jump_se[k][i] = (se[0][i] * se[0][i] + se[1][i] * se[1][i]).sqrt();
                sum[of[i]] += dv[i];
                cnt[of[i]] += 1.0;
            }
            let bin_dv: Vec<(f64, f64)> = centres
                .iter()
                .zip(sum.iter().zip(&cnt))
                .filter(|(_, (_, &c))| c > 0.0)
                .map(|(&x, (&s, &c))| (x, s / c))
                .collect();
            for (i, p) in it.points.iter().enumerate().take(dv.len()) {
                self.stress[k][i][t] += beta * interp(&bin_dv, p[t]);
            }
            if new_phase {
                let windows = std::mem::take(&mut self.phase_stress[k]);
                let late = &windows[windows.len() / 2..];
                let steps: u64 = late.iter().map(|w| w.0).sum();
                if late.len() >= 2 && steps > 0 {
                    for (i, s) in self.stress[k].iter_mut().enumerate() {
                        for (c, sc) in s.iter_mut().enumerate() {
                            *sc = late.iter().map(|w| w.1[i][c] * w.0 as f64).sum::<f64>()
                                / steps as f64;
                        }
                    }
                }
            }
        }
    }

    /// Summary section per interface: the jump of the samples averaged over the final window
    /// (accumulated over the averaging phase) with its standard error, the stress applied over
    /// the same span, the last window's jump, and the history of every window.
    pub fn report(
        &self,
        case: &Case,
        plan: &Plan,
        latest: &[Vec<Option<SampleMessage>>],
    ) -> BTreeMap<String, InterfaceReport> {
        let mut m = BTreeMap::new();
        for (k, it) in plan.interfaces.iter().enumerate() {
            let t = it.tangential;
            let n = it.points.len().max(1) as f64;
            let mut rows = self.history[k].clone();
            // the windows of the last phase: those `update` saw since it began, and the final
            // one, never seen by `update`
            let mut current = self.phase_stress[k].len();
            if let Some((row, _, _)) = self.window(case, plan, k, latest) {
                rows.push(row);
                current += 1;
            }
            let last_phase = &rows[rows.len() - current.min(rows.len())..];
            let settled = settling(
                &last_phase.iter().map(|r| r.jump).collect::<Vec<_>>(),
                &last_phase.iter().map(|r| r.jump_se).collect::<Vec<_>>(),
            );
            // the averaged span: the trailing windows accumulated into one average
            let first = rows.iter().rposition(|r| !r.continued).unwrap_or(0);
            let span = &rows[first.min(rows.len())..];
            let steps: u64 = span.iter().map(|r| r.steps).sum();
            let stress_avg = if steps > 0 {
                span.iter().map(|r| r.stress * r.steps as f64).sum::<f64>() / steps as f64
            } else {
                0.0
            };
            let (jump, jump_se, point_max) = match (
                &latest[it.a][it.set_a as usize],
                &latest[it.b][it.set_b as usize],
            ) {
                (Some(ma), Some(mb)) => {
                    let (dv, se) = jumps(case, plan, it, &ma.records, &mb.records);
                    let (j, s) = mean_jump(&dv, &se, &self.cells[k]);
                    (j, s, dv.iter().fold(0.0f64, |a, b| a.max(b.abs())))
                }
                _ => (0.0, 0.0, 0.0),
            };
            let last = self.history[k].last();
            m.insert(
                it.label(case),
                InterfaceReport {
                    stress: self.stress[k].iter().map(|s| s[t]).sum::<f64>() / n,
                    stress_averaged: stress_avg,
                    velocity_jump: jump,
                    velocity_jump_se: jump_se,
                    averaged_windows: span.len(),
                    averaged_steps: steps,
                    max_point_jump: point_max,
                    window_jump: last.map(|r| r.jump),
                    window_jump_se: last.map(|r| r.jump_se),
                    settling: settled,
                    history: InterfaceHistory {
                        steps: rows.iter().map(|r| r.steps).collect(),
                        stress: rows.iter().map(|r| r.stress).collect(),
                        jump: rows.iter().map(|r| r.jump).collect(),
                        jump_se: rows.iter().map(|r| r.jump_se).collect(),
                    },
                },
            );
        }
        m
    }
}

impl InterfacePlan {
    /// `a.side|b.side`.
    pub fn label(&self, case: &Case) -> String {
        format!(
            "{}.{}|{}.{}",
            case.regions[self.a].name,
            proto::case::SIDES[self.side_a],
            case.regions[self.b].name,
            proto::case::SIDES[self.side_b]
        )
    }
}

#[cfg(test)]
mod tests {
    use super::mean_se;

    #[test]
    fn overlapping_cells_are_correlated() {
        // identical cells: the mean is as uncertain as one point
        let s = mean_se(&[1.0; 4], &[(0.0, 1.0); 4]);
        assert!((s - 1.0).abs() < 1e-12);
        // disjoint cells: independent
        let s = mean_se(&[1.0; 4], &[(0.0, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, 4.0)]);
        assert!((s - 0.5).abs() < 1e-12);
    }
}
