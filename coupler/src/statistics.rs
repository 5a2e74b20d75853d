//! Pure estimators of the statistical error of velocities extracted from particles (paper
//! Eqs. 1–2), each written once; the state they are applied to is kept by
//! [`crate::tracker::Tracker`] and [`crate::window_series::WindowSeries`].
//!
//! Eq. (1): M_v = k_BT / (v̄² ρ V E_v²) independent samples give relative error E_v; with
//! samples taken every step and correlated over τ_v, Eq. (2) asks for M_v^c = 2 τ_v/δt · M_v.
//! A sample record carries the single-particle variance s² (≈ k_BT/m) and the number of particle
//! samples N = ρ V · steps, so the expected standard error of a cell mean is
//! se = √(s² · 2τ_v/δt / N) and E_v = se / |v̄|.
//!
//! The measured counterpart is the scatter of the same boundary value from one exchange window
//! to the next while the flow is steady (windows that are not accumulated).

use proto::payload::SampleRecord;

/// Block-drift test of one boundary's window history (oldest first): with m₁, m₂ the means of
/// the two last blocks of `window` windows at every point and component, and σ² the
/// successive-difference scatter of those 2·`window` windows, returns (R, S): the RMS over the
/// points of m₂ − m₁ and of its standard error √(2σ²/window). A steady boundary has R ≈ S; a
/// drift δ common to the points gives R² ≈ δ² + S². None with fewer than 2·`window` windows.
pub fn block_drift<'a>(
    history: impl ExactSizeIterator<Item = &'a Vec<[f64; 2]>>,
    window: usize,
) -> Option<(f64, f64)> {
    let n = history.len();
    if window < 2 || n < 2 * window {
        return None;
    }
    let recent: Vec<&Vec<[f64; 2]>> = history.skip(n - 2 * window).collect();
    let npts = recent[0].len();
    let (mut r2, mut s2, mut cnt) = (0.0, 0.0, 0.0);
    for i in 0..npts {
        for c in 0..2 {
            let x: Vec<f64> = recent
                .iter()
                .map(|w| w.get(i).map_or(0.0, |p| p[c]))
                .collect();
            let m1 = mean(&x[..window]);
            let m2 = mean(&x[window..]);
            let var = successive_variance(&x).unwrap_or(0.0);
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

/// Blocks of the batch-means standard error of an averaged value ([`batch_se`]).
pub const BLOCKS: usize = 4;

/// Mean of `xs`: Σ x_k / n (NaN when empty).
pub fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Lag-1 autocorrelation of `xs` about their mean: ρ₁ = Σ (x_k − x̄)(x_{k+1} − x̄) / Σ (x_k − x̄)².
/// None with fewer than 3 values or no variation.
pub fn lag1_correlation(xs: &[f64]) -> Option<f64> {
    if xs.len() < 3 {
        return None;
    }
    let m = mean(xs);
    let ss: f64 = xs.iter().map(|x| (x - m).powi(2)).sum();
    if ss <= 0.0 {
        return None;
    }
    let c: f64 = xs.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
    Some(c / ss)
}

/// Upper quantile of the χ² distribution with `n` degrees of freedom (n > 0, not necessarily
/// whole) at the standard normal quantile `z` (3.09 for p = 0.999), by Wilson and Hilferty
/// (1931): χ²_{n,p} ≈ n (1 − 2/(9n) + z √(2/(9n)))³.
pub fn chi2_quantile(n: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * n);
    n * (1.0 - a + z * a.sqrt()).powi(3)
}

/// Successive-difference (von Neumann) variance of `xs`: σ² = Σ (x_{k+1} − x_k)² / (2 (n − 1)).
/// A slow drift or a slowly wandering component cancels to first order, so this is the
/// variance of the fast (sample-to-sample) part alone. None with fewer than 2 values.
pub fn successive_variance(xs: &[f64]) -> Option<f64> {
    let n = xs.len();
    if n < 2 {
        return None;
    }
    let d2: f64 = xs.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
    Some(d2 / (2.0 * (n - 1) as f64))
}

/// Standard error of the mean of `xs` as if the values were independent, from their
/// [`successive_variance`] σ²: √(σ²/n), the error of the window-to-window noise alone. None
/// with fewer than 3 values.
pub fn successive_se(xs: &[f64]) -> Option<f64> {
    let n = xs.len();
    if n < 3 {
        return None;
    }
    Some((successive_variance(xs)? / n as f64).sqrt())
}

/// Batch-means standard error of the mean of `xs`: the last `blocks` · ⌊n/blocks⌋ values in
/// `blocks` consecutive blocks of equal length, se² = Σ_b (m_b − m̄)² / (blocks (blocks − 1)).
/// Correlations shorter than a block are included (unlike [`successive_se`]); with few blocks
/// the estimate itself is uncertain (blocks − 1 degrees of freedom). None with fewer than two
/// values per block.
pub fn batch_se(xs: &[f64], blocks: usize) -> Option<f64> {
    let b = xs.len() / blocks.max(1);
    if blocks < 2 || b < 2 {
        return None;
    }
    let used = &xs[xs.len() - blocks * b..];
    let means: Vec<f64> = used.chunks(b).map(mean).collect();
    let m = mean(&means);
    let ss: f64 = means.iter().map(|x| (x - m).powi(2)).sum();
    Some((ss / (blocks * (blocks - 1)) as f64).sqrt())
}

/// The values of one sampling window alone, from the records a particle region sent after it
/// (`now`: steps averaged, records) and after the window before (`prev`) when the samples were
/// accumulated over both: u and v weighted by the particle counts, the density by the steps.
/// Without `prev`, or when `now` averages no more steps than `prev` (a new window), `now`
/// itself. Variances are left as sent (those of the running average).
pub fn window_values(
    prev: Option<(u64, &[SampleRecord])>,
    now: (u64, &[SampleRecord]),
) -> Vec<SampleRecord> {
    let (w1, r1) = now;
    let Some((w0, r0)) = prev.filter(|(w0, r0)| *w0 < w1 && r0.len() == r1.len()) else {
        return r1.to_vec();
    };
    let dw = (w1 - w0) as f64;
    r1.iter()
        .zip(r0)
        .map(|(a, b)| {
            let dc = a.count - b.count;
            let mut s = *a;
            if dc > 0.0 {
                s.u = (a.u * a.count - b.u * b.count) / dc;
                s.v = (a.v * a.count - b.v * b.count) / dc;
            }
            s.count = dc.max(0.0);
            s.density = (a.density * w1 as f64 - b.density * w0 as f64) / dw;
            s
        })
        .collect()
}

/// Standard errors of a particle-sampled point's average over a phase, from its window series.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AveragedError {
    /// Windows in the series.
    pub windows: usize,
    /// Of the mean number density, from the window-to-window scatter ([`successive_se`]).
    pub density: Option<f64>,
    /// Of the mean velocity (larger of u and v) as if the windows were independent
    /// ([`successive_se`]).
    pub window: Option<f64>,
    /// Of the mean velocity (larger of u and v) from [`BLOCKS`] block means ([`batch_se`]):
    /// includes what is correlated from window to window, such as the slow Schwarz mode.
    pub batch: Option<f64>,
}

/// [`AveragedError`] of a point from its window records (None for continuum values).
pub fn averaged_error(series: &[SampleRecord]) -> Option<AveragedError> {
    if series.is_empty() || series.iter().any(|r| r.count <= 0.0) {
        return None;
    }
    let col = |f: fn(&SampleRecord) -> f64| series.iter().map(f).collect::<Vec<f64>>();
    let (u, v, d) = (col(|r| r.u), col(|r| r.v), col(|r| r.density));
    let both = |f: &dyn Fn(&[f64]) -> Option<f64>| match (f(&u), f(&v)) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    Some(AveragedError {
        windows: series.len(),
        density: successive_se(&d),
        window: both(&successive_se),
        batch: both(&|x| batch_se(x, BLOCKS)),
    })
}

/// Correlation factor 2τ_v/δt of Eq. (2) for a particle region of time step `dt` (1 when τ_v
/// is not given).
pub fn correlation_factor(tau_v: Option<f64>, dt: f64) -> f64 {
    match tau_v {
        Some(tv) => (2.0 * tv / dt).max(1.0),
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::collections::VecDeque;

    #[test]
    fn chi2_quantiles_match_the_tables() {
        // χ²_{n,0.999} from the tables (Abramowitz & Stegun 26.8); Wilson–Hilferty is within
        // 1.5% from n = 4 and 0.6% from n = 10
        for (n, table, tol) in [
            (4.0, 18.467, 0.015),
            (10.0, 29.588, 0.006),
            (20.0, 45.315, 0.006),
        ] {
            let q = chi2_quantile(n, 3.09);
            assert!(
                (q / table - 1.0).abs() < tol,
                "n = {n}: {q} against {table}"
            );
        }
    }

    #[test]
    fn lag1_correlation_of_white_and_alternating_series() {
        let white: Vec<f64> = (0..4000).map(noise).collect();
        // white: ρ₁ ~ N(0, 1/n), 4 σ = 0.063
        assert!(lag1_correlation(&white).expect("values").abs() < 0.063);
        let alt: Vec<f64> = (0..100)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!((lag1_correlation(&alt).expect("values") + 1.0).abs() < 0.02);
        assert!(lag1_correlation(&[1.0, 1.0, 1.0]).is_none());
    }

    /// Deterministic noise with zero mean and unit variance (a hash of the index).
    pub(crate) fn noise(k: u64) -> f64 {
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

    /// `reps` series of `n` values of an AR(1) process x_k = ρ x_{k−1} + √(1−ρ²) ε_k (unit
    /// variance, started stationary), `seed` selecting the noise.
    pub(crate) fn ar1(reps: usize, n: usize, rho: f64, seed: u64) -> Vec<Vec<f64>> {
        let c = (1.0 - rho * rho).sqrt();
        (0..reps)
            .map(|r| {
                let base = seed * 1_000_000_007 + (r * n) as u64 * 2;
                let mut x = noise(base);
                (0..n)
                    .map(|k| {
                        if k > 0 {
                            x = rho * x + c * noise(base + 2 * k as u64 + 1);
                        }
                        x
                    })
                    .collect()
            })
            .collect()
    }

    /// Variance of the series means across the replicates, and the mean of se² of an estimator.
    fn compare(series: &[Vec<f64>], se: impl Fn(&[f64]) -> Option<f64>) -> (f64, f64) {
        let m = series.len() as f64;
        let means: Vec<f64> = series
            .iter()
            .map(|s| s.iter().sum::<f64>() / s.len() as f64)
            .collect();
        let mu = means.iter().sum::<f64>() / m;
        let var = means.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / (m - 1.0);
        let se2 = series.iter().map(|s| se(s).unwrap().powi(2)).sum::<f64>() / m;
        (var, se2)
    }

    #[test]
    fn successive_se_predicts_the_scatter_of_independent_window_means() {
        // 2000 series of 20 independent windows (the test-sized averaging phase): the variance
        // of the means across series is 1/20 and known to ±√(2/1999) ≈ 3.2%; the mean of se²
        // averages 2000 estimates of ~25% relative scatter each, ±0.6%. 10% allows 3σ of both.
        let series = ar1(2000, 20, 0.0, 1);
        let (var, se2) = compare(&series, successive_se);
        assert!((var * 20.0 - 1.0).abs() < 0.1, "scatter {var}");
        assert!((se2 / var - 1.0).abs() < 0.1, "se² {se2} vs var {var}");
        // and the batch means estimate the same, with more scatter of their own (3 dof: the mean
        // of 2000 of them ±1.8%)
        let (_, b2) = compare(&series, |x| batch_se(x, BLOCKS));
        assert!((b2 / var - 1.0).abs() < 0.12, "batch se² {b2} vs var {var}");
        assert!(successive_se(&[1.0, 2.0]).is_none());
    }

    #[test]
    fn successive_se_ignores_a_drift_and_batch_se_sees_correlation() {
        // a linear drift of 3 sd over the series barely changes the successive-difference se
        let flat = ar1(1, 400, 0.0, 2).remove(0);
        let drift: Vec<f64> = flat
            .iter()
            .enumerate()
            .map(|(k, x)| x + 3.0 * k as f64 / 400.0)
            .collect();
        let (a, b) = (
            successive_se(&flat).unwrap(),
            successive_se(&drift).unwrap(),
        );
        assert!((b / a - 1.0).abs() < 0.01, "{a} vs {b}");
        // windows correlated with ρ = 0.8 (correlation time ~4.5 windows): the mean of 200
        // windows scatters (1 + ρ)/(1 − ρ) = 9 times more in variance than independent windows
        // would; successive differences see (1 − ρ) of the variance, batch means of 50-window
        // blocks all but ~2τ/50 of it. 1000 replicates: the scatter known to ±4.5%, the mean
        // batch se² to ±1.8%.
        let series = ar1(1000, 200, 0.8, 3);
        let (var, w2) = compare(&series, successive_se);
        let (_, b2) = compare(&series, |x| batch_se(x, BLOCKS));
        assert!((var * 200.0 / 9.0 - 1.0).abs() < 0.2, "scatter {var}");
        assert!(w2 / var < 0.05, "successive se² {w2} vs var {var}");
        assert!(
            b2 / var > 0.75 && b2 / var < 1.1,
            "batch se² {b2} vs var {var}"
        );
    }

    fn rec(u: f64, v: f64, count: f64, density: f64) -> SampleRecord {
        SampleRecord {
            u,
            v,
            count,
            density,
            ..Default::default()
        }
    }

    #[test]
    fn window_values_undo_the_running_average() {
        // three windows of 100 steps, known window means; the solver sends running averages
        let win = [
            (1.0, -0.5, 300.0, 3.0),
            (2.0, 0.5, 330.0, 3.3),
            (0.5, 0.0, 270.0, 2.7),
        ];
        let (mut su, mut sv, mut c, mut d) = (0.0, 0.0, 0.0, 0.0);
        let mut prev: Option<(u64, Vec<SampleRecord>)> = None;
        for (k, &(u, v, n, rho)) in win.iter().enumerate() {
            su += u * n;
            sv += v * n;
            c += n;
            d += rho;
            let steps = 100 * (k as u64 + 1);
            let cum = vec![rec(su / c, sv / c, c, d / (k + 1) as f64)];
            let got = window_values(
                prev.as_ref().map(|(w, r)| (*w, r.as_slice())),
                (steps, &cum),
            );
            let g = got[0];
            assert!((g.u - u).abs() < 1e-12 && (g.v - v).abs() < 1e-12, "{g:?}");
            assert!(
                (g.count - n).abs() < 1e-9 && (g.density - rho).abs() < 1e-12,
                "{g:?}"
            );
            prev = Some((steps, cum));
        }
        // a new window (fewer steps than the last record) is taken as it is
        let fresh = vec![rec(7.0, 0.0, 10.0, 1.0)];
        let prev = prev.unwrap();
        assert_eq!(window_values(Some((prev.0, &prev.1)), (100, &fresh)), fresh);
    }

    #[test]
    fn averaged_error_needs_particle_samples() {
        let s: Vec<SampleRecord> = (0..20)
            .map(|k| {
                rec(
                    noise(2 * k),
                    noise(2 * k + 1),
                    100.0,
                    3.0 + 0.1 * noise(k + 99),
                )
            })
            .collect();
        let a = averaged_error(&s).unwrap();
        assert_eq!(a.windows, 20);
        assert!(a.window.is_some() && a.batch.is_some() && a.density.is_some());
        let continuum: Vec<SampleRecord> = s.iter().map(|r| rec(r.u, r.v, 0.0, 0.0)).collect();
        assert!(averaged_error(&continuum).is_none());
    }

    #[test]
    fn block_drift_separates_noise_from_a_slow_drift() {
        // pure noise (sd 1): R within a few percent of S
        let (r, s) = block_drift(history(100, 40, |_| 0.0).iter(), 50).unwrap();
        assert!((s - (2.0f64 / 50.0).sqrt()).abs() < 0.03, "S = {s}");
        assert!(r < 1.5 * s, "noise only: R {r} vs S {s}");
        // an exponential approach of amplitude 5 and 60-window time constant: clearly drifting
        let (r, s) = block_drift(
            history(100, 40, |w| -5.0 * (-(w as f64) / 60.0).exp()).iter(),
            50,
        )
        .unwrap();
        assert!(r > 3.0 * s, "drift: R {r} vs S {s}");
        // too short a history
        assert!(block_drift(history(99, 40, |_| 0.0).iter(), 50).is_none());
    }
}
