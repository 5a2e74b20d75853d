//! Adaptive shear force, Eq. (5): particles within r_c of a face get a tangential force
//! F_t = C_k w(h), w(h) = (1 - h/r_c)^p (paper: p = 4, [`AdaptiveShearParams::weight_power`]);
//! per bin C_{k+1} = C_k + alpha dv_t with dv_t = v_BC - v_est, v_est linearly extrapolated to
//! the face from two near-boundary layers averaged over m steps (the paper's choice,
//! [`Extrapolation::Linear`], optionally with a known curvature term), or quadratically from
//! three layers ([`Extrapolation::Quadratic`]).
//!
//! How the force is spread matters. The stress the fluid carries across a plane at height y
//! above a reflecting face grows from 0 at the face to the bulk value at y = r_c (pairs reaching
//! beyond the face are missing; for the dissipative part of the Table 1 DPD fluid the fraction
//! is 0.25, 0.48, 0.67, 0.81, 0.90 at y = 0.1 ... 0.5), while w = (1 - h)^p hands the fraction
//! 1 - (1 - y)^(p+1) of the wall stress to the particles below y (p = 4: 0.41, 0.67, 0.83,
//! 0.92, 0.97). With p = 4 the forcing layer needs a steeper gradient than the bulk and lags
//! the hydrodynamic profile (Table 1 DPD, Poiseuille at wall shear rate 2.09: the layer [0, 0.5]
//! by 0.07); the linear v_est weights that layer by 1.5, so the bulk profile slips by
//! 0.03-0.07 r_c. p = 3 reduces the lag to 0.02-0.03 (p = 2 overshoots: the layer leads by
//! 0.06), and then the linear extrapolation's own curvature error, v_est - u(0) = +b (y1 y2 -
//! w^2/12) for u = a y - b y^2, about cancels what is left in a body-force channel of width 8.
//! Moving the layers out of the forcing layer (`layer_offset` >= r_c/2, `Quadratic` or
//! `curvature`) makes the bulk profile right but not the forcing layer, at 2-4.5x the noise in
//! dv_t. Numbers and commands: docs/results.md (DPD wall-bounded channel).

use crate::face::Face;
use serde::{Deserialize, Serialize};

/// How v_est is extrapolated to the face from the estimation region
/// [layer_offset, layer_offset + 2 layer_width] (the region is the same for both, so the
/// particle system collects the same particles).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Extrapolation {
    /// The paper's: two layers of width `layer_width`, first-order extrapolation through their
    /// means. Exact for a linear profile; for u = a y - b y^2 it is off by +b (y1 y2 - w^2/12)
    /// (layer centres y1, y2, width w; +0.043 for b = 0.26 and the default layers).
    #[default]
    Linear,
    /// Three layers of width 2 layer_width / 3, the parabola through their means evaluated at
    /// the face, corrected for averaging over the layers (for a parabola a layer mean exceeds
    /// the centre value by u'' dl^2 / 24). Exact for any quadratic profile; amplifies the
    /// layer noise about 3x (offset 0.5) to 6x (offset 1) more than `Linear`.
    Quadratic,
}

impl Extrapolation {
    pub fn layers(self) -> usize {
        match self {
            Extrapolation::Linear => 2,
            Extrapolation::Quadratic => 3,
        }
    }
}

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
    /// Extrapolation of v_est (default: the paper's linear two-layer one).
    #[serde(default)]
    pub extrapolation: Extrapolation,
    /// Known curvature d²u/dh² of each tangential velocity component (global frame) along the
    /// inward normal h, e.g. -g/nu for a body force g along the face in steady parallel flow.
    /// `Linear` adds (u''/2)(h1 h2 - w^2/12) to v_est, which removes its curvature error; 0
    /// (default) is the paper's plain first-order extrapolation. `Quadratic` ignores it.
    #[serde(default)]
    pub curvature: [f64; 3],
    /// Exponent p >= 1 of the force weight w(h) = (1 - h/r_c)^p (paper: 4). The force
    /// integrates to C r_c / (p + 1) per unit density, so the settled C scales with p + 1.
    #[serde(default = "paper_weight_power")]
    pub weight_power: i32,
}

fn paper_weight_power() -> i32 {
    4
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
            extrapolation: Extrapolation::Linear,
            curvature: [0.0; 3],
            weight_power: 4,
        }
    }
}

impl AdaptiveShearParams {
    /// Whether C follows v_est at all: α > 0, or a gain schedule with α_min > 0. A face that
    /// does not (a zero-overlap interface, whose C the coupler sets) skips the estimate.
    pub fn adapts(&self) -> bool {
        self.alpha != 0.0 || (self.gain_decay.is_some_and(|k0| k0 > 0.0) && self.alpha_min != 0.0)
    }

