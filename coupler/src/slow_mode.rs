//! The slow Schwarz mode of a coupled particle run.
//!
//! Every exchange passes a particle-sampled boundary value with its sampling noise to the
//! neighbour, and the coupled system answers with its slowest relaxation: for a channel the
//! lowest diffusive mode of the whole channel, relaxation time τ_s ≈ H²/(π²ν). The exchanged
//! values therefore carry, besides the window-to-window noise of Eqs. (1)–(2), a component that
//! wanders with some sd σ_s and correlation time τ_s, modelled here as an Ornstein–Uhlenbeck
//! process. An average over a time T of a flow whose boundary values keep following the
//! windows (`boundary_values = "window"`) keeps of it the standard error
//! σ_s √(2x (1 − x (1 − e^(−1/x)))), x = τ_s/T ([`averaged_fraction`]); with running averages as
//! boundary values the mode stays near its state at the start of averaging (σ_s).
//!
//! σ_s comes from the windows before the averaging phase ([`slow_mode_sd`]), τ_s from the
//! start-up of the same history ([`relaxation_windows`]): the coupled system is linear in the
//! velocities, so the deterministic approach to the steady state decays with the same slowest
//! rate that relaxes the noise-driven wandering.

use crate::statistics::{mean, successive_variance};
use std::collections::VecDeque;

/// Windows kept per boundary for [`slow_mode_sd`].
pub const LONG_HISTORY: usize = 2000;

/// Standard deviation of the slowly wandering part of a boundary's window history (oldest
/// first), from its newer half (the older half may still hold the start-up): per point and
/// component, the variance of the residuals about a straight line fitted over that half (the
/// start-up's remaining decay, to first order) minus their successive-difference (fast)
/// variance; the larger component per point, RMS over the points. With x_k = s_k + e_k, e
/// independent from window to window and s correlated over τ_s windows, this is the part of the
/// variance of s that varies faster than the line: all of it for L ≫ τ_s windows, roughly
/// 1 − 6τ_s/L of it for L > 6τ_s, and much less for a half-history shorter than that (then a
/// lower bound). None with fewer than 40 windows.
pub fn slow_mode_sd(history: &VecDeque<Vec<[f64; 2]>>) -> Option<f64> {
    if history.len() < 40 {
        return None;
    }
    let n = history.len() / 2;
    let recent: Vec<&Vec<[f64; 2]>> = history.iter().skip(history.len() - n).collect();
    let npts = recent[0].len();
    let tm = (n - 1) as f64 / 2.0;
    let stt: f64 = (0..n).map(|k| (k as f64 - tm).powi(2)).sum();
    let mut acc = 0.0;
    for i in 0..npts {
        let mut excess: f64 = 0.0;
        for c in 0..2 {
            let x: Vec<f64> = recent
                .iter()
                .map(|w| w.get(i).map_or(0.0, |p| p[c]))
                .collect();
            let m = mean(&x);
            let slope = x
                .iter()
                .enumerate()
                .map(|(k, v)| (k as f64 - tm) * (v - m))
                .sum::<f64>()
                / stt;
            let r: Vec<f64> = x
                .iter()
                .enumerate()
                .map(|(k, v)| v - m - slope * (k as f64 - tm))
                .collect();
            let tot = r.iter().map(|v| v * v).sum::<f64>() / (n - 2) as f64;
            let fast = successive_variance(&r).unwrap_or(0.0);
            excess = excess.max(tot - fast);
        }
        acc += excess.max(0.0);
    }
    Some((acc / npts.max(1) as f64).sqrt())
}

/// The slow mode of a run from its boundaries' (σ_s, τ_s) pairs: the σ_s of the boundary where
/// it is largest, with that boundary's τ_s, or, when its start-up shows no decay
/// ([`relaxation_windows`] None), the largest τ_s found at another boundary: the slowest mode is
/// one mode of the whole coupled system, seen at every boundary, and the largest τ_s is the
/// conservative choice (it keeps more of the mode in the average). None without boundaries.
pub fn strongest_mode(per: &[(f64, Option<f64>)]) -> Option<(f64, Option<f64>)> {
    let (sd, tau) = per
        .iter()
        .copied()
        .reduce(|a, b| if b.0 > a.0 { b } else { a })?;
    Some((
        sd,
        tau.or_else(|| per.iter().filter_map(|p| p.1).reduce(f64::max)),
    ))
}

