//! Unit maps between the case's common units and a region's own (paper Section 3.2, Eq. 13).
//!
//! With characteristic length L and viscosity ν in each system, Reynolds-number matching gives
//! for lengths ℓ_B = ℓ_A · L_B/L_A and for velocities (Eq. 13)
//! v_B = v_A · (L_A/L_B) · (ν_B/ν_A); times scale as t_B = t_A · (L_B/L_A)² · (ν_A/ν_B).

use crate::case::Units;

/// Conversion from one unit system (A, the case's) to another (B, a region's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitMap {
    /// B length per A length: L_B/L_A.
    pub length: f64,
    /// B velocity per A velocity: (L_A/L_B)(ν_B/ν_A), Eq. (13).
    pub velocity: f64,
}

impl UnitMap {
    /// The identity.
    pub const IDENTITY: UnitMap = UnitMap {
        length: 1.0,
        velocity: 1.0,
    };

    /// Map from system `a` to system `b`.
    pub fn between(a: Units, b: Units) -> UnitMap {
        UnitMap {
            length: b.length / a.length,
            velocity: (a.length / b.length) * (b.nu / a.nu),
        }
    }
    /// B time per A time: length / velocity.
    pub fn time(&self) -> f64 {
        self.length / self.velocity
    }
    /// The inverse map (B → A).
    pub fn inverse(&self) -> UnitMap {
        UnitMap {
            length: 1.0 / self.length,
            velocity: 1.0 / self.velocity,
        }
    }
    /// Whether this is the identity.
    pub fn is_identity(&self) -> bool {
        (self.length - 1.0).abs() < 1e-15 && (self.velocity - 1.0).abs() < 1e-15
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq13_matches_reynolds_number() {
        // Re = v L / ν must be the same in both systems.
        let a = Units {
            length: 10.0,
            nu: 0.2,
        };
        let b = Units {
            length: 100.0,
            nu: 2.44,
        };
        let m = UnitMap::between(a, b);
        let (va, la) = (0.3, 10.0);
        let (vb, lb) = (va * m.velocity, la * m.length);
        assert!(((va * la / a.nu) - (vb * lb / b.nu)).abs() < 1e-12);
        let back = m.inverse();
        assert!((vb * back.velocity - va).abs() < 1e-15);
    }
}
