//! Interface quasi-Newton with an inverse Jacobian from a least-squares model (IQN-ILS;
//! Degroote, Bathe & Vierendeels 2009, Eqs. 21–27; the scheme of preCICE) on the values of the
//! lagged exchanges (`schedule.acceleration = "iqn-ils"`).
//!
//! With x_k the values sent in sweep k, x̃_k = H(x_k) the values sampled after it and
//! r_k = x̃_k − x_k (case velocity units), the differences of the last sweeps form
//!
//!   V_k = [r_k − r_{k−1}, …, r_{k−q+1} − r_{k−q}],   W_k = [x̃_k − x̃_{k−1}, …],
//!
//! the least-squares coefficients solve min_α |V_k α + r_k|₂ (thin QR of V_k, nalgebra), and
//!
//!   x_{k+1} = x̃_k + W_k α.
//!
//! Without history (the first sweep, or after a reset) x_{k+1} = x_k + ω r_k. A column nearly
//! dependent on the newer ones (less than [`FILTER`] of its norm orthogonal to them: preCICE's
//! QR2 filter) is dropped. For a linear map with n independent columns the update is exact, so
//! a fixed point of n unknowns is reached in at most n + 2 sweeps.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// At most this many difference columns are kept (the oldest are dropped).
pub const MAX_COLUMNS: usize = 20;
/// QR filter (preCICE's QR2): a column whose part orthogonal to the newer ones is below this
/// fraction of its own norm is dropped.
const FILTER: f64 = 1e-2;
/// The quasi-Newton correction |W α| may be at most this many times |r_k| (the secant ω of a
/// slow mode with eigenvalue λ is 1/(1 − λ)); a larger one is taken as a model gone wrong and
/// the sweep relaxes instead, restarting the history.
const MAX_GAIN: f64 = 1e3;
/// A residual that grew by more than this factor over one sweep means the model no longer
/// describes the map (e.g. a short τ, where a sweep is a step of a transient rather than a map
/// of the boundary values): the sweep relaxes and the history restarts.
const MAX_GROWTH: f64 = 2.0;

/// IQN-ILS history of the lagged exchanges.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct IqnIls {
    /// The previous sweep's x̃ and r.
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// Difference columns (Δr, Δx̃), newest last.
    columns: Vec<(Vec<f64>, Vec<f64>)>,
}

impl IqnIls {
    /// The values to send next from this sweep's sent values `x` and sampled values `xt`.
    /// `omega0` is the plain relaxation; `active = false` (residual within the noise) applies
    /// it and restarts the history.
    pub fn next(&mut self, x: &[f64], xt: &[f64], omega0: f64, active: bool) -> Vec<f64> {
        let r: Vec<f64> = xt.iter().zip(x).map(|(a, b)| a - b).collect();
        let relaxed = || -> Vec<f64> {
            x.iter()
                .zip(xt)
                .map(|(o, s)| (1.0 - omega0) * o + omega0 * s)
                .collect()
        };
        if !active || self.last.as_ref().is_some_and(|(l, _)| l.len() != x.len()) {
            self.reset();
            if !active {
                return relaxed();
            }
        }
        let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if self
            .last
            .as_ref()
            .is_some_and(|(_, r0)| norm(&r) > MAX_GROWTH * norm(r0))
        {
            self.reset();
            self.last = Some((xt.to_vec(), r));
            return relaxed();
        }
        if let Some((xt0, r0)) = self.last.take() {
            let dr: Vec<f64> = r.iter().zip(&r0).map(|(a, b)| a - b).collect();
            let dxt: Vec<f64> = xt.iter().zip(&xt0).map(|(a, b)| a - b).collect();
            self.columns.push((dr, dxt));
            if self.columns.len() > MAX_COLUMNS {
                self.columns.remove(0);
            }
        }
        self.last = Some((xt.to_vec(), r.clone()));
        match self.solve(xt, &r) {
            Some(v) => v,
            None => {
                self.columns.clear();
                relaxed()
            }
        }
    }