    /// Tangential stress (force per area) that C stands for on a fluid of uniform density n:
    /// n ∫_0^{r_c} C w(h) dh = n r_c C / (p + 1) (p = 4: n r_c C / 5).
    pub fn stress_per_c(&self, density: f64, rc: f64) -> f64 {
        density * rc / f64::from(self.weight_power + 1)
    }
}

/// The paper's weight w(h) = (1 - h/r_c)^4 for 0 <= h < r_c.
#[inline]
pub fn weight(h: f64, rc: f64) -> f64 {
    weight_pow(h, rc, 4)
}

/// Weight w(h) = (1 - h/r_c)^p for 0 <= h < r_c.
#[inline]
pub fn weight_pow(h: f64, rc: f64, p: i32) -> f64 {
    if (0.0..rc).contains(&h) {
        let x = 1.0 - h / rc;
        // the products of `powi` (square-and-multiply) for the usual powers, without its call
        match p {
            1 => x,
            2 => x * x,
            3 => x * (x * x),
            4 => (x * x) * (x * x),
            _ => x.powi(p),
        }
    } else {
        0.0
    }
}

/// (C, dv_t) of every bin after one update.
pub type ShearRecord = (Vec<[f64; 3]>, Vec<[f64; 3]>);

/// Per-face state of the adaptive shear force.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    /// Bins that take C from another bin instead of adapting their own: the end bin of a wall
    /// at a singular corner (another wall with a different velocity), whose target cannot be
    /// reached (docs/boundaries.md).
    pub follow: Vec<Option<usize>>,
    sum: Vec<[[f64; 3]; 3]>,
    cnt: Vec<[f64; 3]>,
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
            follow: vec![None; nbins],
            sum: vec![[[0.0; 3]; 3]; nbins],
            cnt: vec![[0.0; 3]; nbins],
            steps: 0,
        }
    }

    /// Tangential force on a particle at distance h in bin b.
    #[inline]
    pub fn force(&self, b: usize, h: f64) -> [f64; 3] {
        let w = weight_pow(h, self.rc, self.params.weight_power);
        let c = self.c[b];
        [c[0] * w, c[1] * w, c[2] * w]
    }

    /// Accumulate one particle's velocity into the estimation layers.
    #[inline]
    pub fn accumulate_particle(&mut self, b: usize, h: f64, v: [f64; 3]) {
        let nl = self.params.extrapolation.layers();
        let l = (h - self.params.layer_offset) / self.layer_thickness();
        if (0.0..nl as f64).contains(&l) {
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
        let nl = self.params.extrapolation.layers();
        let w = self.layer_thickness();
        let h1 = self.params.layer_offset + 0.5 * w;
        let h2 = h1 + w;
        let alpha = self.current_alpha();
        for b in 0..self.c.len() {
            let n = self.cnt[b];
            if n[..nl].iter().any(|&c| c < 1.0) {
                continue;
            }
            for k in 0..3 {
                if k == a {
                    continue;
                }
                let v1 = self.sum[b][0][k] / n[0];
                let v2 = self.sum[b][1][k] / n[1];
                let vest = match self.params.extrapolation {
                    Extrapolation::Linear => {
                        v1 - h1 * (v2 - v1) / (h2 - h1)
                            + 0.5 * self.params.curvature[k] * (h1 * h2 - w * w / 12.0)
                    }
                    Extrapolation::Quadratic => {
                        let v3 = self.sum[b][2][k] / n[2];
                        let h3 = h2 + w;
                        // Lagrange weights at h = 0 of the nodes h1, h2, h3
                        let l1 = h2 * h3 / ((h1 - h2) * (h1 - h3));
                        let l2 = h1 * h3 / ((h2 - h1) * (h2 - h3));
                        let l3 = h1 * h2 / ((h3 - h1) * (h3 - h2));
                        // layer means = centre values + u'' w^2/24, u'' = (v1 - 2 v2 + v3)/w^2
                        l1 * v1 + l2 * v2 + l3 * v3 - (v1 - 2.0 * v2 + v3) / 24.0
                    }
                };
                let dv = targets[b][k] - vest;
                self.last_vest[b][k] = vest;
                self.last_dv[b][k] = dv;
                if self.follow[b].is_none() {
                    self.c[b][k] += alpha * dv;
                }
            }
        }
        for b in 0..self.c.len() {
            if let Some(j) = self.follow[b] {
                self.c[b] = self.c[j];
            }
        }
        self.updates += 1;
        self.gain_step += 1;
        self.history.push((self.c.clone(), self.last_dv.clone()));
        self.reset_accumulators();
        true
    }

    /// Thickness of one estimation layer: `layer_width` (linear) or 2 `layer_width` / 3
    /// (quadratic), so that the layers always cover [offset, offset + 2 layer_width].
    pub fn layer_thickness(&self) -> f64 {
        2.0 * self.params.layer_width / self.params.extrapolation.layers() as f64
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
        self.sum.iter_mut().for_each(|s| *s = [[0.0; 3]; 3]);
        self.cnt.iter_mut().for_each(|c| *c = [0.0; 3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feed a profile u(h) sampled uniformly in h; return v_est after one update.
    fn vest_of(params: AdaptiveShearParams, u: impl Fn(f64) -> f64) -> f64 {
        let mut sh = AdaptiveShear::new(AdaptiveShearParams { m: 1, ..params }, Face::YLo, 1, 1.0);
        let top = params.layer_offset + 2.0 * params.layer_width;
        // midpoints of n equal slices of the estimation region (n divisible by 2 and 3)
        let n = 600_000;
        for i in 0..n {
            let h = params.layer_offset + (i as f64 + 0.5) / n as f64 * (top - params.layer_offset);
            sh.accumulate_particle(0, h, [u(h), 0.0, 0.0]);
        }
        assert!(sh.end_step(&[[0.0; 3]]));
        sh.last_vest[0][0]
    }

    #[test]
    fn linear_is_exact_for_lines_and_off_by_b_y1_y2_for_parabolas() {
        let p = AdaptiveShearParams::default();
        assert!((vest_of(p, |h| 0.3 + 2.0 * h) - 0.3).abs() < 1e-9);
        // u = a h - b h^2: layer means are centre values - b w^2/12, v_est = b (y1 y2 - w^2/12)
        let b = 0.26;
        let v = vest_of(p, |h| 2.0 * h - b * h * h);
        let want = b * (0.25 * 0.75 - 0.25 / 12.0);
        assert!((v - want).abs() < 1e-6, "{v} vs {want}");
    }

    #[test]
    fn linear_with_known_curvature_is_exact_for_parabolas() {
        let b = 0.26;
        for (off, w) in [(0.0, 0.5), (0.5, 0.5), (0.5, 1.0)] {
            let p = AdaptiveShearParams {
                layer_offset: off,
                layer_width: w,
                curvature: [-2.0 * b, 0.0, 0.0],
                ..AdaptiveShearParams::default()
            };
            let v = vest_of(p, |h| 0.1 + 2.0 * h - b * h * h);
            assert!((v - 0.1).abs() < 1e-6, "offset {off} width {w}: {v}");
        }
    }

    /// The unrolled powers give the bits of `powi` with an exponent known only at run time
    /// (as the case's `weight_power` is; a constant exponent may be folded differently), so the
    /// trajectories do not change.
    #[test]
    fn weight_pow_matches_powi_bit_for_bit() {
        for p in 0..7 {
            for k in 0..1000 {
                let h = k as f64 * 0.00123;
                let want = (1.0 - h / 1.3).powi(std::hint::black_box(p));
                assert_eq!(
                    weight_pow(h, 1.3, p).to_bits(),
                    want.to_bits(),
                    "p {p}, h {h}"
                );
            }
        }
    }

    #[test]
    fn weight_power_sets_the_force_profile() {
        let mut sh = AdaptiveShear::new(AdaptiveShearParams::default(), Face::YLo, 1, 1.0);
        sh.c[0] = [2.0, 0.0, 0.0];
        assert!((sh.force(0, 0.5)[0] - 2.0 * 0.0625).abs() < 1e-12);
        sh.params.weight_power = 3;
        assert!((sh.force(0, 0.5)[0] - 2.0 * 0.125).abs() < 1e-12);
        assert_eq!(sh.force(0, 1.0)[0], 0.0);
    }

    #[test]
    fn quadratic_is_exact_for_parabolas() {
        for off in [0.0, 1.0] {
            let p = AdaptiveShearParams {
                extrapolation: Extrapolation::Quadratic,
                layer_offset: off,
                layer_width: 1.0,
                ..AdaptiveShearParams::default()
            };
            let v = vest_of(p, |h| 0.1 + 2.0 * h - 0.26 * h * h);
            assert!((v - 0.1).abs() < 1e-6, "offset {off}: {v}");
            assert!((vest_of(p, |h| -0.4 + 0.6 * h) + 0.4).abs() < 1e-6);
        }
    }
}
