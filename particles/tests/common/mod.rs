//! A small DPD-like pair force (k = 1 weights) for engine tests, independent of dpd-solver.
#![allow(dead_code)]

use particles::{PairForce, PairNoise, PairOut};

#[derive(Clone, Copy, Debug)]
pub struct TestDpd {
    pub a: f64,
    pub gamma: f64,
    pub sigma: f64,
}

impl Default for TestDpd {
    fn default() -> Self {
        Self {
            a: 25.0,
            gamma: 4.5,
            sigma: 3.0,
        }
    }
}

impl PairForce for TestDpd {
    fn cutoff(&self) -> f64 {
        1.0
    }
    fn pair(&self, r2: f64, dr: [f64; 3], dv: [f64; 3], noise: PairNoise, sqrt_dt: f64) -> PairOut {
        let r = r2.sqrt();
        let w = 1.0 - r;
        let vr = (dv[0] * dr[0] + dv[1] * dr[1] + dv[2] * dr[2]) / r;
        let f = self.a * w - self.gamma * w * w * vr + self.sigma * w * noise.xi() / sqrt_dt;
        PairOut {
            f_over_r: f / r,
            virial: self.a * w * r,
        }
    }
    fn conservative_f_over_r(&self, r2: f64) -> f64 {
        let r = r2.sqrt();
        self.a * (1.0 - r) / r
    }
}

/// A force that is zero everywhere (free particles, for boundary kinematics).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoForce;

impl PairForce for NoForce {
    fn cutoff(&self) -> f64 {
        1.0
    }
    fn pair(&self, _: f64, _: [f64; 3], _: [f64; 3], _: PairNoise, _: f64) -> PairOut {
        PairOut::default()
    }
    fn conservative_f_over_r(&self, _: f64) -> f64 {
        0.0
    }
}
