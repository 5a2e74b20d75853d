//! Acceleration of the Schwarz fixed point (`schedule.acceleration`).
//!
//! One sweep of the Schwarz iteration (every region once, in `schedule.order`) is a fixed-point
//! map g ← H(g) of the values of the *lagged* exchanges: those whose source advances after
//! their receiver in the sweep (all of them in `concurrent` mode), i.e. the values that carry
//! one sweep's result into the next. With the residual r_k = H(g_k) − g_k (case units, all
//! lagged exchanges' points concatenated) the update is g_{k+1} = g_k + ω_k r_k, where plain
//! relaxation keeps ω_k = ω (`schedule.relaxation`) and Aitken's Δ² rule (Irons & Tuck 1969;
//! Küttler & Wall 2008, Eq. 44) sets
//!
//!   ω_k = −ω_{k−1} · r_{k−1}·(r_k − r_{k−1}) / |r_k − r_{k−1}|²,
//!
//! the secant estimate of 1/(1 − λ) for the dominant eigenvalue λ of the sweep. The exchanges
//! the sweep itself feeds forward keep plain relaxation. A particle sample's noise makes
//! r_k − r_{k−1} noise-dominated near convergence, where the secant estimates nothing: the rule
//! is applied only while the RMS residual exceeds [`NOISE_MARGIN`] times the measured noise of
//! the previous exchange (always in a noise-free case), else ω = ω and the history restarts.

use serde::{Deserialize, Serialize};

/// |ω| is kept below this (a secant through a nearly converged residual).
const OMEGA_MAX: f64 = 1e3;
/// Aitken acts while RMS(r) / U > this × the noise / U of the previous exchange.
pub const NOISE_MARGIN: f64 = 10.0;

/// Aitken state of the lagged exchanges.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Aitken {
    /// The previous sweep's residual and the ω it was applied with.
    last: Option<(Vec<f64>, f64)>,
}

impl Aitken {
    /// ω for this sweep from its residual `r` (`omega0`: plain relaxation, used on the first
    /// sweep and whenever `active` is false, which also restarts the history).
    pub fn omega(&mut self, r: &[f64], omega0: f64, active: bool) -> f64 {
        if !active {
            self.last = None;
            return omega0;
        }
        let omega = match &self.last {
            Some((r0, w0)) if r0.len() == r.len() => {
                let (mut num, mut den) = (0.0, 0.0);
                for (a, b) in r0.iter().zip(r) {
                    let d = b - a;
                    num += a * d;
                    den += d * d;
                }
                let w = -w0 * num / den;
                if den > 0.0 && w.is_finite() {
                    w.clamp(-OMEGA_MAX, OMEGA_MAX)
                } else {
                    *w0
                }
            }
            _ => omega0,
        };
        self.last = Some((r.to_vec(), omega));
        omega
    }

    /// Forget the history (a phase change alters the map H).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

/// RMS of a residual.
pub fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        return 0.0;
    }
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear fixed point g ← λ g + c with λ = 0.99 (the slow Schwarz mode of a diffusion-
    /// limited channel) converges like 0.99^k under plain iteration; Aitken's secant is exact
    /// for one mode, so two steps after the first it is at the fixed point c / (1 − λ) to
    /// rounding.
    #[test]
    fn one_linear_mode_converges_in_two_secant_steps() {
        let (lam, c) = (0.99, [0.5, -0.25, 1.0]);
        let mut a = Aitken::default();
        let mut g = [0.0; 3];
        for _ in 0..3 {
            let r: Vec<f64> = g.iter().zip(&c).map(|(x, c)| lam * x + c - x).collect();
            let w = a.omega(&r, 1.0, true);
            g.iter_mut().zip(&r).for_each(|(x, d)| *x += w * d);
        }
        for (x, c) in g.iter().zip(&c) {
            assert!(
                (x - c / (1.0 - lam)).abs() < 1e-9,
                "{x} vs {}",
                c / (1.0 - lam)
            );
        }
    }

    #[test]
    fn inactive_or_converged_sweeps_use_the_plain_relaxation() {
        let mut a = Aitken::default();
        assert_eq!(a.omega(&[1.0], 0.7, true), 0.7, "first sweep");
        assert_eq!(a.omega(&[1.0], 0.7, true), 0.7, "r unchanged: no secant");
        assert_eq!(a.omega(&[0.5], 0.7, false), 0.7, "too noisy");
        assert_eq!(a.omega(&[0.25], 0.7, true), 0.7, "history restarted");
    }
}
