//! Zero-overlap interfaces between two particle regions (paper §3.3): both sides reflect at
//! the interface; the coupler drives the tangential velocity jump Δv_t = v_a − v_b (each side's
//! velocity extrapolated to the interface) to zero by an interface stress,
//! τ_{k+1} = τ_k + β Δv_t, applied as −τ on side a and +τ on side b, so that the total force on
//! one side is minus the total on the other and the shear stress is carried across.

use crate::plan::{InterfacePlan, Plan};
use crate::statistics::{correlation_factor, standard_error};
use proto::case::Case;
use proto::channel::SampleMessage;
use proto::payload::SampleRecord;

/// Stress state of every interface of a run (case units, per exchange point).
pub struct Interfaces {
    /// τ per interface and point: [τ_x, τ_y] on side b (side a gets the opposite).
    pub stress: Vec<Vec<[f64; 2]>>,
    /// Last Δv_t per interface and point.
    pub jump: Vec<Vec<f64>>,
    /// Standard error of the last Δv_t per point.
    pub jump_se: Vec<Vec<f64>>,
    /// Previous samples of both sides (to take the last window out of accumulated averages).
    previous: Vec<[Option<SampleMessage>; 2]>,
}

/// The samples of the last exchange window alone: when `now` accumulates over more steps than
/// `before` (final averaging), the window mean is (Σ_now − Σ_before)/(N_now − N_before); the
/// integral control of the interface must see the current velocity jump, not a lagging average.
fn last_window(now: &SampleMessage, before: Option<&SampleMessage>) -> Vec<SampleRecord> {
    match before {
        Some(b)
            if now.header.window_steps > b.header.window_steps
                && b.records.len() == now.records.len() =>
        {
            now.records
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
                .collect()
        }
        _ => now.records.clone(),
    }
}

impl Interfaces {
    /// Zero stress everywhere.
    pub fn new(plan: &Plan) -> Self {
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
        }
    }

    /// Update every interface stress from the latest samples of both sides.
    pub fn update(&mut self, case: &Case, plan: &Plan, latest: &[Vec<Option<SampleMessage>>]) {
        let beta = case.schedule.interface_gain;
        for (k, it) in plan.interfaces.iter().enumerate() {
            let (Some(ma), Some(mb)) = (
                &latest[it.a][it.set_a as usize],
                &latest[it.b][it.set_b as usize],
            ) else {
                continue;
            };
            let a = last_window(ma, self.previous[k][0].as_ref());
            let b = last_window(mb, self.previous[k][1].as_ref());
            self.previous[k] = [Some(ma.clone()), Some(mb.clone())];
            let (fa, fb) = (
                correlation_factor(case, it.a),
                correlation_factor(case, it.b),
            );
            let t = it.tangential;
            for i in 0..it.points.len() {
                let (ra, rb) = (&a[i], &b[i]);
                let va = [ra.u, ra.v][t];
                let vb = [rb.u, rb.v][t];
                let dv = va - vb;
                self.jump[k][i] = dv;
                let sa = standard_error(ra, fa).map(|s| s[t]).unwrap_or(0.0);
                let sb = standard_error(rb, fb).map(|s| s[t]).unwrap_or(0.0);
                self.jump_se[k][i] = (sa * sa + sb * sb).sqrt();
                self.stress[k][i][t] += beta * dv;
            }
        }
    }

    /// Summary section: mean stress, mean jump and its standard error per interface.
    pub fn report(&self, case: &Case, plan: &Plan) -> serde_json::Map<String, serde_json::Value> {
        let mut m = serde_json::Map::new();
        for (k, it) in plan.interfaces.iter().enumerate() {
            let n = it.points.len().max(1) as f64;
            let t = it.tangential;
            let tau = self.stress[k].iter().map(|s| s[t]).sum::<f64>() / n;
            let dv = self.jump[k].iter().sum::<f64>() / n;
            // the mean of n point jumps: points share particles only through overlapping cells,
            // so the per-point errors are combined as independent
            let se = (self.jump_se[k].iter().map(|s| s * s).sum::<f64>()).sqrt() / n;
            m.insert(
                it.label(case),
                serde_json::json!({
                    "stress": tau,
                    "velocity_jump": dv,
                    "velocity_jump_se": se,
                    "max_point_jump": self.jump[k].iter().cloned().fold(0.0, |a: f64, b| a.max(b.abs())),
                }),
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
