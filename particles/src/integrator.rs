//! Groot–Warren modified velocity-Verlet (J. Chem. Phys. 107, 4423, 1997):
//! r(t+dt) = r + dt v + dt^2/2 f;  v~ = v + lambda dt f;  f(t+dt) = f(r(t+dt), v~);
//! v(t+dt) = v + dt/2 (f(t) + f(t+dt)).  lambda = 1/2 is the plain velocity Verlet.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GrootWarren {
    pub dt: f64,
    pub lambda: f64,
}

impl Default for GrootWarren {
    fn default() -> Self {
        Self {
            dt: 0.005,
            lambda: 0.5,
        }
    }
}

impl GrootWarren {
    pub fn new(dt: f64) -> Self {
        Self { dt, lambda: 0.5 }
    }

    pub fn with_lambda(mut self, lambda: f64) -> Self {
        self.lambda = lambda;
        self
    }

    /// True when the predicted velocity equals v + dt/2 f, so no extra arrays are needed.
    pub fn is_half(&self) -> bool {
        self.lambda == 0.5
    }
}