/// Relaxation time, in windows, of the slowest mode of a boundary's window history (oldest
/// first, from the first window of the run): the start-up's decay towards the steady state.
/// The history is projected on its start-up deviation (the mean of its first n/40 windows minus
/// the mean of its newer half), d_k; from the first window where d (smoothed over 5 windows)
/// has fallen to 0.6 of its start, past the faster modes, d_k = A e^(−k/τ) + c is fitted by
/// least squares (τ on a logarithmic grid, A and c linear). None without a start-up (its
/// deviation below 5 sd of the newer half's values), with fewer than 40 windows, or when the
/// fit does not see a decay: τ at the end of the grid, A ≤ 0, or a fit range shorter than 2τ.
pub fn relaxation_windows(history: &VecDeque<Vec<[f64; 2]>>) -> Option<f64> {
    let n = history.len();
    if n < 40 {
        return None;
    }
    let npts = history[0].len();
    let half = n / 2;
    let k0 = (n / 40).max(2);
    let value = |w: &Vec<[f64; 2]>, j: usize| w.get(j / 2).map_or(0.0, |p| p[j % 2]);
    let mut fin = vec![0.0; 2 * npts];
    let mut dir = vec![0.0; 2 * npts];
    for (k, w) in history.iter().enumerate() {
        for j in 0..2 * npts {
            if k >= n - half {
                fin[j] += value(w, j) / half as f64;
            }
            if k < k0 {
                dir[j] += value(w, j) / k0 as f64;
            }
        }
    }
    dir.iter_mut().zip(&fin).for_each(|(d, f)| *d -= f);
    let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
    if norm == 0.0 {
        return None;
    }
    let d: Vec<f64> = history
        .iter()
        .map(|w| {
            (0..2 * npts)
                .map(|j| (value(w, j) - fin[j]) * dir[j])
                .sum::<f64>()
                / norm
        })
        .collect();
    let tail = &d[n - half..];
    let sd_tail = (tail.iter().map(|x| x * x).sum::<f64>() / (half - 1) as f64).sqrt();
    if norm < 5.0 * sd_tail {
        return None;
    }
    let smooth = |k: usize| {
        let (a, b) = (k.saturating_sub(2), (k + 3).min(n));
        d[a..b].iter().sum::<f64>() / (b - a) as f64
    };
    let start = (0..n).find(|&k| smooth(k) <= 0.6 * norm)?;
    let ys = &d[start..];
    let m = ys.len() as f64;
    let grid = 400;
    let (lo, hi) = (1.0f64, 4.0 * n as f64);
    let mut best: Option<(f64, f64, f64, usize)> = None; // (sse, tau, A, grid index)
    for g in 0..grid {
        let tau = lo * (hi / lo).powf(g as f64 / (grid - 1) as f64);
        let e: Vec<f64> = (0..ys.len()).map(|k| (-(k as f64) / tau).exp()).collect();
        let (se, see) = (e.iter().sum::<f64>(), e.iter().map(|x| x * x).sum::<f64>());
        let (sy, sey) = (
            ys.iter().sum::<f64>(),
            e.iter().zip(ys).map(|(a, b)| a * b).sum::<f64>(),
        );
        let det = m * see - se * se;
        if det <= 0.0 {
            continue;
        }
        let a = (m * sey - se * sy) / det;
        let c = (sy - a * se) / m;
        let sse: f64 = e.iter().zip(ys).map(|(x, y)| (y - a * x - c).powi(2)).sum();
        if best.is_none_or(|b| sse < b.0) {
            best = Some((sse, tau, a, g));
        }
    }
    let (_, tau, a, g) = best?;
    (g > 0 && g + 1 < grid && a > 0.0 && m >= 2.0 * tau).then_some(tau)
}