    /// x̃_k + W α with α from the least-squares problem, or None without a usable model.
    fn solve(&mut self, xt: &[f64], r: &[f64]) -> Option<Vec<f64>> {
        let n = r.len();
        // QR2 filter, newest column first: keep a column only if enough of it is new
        let mut basis: Vec<DVector<f64>> = Vec::new();
        let mut keep = vec![false; self.columns.len()];
        for (j, (dr, _)) in self.columns.iter().enumerate().rev() {
            let v = DVector::from_column_slice(dr);
            let norm = v.norm();
            let mut w = v.clone();
            for q in &basis {
                w -= q * q.dot(&w);
            }
            if norm > 0.0 && norm.is_finite() && w.norm() >= FILTER * norm && basis.len() < n {
                basis.push(w.normalize());
                keep[j] = true;
            }
        }
        let mut j = 0;
        self.columns.retain(|_| {
            j += 1;
            keep[j - 1]
        });
        let m = self.columns.len();
        if m == 0 {
            return None;
        }
        let mut v = DMatrix::<f64>::zeros(n, m);
        let mut w = DMatrix::<f64>::zeros(n, m);
        for (c, (dr, dxt)) in self.columns.iter().enumerate() {
            v.set_column(c, &DVector::from_column_slice(dr));
            w.set_column(c, &DVector::from_column_slice(dxt));
        }
        let qr = v.qr();
        let b = -(qr.q().transpose() * DVector::from_column_slice(r));
        let alpha = qr.r().solve_upper_triangular(&b)?;
        let dx = w * alpha;
        let rn = DVector::from_column_slice(r).norm();
        if !dx.iter().all(|d| d.is_finite()) || dx.norm() > MAX_GAIN * rn {
            return None;
        }
        Some(xt.iter().zip(dx.iter()).map(|(a, d)| a + d).collect())
    }

    /// Forget the history (a phase change alters the map H).
    pub fn reset(&mut self) {
        self.last = None;
        self.columns.clear();
    }

    /// Difference columns in use.
    #[cfg(test)]
    fn columns(&self) -> usize {
        self.columns.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// H(x) = A x + c with A diagonal-dominant, eigenvalues up to 0.99 (slow Schwarz modes).
    fn linear(x: &[f64]) -> Vec<f64> {
        let n = x.len();
        (0..n)
            .map(|i| {
                let lam = 0.99 - 0.15 * i as f64;
                let couple = if i + 1 < n { 0.05 * x[i + 1] } else { 0.0 };
                lam * x[i] + couple + 0.1 * (i as f64 + 1.0)
            })
            .collect()
    }

    /// The fixed point of `linear` by plain iteration to rounding (reference).
    fn fixed_point(n: usize) -> Vec<f64> {
        let mut x = vec![0.0; n];
        for _ in 0..200_000 {
            x = linear(&x);
        }
        x
    }

    /// For a linear map of n = 5 unknowns the least-squares inverse Jacobian is exact after n
    /// differences: n + 2 sweeps reach the fixed point to rounding, where plain iteration with
    /// the slowest eigenvalue 0.99 would need ~3000 sweeps for 1e-12.
    #[test]
    fn a_linear_map_of_n_unknowns_converges_in_n_plus_two_sweeps() {
        let n = 5;
        let exact = fixed_point(n);
        let mut q = IqnIls::default();
        let mut x = vec![0.0; n];
        for _ in 0..n + 2 {
            let xt = linear(&x);
            x = q.next(&x, &xt, 0.5, true);
        }
        for (a, b) in x.iter().zip(&exact) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    #[test]
    fn inactive_sweeps_relax_and_restart() {
        let mut q = IqnIls::default();
        let (x0, xt0) = ([1.0, 2.0], [2.0, 0.0]);
        assert_eq!(
            q.next(&x0, &xt0, 0.5, true),
            vec![1.5, 1.0],
            "first sweep relaxes"
        );
        let (x1, xt1) = ([1.5, 1.0], [1.8, 0.5]);
        assert_ne!(
            q.next(&x1, &xt1, 0.5, true),
            vec![1.65, 0.75],
            "a secant step"
        );
        assert_eq!(q.columns(), 1);
        assert_eq!(
            q.next(&x1, &xt1, 0.5, false),
            vec![1.65, 0.75],
            "noise: relax"
        );
        assert_eq!(q.columns(), 0, "history restarted");
        assert_eq!(
            q.next(&x1, &xt1, 0.5, true),
            vec![1.65, 0.75],
            "no history yet"
        );
    }

    /// A repeated residual gives a zero difference column: no model, plain relaxation.
    #[test]
    fn a_zero_difference_falls_back_to_relaxation() {
        let mut q = IqnIls::default();
        let (x, xt) = ([0.0], [1.0]);
        q.next(&x, &xt, 0.5, true);
        assert_eq!(q.next(&x, &xt, 0.5, true), vec![0.5]);
    }
}
