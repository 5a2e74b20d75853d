//! Whether a zero-overlap interface has settled: the window-to-window scatter of its velocity
//! jump against the jump's own standard error.
//!
//! The integral control τ_{k+1} = τ_k + β Δv_k with loop gain κ (the fraction of a window's
//! jump that one update removes) gives window jumps Δv_k = n_k − (κ/β)(τ_k − τ*), with n_k the
//! sampling noise of the window (variance σ_k²), and a stationary
//! Var(Δv) = 2σ²/(2 − κ): at most 2σ² for a loop that does not overshoot (κ ≤ 1), growing
//! without bound as κ → 2, where the loop goes unstable (and a limit cycle held by the
//! thermostat takes over). A mean jump left by an unfinished control adds to the same sum.
//! The interface is settled when
//!
//!   r² = mean(Δv_k²) / mean(σ_k²) ≤ 2 χ²_{n,p} / n,
//!
//! the upper p = 0.999 quantile of r² for a loop at κ = 1, with n = m (1 − ρ₁)/(1 + ρ₁)
//! effective windows of m windows whose jumps have lag-1 correlation ρ₁ > 0.

use crate::statistics::{chi2_quantile, lag1_correlation};

/// Fewest windows judged: fewer give no verdict.
pub const MIN_WINDOWS: usize = 4;

/// Standard normal quantile of the test's p = 0.999.
const Z: f64 = 3.09;

/// The test of one interface over the windows of a phase.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Settling {
    /// r = √(mean(Δv_k²) / mean(σ_k²)): the jump's scatter in units of its standard error.
    pub scatter: f64,
    /// The largest r of a settled loop, √(2 χ²_{n,p}/n).
    pub bound: f64,
    /// Windows judged.
    pub windows: usize,
    /// r ≤ bound.
    pub settled: bool,
}

/// The test of window jumps `jump` with standard errors `se` (same length); None with fewer
/// than [`MIN_WINDOWS`] windows or no error to compare with.
pub fn settling(jump: &[f64], se: &[f64]) -> Option<Settling> {
    let m = jump.len().min(se.len());
    if m < MIN_WINDOWS {
        return None;
    }
    let (jump, se) = (&jump[..m], &se[..m]);
    let noise = se.iter().map(|s| s * s).sum::<f64>() / m as f64;
    if noise.is_nan() || noise <= 0.0 {
        return None;
    }
    let r2 = jump.iter().map(|j| j * j).sum::<f64>() / m as f64 / noise;
    let rho = lag1_correlation(jump).unwrap_or(0.0).clamp(0.0, 0.9);
    let n = (m as f64 * (1.0 - rho) / (1.0 + rho)).max(1.0);
    let bound = (2.0 * chi2_quantile(n, Z) / n).sqrt();
    let scatter = r2.sqrt();
    Some(Settling {
        scatter,
        bound,
        windows: m,
        settled: scatter <= bound,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statistics::tests::noise;

    /// Jumps of the integral loop of the module doc at loop gain `kappa`, unit noise, from
    /// the steady stress.
    fn loop_jumps(kappa: f64, windows: u64, seed: u64) -> Vec<f64> {
        let mut e = 0.0; // (κ/β)(τ_k − τ*)
        (0..windows)
            .map(|k| {
                let j = noise(seed * 1_000_003 + k) - e;
                e += kappa * j;
                j
            })
            .collect()
    }

    #[test]
    fn a_loop_that_does_not_overshoot_is_settled() {
        // κ ≤ 1: r² ≤ 2 on average; the 0.999 bound rejects at most ~0.1% of such runs, so
        // none of 200 seeds at 20 windows may fail (expected failures 0.2 at κ = 1)
        for kappa in [0.1, 0.5, 1.0] {
            let fails = (0..200)
                .filter(|&s| {
                    let j = loop_jumps(kappa, 20, s);
                    !settling(&j, &[1.0; 20]).expect("20 windows").settled
                })
                .count();
            assert!(
                fails <= 1,
                "κ = {kappa}: {fails} of 200 runs called unsettled"
            );
        }
    }

    #[test]
    fn a_loop_near_its_stability_limit_or_beyond_is_not() {
        // κ = 1.9: stationary Var = 2/(2 − κ) = 20, r ≈ 4.5 against a bound of ~2.1 at 20
        // windows; started from the steady stress the variance builds up within the 20
        // windows, and a simulation of this loop (200 seeds) calls 90% of the runs unsettled:
        // of 50, 45 ± 2.1, so at least 38 (3 σ); a limit cycle of ±5 σ (the one measured at
        // gain 1.5, docs/stability.md) always
        let fails = (0..50)
            .filter(|&s| {
                !settling(&loop_jumps(1.9, 20, s), &[1.0; 20])
                    .expect("20")
                    .settled
            })
            .count();
        assert!(
            fails >= 38,
            "κ = 1.9: only {fails} of 50 runs called unsettled"
        );
        let cycle: Vec<f64> = (0..20)
            .map(|k| if k % 2 == 0 { 5.0 } else { -5.0 })
            .collect();
        assert!(!settling(&cycle, &[1.0; 20]).expect("20").settled);
        // a constant offset of 3 σ left by an unfinished control
        let offset: Vec<f64> = (0..20).map(|k| 3.0 + noise(k)).collect();
        assert!(!settling(&offset, &[1.0; 20]).expect("20").settled);
    }

    #[test]
    fn too_few_windows_or_no_error_give_no_verdict() {
        assert!(settling(&[1.0, 2.0, 3.0], &[1.0; 3]).is_none());
        assert!(settling(&[1.0; 8], &[0.0; 8]).is_none());
    }
}
