//! Adaptive shear force, Eq. (5): particles within r_c of a face get a tangential force
//! F_t = C_k w(h), w(h) = (1 - h/r_c)^4; per bin C_{k+1} = C_k + alpha dv_t with
//! dv_t = v_BC - v_est, v_est linearly extrapolated to the face from two near-boundary layers
//! averaged over m steps.

use crate::boundary::Face;
use serde::{Deserialize, Serialize};

/// Parameters of the adaptive shear force.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveShearParams {
    /// Relaxation parameter alpha (paper: 1.0).
    pub alpha: f64,
    /// Number of steps averaged before each update of C.
    pub m: usize,
    /// Thickness of each of the two estimation layers.
    pub layer_width: f64,
    /// Distance of the first layer's inner edge from the face.
    pub layer_offset: f64,
    /// Adaptive relaxation: if set to k0 > 0, update k uses alpha_k = max(alpha / (1 + k/k0),
    /// alpha_min) (a Robbins–Monro gain that averages the estimation noise out of C);
    /// `reset_gain` restarts the schedule. None: constant alpha (the paper's choice).
    #[serde(default)]
    pub gain_decay: Option<f64>,
    #[serde(default)]
    pub alpha_min: f64,
}

impl Default for AdaptiveShearParams {
    fn default() -> Self {
        Self {
            alpha: 1.0,
            m: 100,
            layer_width: 0.5,
            layer_offset: 0.0,
            gain_decay: None,
            alpha_min: 0.0,
        }
    }
}

/// Weight w(h) = (1 - h/r_c)^4 for 0 <= h < r_c.
#[inline]
pub fn weight(h: f64, rc: f64) -> f64 {
    if (0.0..rc).contains(&h) {
        let s = 1.0 - h / rc;
        let s2 = s * s;
        s2 * s2
    } else {
        0.0
    }
}

/// (C, dv_t) of every bin after one update.
pub type ShearRecord = (Vec<[f64; 3]>, Vec<[f64; 3]>);

/// Per-face state of the adaptive shear force.
#[derive(Clone, Debug)]
pub struct AdaptiveShear {
    pub params: AdaptiveShearParams,
    pub face: Face,
    pub rc: f64,
    /// Force strength per bin (global-frame vector; the normal component stays 0).
    pub c: Vec<[f64; 3]>,
    /// Last tangential velocity error dv_t per bin.
    pub last_dv: Vec<[f64; 3]>,
    /// Last extrapolated velocity per bin.
    pub last_vest: Vec<[f64; 3]>,
    /// Number of updates of C done so far.
    pub updates: usize,
    /// Updates since the gain schedule was (re)started.
    pub gain_step: usize,
    /// (C, dv_t) per bin after each update, oldest first.
    pub history: Vec<ShearRecord>,
    sum: Vec<[[f64; 3]; 2]>,
    cnt: Vec<[f64; 2]>,
    steps: usize,
}

impl AdaptiveShear {
    pub fn new(params: AdaptiveShearParams, face: Face, nbins: usize, rc: f64) -> Self {
        Self {
            params,
            face,
            rc,
            c: vec![[0.0; 3]; nbins],
            last_dv: vec![[0.0; 3]; nbins],
            last_vest: vec![[0.0; 3]; nbins],
            updates: 0,
            gain_step: 0,
            history: Vec::new(),
            sum: vec![[[0.0; 3]; 2]; nbins],
            cnt: vec![[0.0; 2]; nbins],
            steps: 0,
        }
    }

    /// Tangential force on a particle at distance h in bin b.
    #[inline]
    pub fn force(&self, b: usize, h: f64) -> [f64; 3] {
        let w = weight(h, self.rc);
        let c = self.c[b];
        [c[0] * w, c[1] * w, c[2] * w]
    }

    /// Accumulate one particle's velocity into the estimation layers.
    #[inline]
    pub fn accumulate_particle(&mut self, b: usize, h: f64, v: [f64; 3]) {
        let l = (h - self.params.layer_offset) / self.params.layer_width;
        if (0.0..2.0).contains(&l) {
            let k = l as usize;
            let s = &mut self.sum[b][k];
            s[0] += v[0];
            s[1] += v[1];
            s[2] += v[2];
            self.cnt[b][k] += 1.0;
        }
    }

    /// Close one step of accumulation; every m steps update C from the targets (one per bin).
    /// Returns true if C was updated.
    pub fn end_step(&mut self, targets: &[[f64; 3]]) -> bool {
        self.steps += 1;
        if self.steps < self.params.m {
            return false;
        }
        let a = self.face.axis();
        let w = self.params.layer_width;
        let h1 = self.params.layer_offset + 0.5 * w;
        let h2 = h1 + w;
        let alpha = self.current_alpha();
        for b in 0..self.c.len() {
            let [n1, n2] = self.cnt[b];
            if n1 < 1.0 || n2 < 1.0 {
                continue;
            }
            for k in 0..3 {
                if k == a {
                    continue;
                }
                let v1 = self.sum[b][0][k] / n1;
                let v2 = self.sum[b][1][k] / n2;
                let vest = v1 - h1 * (v2 - v1) / (h2 - h1);
                let dv = targets[b][k] - vest;
                self.last_vest[b][k] = vest;
                self.last_dv[b][k] = dv;
                self.c[b][k] += alpha * dv;
            }
        }
        self.updates += 1;
        self.gain_step += 1;
        self.history.push((self.c.clone(), self.last_dv.clone()));
        self.reset_accumulators();
        true
    }

    /// Relaxation parameter of the next update.
    pub fn current_alpha(&self) -> f64 {
        match self.params.gain_decay {
            Some(k0) if k0 > 0.0 => {
                (self.params.alpha / (1.0 + self.gain_step as f64 / k0)).max(self.params.alpha_min)
            }
            _ => self.params.alpha,
        }
    }

    /// Restart the adaptive gain schedule (e.g. after a large change of the target).
    pub fn reset_gain(&mut self) {
        self.gain_step = 0;
    }

    pub fn reset_accumulators(&mut self) {
        self.steps = 0;
        self.sum.iter_mut().for_each(|s| *s = [[0.0; 3]; 2]);
        self.cnt.iter_mut().for_each(|c| *c = [0.0; 2]);
    }
}
