//! DPD fluid parameters and the DPD pair force, Eqs. (8)–(11).

use particles::{PairForce, PairNoise, PairOut};
use serde::{Deserialize, Serialize};

/// Parameters of a DPD fluid (unit mass).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DpdFluid {
    pub name: String,
    /// Conservative force coefficient a.
    pub a: f64,
    /// Number density n.
    pub density: f64,
    /// Cutoff r_c.
    pub rc: f64,
    /// Dissipative coefficient gamma.
    pub gamma: f64,
    /// Random force amplitude sigma (sigma^2 = 2 gamma k_B T).
    pub sigma: f64,
    pub kbt: f64,
    /// Weight exponent k of omega_R = (1 - r/r_c)^k.
    pub k: f64,
}

impl DpdFluid {
    /// Table 1 DPD of the paper: a=25, n=3, r_c=1, gamma=4.5, sigma=3, k_BT=1, k=0.221.
    pub fn table1() -> Self {
        Self {
            name: "table1".into(),
            a: 25.0,
            density: 3.0,
            rc: 1.0,
            gamma: 4.5,
            sigma: 3.0,
            kbt: 1.0,
            k: 0.221,
        }
    }

    /// Table 2 DPD: as Table 1 with k=0.25.
    pub fn table2() -> Self {
        Self {
            name: "table2".into(),
            k: 0.25,
            ..Self::table1()
        }
    }

    /// Preset by name.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "table1" => Some(Self::table1()),
            "table2" => Some(Self::table2()),
            _ => None,
        }
    }

    /// Check the parameters; the fluctuation–dissipation relation sigma^2 = 2 gamma k_BT must
    /// hold to 1e-9 relative.
    pub fn validate(&self) -> Result<(), String> {
        let pos = [
            ("a", self.a >= 0.0),
            ("density", self.density > 0.0),
            ("rc", self.rc > 0.0),
            ("gamma", self.gamma >= 0.0),
            ("sigma", self.sigma >= 0.0),
            ("kbt", self.kbt > 0.0),
            ("k", self.k > 0.0),
        ];
        for (n, ok) in pos {
            if !ok {
                return Err(format!("fluid parameter {n} out of range"));
            }
        }
        let fdt = 2.0 * self.gamma * self.kbt;
        if (self.sigma * self.sigma - fdt).abs() > 1e-9 * fdt.max(1.0) {
            return Err(format!(
                "sigma^2 = {} but 2 gamma k_BT = {} (fluctuation-dissipation)",
                self.sigma * self.sigma,
                fdt
            ));
        }
        Ok(())
    }

    /// Canonical parameter text (for cache keys).
    pub fn key(&self) -> String {
        format!(
            "dpd a={:?} n={:?} rc={:?} gamma={:?} sigma={:?} kbt={:?} k={:?}",
            self.a, self.density, self.rc, self.gamma, self.sigma, self.kbt, self.k
        )
    }

    pub fn force(&self) -> DpdForce {
        DpdForce::new(self)
    }
}

/// The DPD pair force: conservative a(1 - r/r_c), dissipative -gamma omega_D (v.r^) r^,
/// random sigma omega_R xi r^ / sqrt(dt); omega_R = (1 - r/r_c)^k, omega_D = omega_R^2.
#[derive(Clone, Copy, Debug)]
pub struct DpdForce {
    pub a: f64,
    pub rc: f64,
    pub gamma: f64,
    pub sigma: f64,
    pub k: f64,
    inv_rc: f64,
    kind: WeightKind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum WeightKind {
    One,
    Half,
    Quarter,
    General,
}

impl DpdForce {
    pub fn new(f: &DpdFluid) -> Self {
        let kind = if f.k == 1.0 {
            WeightKind::One
        } else if f.k == 0.5 {
            WeightKind::Half
        } else if f.k == 0.25 {
            WeightKind::Quarter
        } else {
            WeightKind::General
        };
        Self {
            a: f.a,
            rc: f.rc,
            gamma: f.gamma,
            sigma: f.sigma,
            k: f.k,
            inv_rc: 1.0 / f.rc,
            kind,
        }
    }

    /// omega_R(s) with s = 1 - r/r_c in (0, 1].
    #[inline]
    pub fn omega_r(&self, s: f64) -> f64 {
        match self.kind {
            WeightKind::One => s,
            WeightKind::Half => s.sqrt(),
            WeightKind::Quarter => s.sqrt().sqrt(),
            WeightKind::General => (self.k * s.ln()).exp(),
        }
    }
}

impl PairForce for DpdForce {
    fn cutoff(&self) -> f64 {
        self.rc
    }

    #[inline]
    fn pair(&self, r2: f64, dr: [f64; 3], dv: [f64; 3], noise: PairNoise, dt: f64) -> PairOut {
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let s = 1.0 - r * self.inv_rc;
        let wr = self.omega_r(s);
        let fc = self.a * s;
        let vr = (dv[0] * dr[0] + dv[1] * dr[1] + dv[2] * dr[2]) * inv_r;
        let fd = -self.gamma * wr * wr * vr;
        let frnd = self.sigma * wr * noise.xi() / dt.sqrt();
        PairOut {
            f_over_r: (fc + fd + frnd) * inv_r,
            virial: fc * r,
        }
    }

    #[inline]
    fn conservative_f_over_r(&self, r2: f64) -> f64 {
        let r = r2.sqrt();
        self.a * (1.0 - r * self.inv_rc) / r
    }
}
