//! Steady-state judgement of the Schwarz iteration (ARCHITECTURE.md §5): the boundary values must
//! stop changing beyond what their statistical noise explains.

/// Tracks the per-iteration residual of one phase.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Steadiness {
    tolerance: f64,
    window: u64,
    min_iterations: u64,
    streak: u64,
    count: u64,
    last: f64,
}

impl Steadiness {
    /// `tolerance`: allowed change per iteration relative to the velocity scale beyond noise;
    /// `window`: consecutive iterations that must pass; `min_iterations` before judging.
    pub fn new(tolerance: f64, window: u64, min_iterations: u64) -> Self {
        Steadiness {
            tolerance,
            window,
            min_iterations,
            streak: 0,
            count: 0,
            last: f64::INFINITY,
        }
    }

    /// The same record judged with other settings (a resume that changes them).
    pub fn with_settings(self, tolerance: f64, window: u64, min_iterations: u64) -> Self {
        Steadiness {
            tolerance,
            window,
            min_iterations,
            ..self
        }
    }

    /// Record one iteration: `residual` = max |b_new − b_old| / U over all exchanged values,
    /// `noise` = largest standard error of a sampled mean / U. Two independent means differ by
    /// a normal variable of standard deviation √2·noise; a change within 3√2·noise (plus the
    /// tolerance) is treated as no change. Returns whether the phase is steady.
    pub fn push(&mut self, residual: f64, noise: f64) -> bool {
        self.count += 1;
        self.last = residual;
        let bound = self.tolerance + 3.0 * std::f64::consts::SQRT_2 * noise;
        if residual.is_finite() && residual <= bound {
            self.streak += 1;
        } else {
            self.streak = 0;
        }
        self.count >= self.min_iterations && self.streak >= self.window
    }

    /// Iterations recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Last residual.
    pub fn last(&self) -> f64 {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn needs_a_window_of_small_residuals() {
        let mut s = Steadiness::new(1e-3, 3, 0);
        assert!(!s.push(f64::INFINITY, 0.0));
        assert!(!s.push(1e-4, 0.0));
        assert!(!s.push(1e-4, 0.0));
        assert!(!s.push(1e-2, 0.0), "a large change resets the streak");
        assert!(!s.push(1e-4, 0.0));
        assert!(!s.push(1e-4, 0.0));
        assert!(s.push(1e-4, 0.0));
    }

    #[test]
    fn noise_widens_the_bound() {
        let mut s = Steadiness::new(1e-6, 1, 0);
        assert!(!s.push(1e-2, 0.0));
        assert!(
            s.push(1e-2, 0.01),
            "a change of one standard error is noise"
        );
    }
}
