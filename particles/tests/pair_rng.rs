//! Counter-based pair noise: symmetric, zero mean, unit variance, keyed on (seed, step, tags).

use particles::rng::{pair_gaussian, pair_xi};

#[test]
fn xi_is_symmetric_in_the_pair() {
    for seed in [1u64, 7, 12345] {
        for step in [0u64, 1, 999_999] {
            for (i, j) in [(0u64, 1u64), (5, 3), (1 << 40, 17), (2, 2_000_000)] {
                assert_eq!(
                    pair_xi(seed, step, i, j).to_bits(),
                    pair_xi(seed, step, j, i).to_bits()
                );
                assert_eq!(
                    pair_gaussian(seed, step, i, j).to_bits(),
                    pair_gaussian(seed, step, j, i).to_bits()
                );
            }
        }
    }
}

#[test]
fn xi_depends_on_seed_step_and_pair() {
    let base = pair_xi(1, 10, 3, 4);
    assert_ne!(base, pair_xi(2, 10, 3, 4));
    assert_ne!(base, pair_xi(1, 11, 3, 4));
    assert_ne!(base, pair_xi(1, 10, 3, 5));
    assert_ne!(base, pair_xi(1, 10, 2, 4));
}

/// Moments over n = 10^6 draws. Tolerances are 5 standard errors: mean 5/sqrt(n) = 0.005,
/// variance 5 sqrt((mu4 - 1)/n) with mu4 = 1.8 (uniform) -> 0.0045, lag-1 correlation 5/sqrt(n).
#[test]
fn xi_has_zero_mean_unit_variance_and_no_serial_correlation() {
    let n = 1_000_000u64;
    let (mut s, mut s2, mut c, mut prev) = (0.0, 0.0, 0.0, 0.0);
    let mut maxabs: f64 = 0.0;
    for k in 0..n {
        let x = pair_xi(42, k / 1000, k % 1000, 1000 + k % 7);
        s += x;
        s2 += x * x;
        c += x * prev;
        prev = x;
        maxabs = maxabs.max(x.abs());
    }
    let nf = n as f64;
    let mean = s / nf;
    let var = s2 / nf - mean * mean;
    assert!(mean.abs() < 5.0 / nf.sqrt(), "mean {mean}");
    assert!((var - 1.0).abs() < 5.0 * (0.8f64 / nf).sqrt(), "var {var}");
    assert!((c / nf).abs() < 5.0 / nf.sqrt(), "lag-1 corr {}", c / nf);
    assert!(maxabs <= 3f64.sqrt());
}

#[test]
fn gaussian_pair_noise_has_unit_variance() {
    let n = 400_000u64;
    let (mut s, mut s2, mut s4) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let x = pair_gaussian(9, k, k + 1, 3 * k + 2);
        s += x;
        s2 += x * x;
        s4 += x * x * x * x;
    }
    let nf = n as f64;
    assert!((s / nf).abs() < 5.0 / nf.sqrt());
    // var of x^2 for a Gaussian is 2
    assert!((s2 / nf - 1.0).abs() < 5.0 * (2.0 / nf).sqrt());
    // kurtosis 3 distinguishes it from the uniform (1.8); sd of x^4 mean is sqrt(96/n)
    assert!((s4 / nf - 3.0).abs() < 5.0 * (96.0 / nf).sqrt());
}