/// Standard error of the mean over a time T of an Ornstein–Uhlenbeck process, relative to its
/// sd: √(2x (1 − x (1 − e^(−1/x)))), x = τ/T (1 for T ≪ τ, √(2τ/T) for T ≫ τ).
pub fn averaged_fraction(x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    (2.0 * x * (1.0 - x * (1.0 - (-1.0 / x).exp())))
        .max(0.0)
        .sqrt()
        .min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statistics::tests::ar1;

    #[test]
    fn slow_mode_sd_separates_a_wandering_mean_from_window_noise() {
        // window noise of sd 2 on top of an AR(1) mode of sd 1 and correlation time 50 windows,
        // 4000 windows, a start-up decay in the older half: the newer 2000 about their line
        // keep ≈ 1 − 6·50/2000 = 0.85 of the mode's variance (sd 0.92), the estimate (one
        // realisation of ~20 independent mode values) uncertain by ~√(2/20) ≈ 32% in variance,
        // ~16% in sd; the fast part subtracts to ~1%.
        let rho = (-1.0f64 / 50.0).exp();
        let slow = ar1(1, 4000, rho, 4).remove(0);
        let fast = ar1(1, 4000, 0.0, 5).remove(0);
        let h: VecDeque<Vec<[f64; 2]>> = slow
            .iter()
            .zip(&fast)
            .enumerate()
            .map(|(k, (s, f))| vec![[s + 2.0 * f - 20.0 * (-(k as f64) / 200.0).exp(), 0.0]])
            .collect();
        let sd = slow_mode_sd(&h).unwrap();
        assert!((sd - 0.92).abs() < 0.3, "slow mode sd {sd}");
        // window noise alone: nothing slow (the two variance estimates of 4 differ by ~4/√2000
        // ≈ 0.09, so an excess of 0.36 = sd 0.6 is a 4σ event)
        let white: VecDeque<Vec<[f64; 2]>> = fast.iter().map(|f| vec![[2.0 * f, 0.0]]).collect();
        let sd = slow_mode_sd(&white).unwrap();
        assert!(sd < 0.6, "white noise: {sd}");
        assert!(slow_mode_sd(&white.iter().take(39).cloned().collect()).is_none());
    }

    /// A start-up e^(−k/35) + ½e^(−4k/35) over 5 points (a Couette-like slowest mode and the
    /// next), a common AR(1) mode of sd 0.05 relaxing with the same time, window noise 0.05 per
    /// point, 200 windows: the test-sized channel's history, in units of the start-up.
    fn startup(seed: u64, tau: f64, amp: f64) -> VecDeque<Vec<[f64; 2]>> {
        let n = 200;
        let slow = ar1(1, n, (-1.0 / tau).exp(), seed).remove(0);
        let fast = ar1(5, n, 0.0, seed + 100);
        (0..n)
            .map(|k| {
                let t = k as f64;
                let s = amp * (-t / tau).exp() + 0.5 * amp * (-4.0 * t / tau).exp();
                (0..5)
                    .map(|i| {
                        [
                            2.0 - s + 0.05 * slow[k] + 0.05 * fast[i][k],
                            0.01 * fast[i][k],
                        ]
                    })
                    .collect()
            })
            .collect()
    }

    /// Over 16 seeds of this model the fit gave 31.7 windows on average (−10%: what is left of
    /// the faster mode after the 0.6 start pulls it down) with an sd of 6.7 (21%, the
    /// wandering mode on the tail): the mean must be within 15% of 35 (bias plus 3 sd of the
    /// mean), each seed within a factor 2 (≥ 2 sd from the mean: a fit gone wrong, not scatter).
    #[test]
    fn relaxation_time_of_a_startup() {
        let taus: Vec<f64> = (1..=16)
            .map(|seed| relaxation_windows(&startup(seed, 35.0, 1.0)).expect("a start-up"))
            .collect();
        let mean = taus.iter().sum::<f64>() / taus.len() as f64;
        assert!(
            (mean / 35.0 - 1.0).abs() < 0.15,
            "mean {mean} windows, not 35"
        );
        for t in &taus {
            assert!(
                t / 35.0 < 2.0 && 35.0 / t < 2.0,
                "{t} windows, not 35: {taus:?}"
            );
        }
        // no start-up: only the noise and the wandering mode
        assert!(relaxation_windows(&startup(1, 35.0, 0.0)).is_none());
        // a start-up that has not decayed within the history
        assert!(relaxation_windows(&startup(1, 400.0, 1.0)).is_none());
    }

    #[test]
    fn averaged_fraction_limits() {
        assert!((averaged_fraction(100.0) - 1.0).abs() < 0.01);
        let x = 0.01;
        assert!((averaged_fraction(x) / (2.0 * x).sqrt() - 1.0).abs() < 0.01);
        // x = 0.176 (τ_s 17.6 over T 100): √0.290
        assert!((averaged_fraction(0.176) - 0.290f64.sqrt()).abs() < 0.005);
        assert_eq!(averaged_fraction(0.0), 0.0);
    }

    #[test]
    fn strongest_mode_takes_the_largest_sd_and_a_relaxation_time_from_elsewhere() {
        assert_eq!(strongest_mode(&[]), None);
        // the largest sd with its own time
        let per = [(0.1, Some(40.0)), (0.2, Some(30.0)), (0.15, Some(90.0))];
        assert_eq!(strongest_mode(&per), Some((0.2, Some(30.0))));
        // its start-up shows no decay: the largest time found at the other boundaries
        let per = [
            (0.13, None),
            (0.15, None),
            (0.12, Some(86.0)),
            (0.1, Some(40.0)),
        ];
        assert_eq!(strongest_mode(&per), Some((0.15, Some(86.0))));
        // none anywhere
        assert_eq!(
            strongest_mode(&[(0.1, None), (0.2, None)]),
            Some((0.2, None))
        );
    }
}
