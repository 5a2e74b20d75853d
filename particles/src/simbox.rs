//! Rectangular 3D simulation box, periodic or bounded per axis.

use serde::{Deserialize, Serialize};

/// Axis-aligned box `[lo, lo + len)` with a periodicity flag per axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimBox {
    pub lo: [f64; 3],
    pub len: [f64; 3],
    pub periodic: [bool; 3],
}

impl SimBox {
    /// Fully periodic box with its lower corner at the origin.
    pub fn periodic(len: [f64; 3]) -> Self {
        Self {
            lo: [0.0; 3],
            len,
            periodic: [true; 3],
        }
    }

    /// Box at the origin with the given periodicity.
    pub fn new(len: [f64; 3], periodic: [bool; 3]) -> Self {
        Self {
            lo: [0.0; 3],
            len,
            periodic,
        }
    }

    pub fn hi(&self, axis: usize) -> f64 {
        self.lo[axis] + self.len[axis]
    }

    pub fn volume(&self) -> f64 {
        self.len[0] * self.len[1] * self.len[2]
    }

    /// Wrap a coordinate into the box along a periodic axis (no-op otherwise).
    #[inline]
    pub fn wrap(&self, axis: usize, x: f64) -> f64 {
        if !self.periodic[axis] {
            return x;
        }
        let l = self.len[axis];
        let lo = self.lo[axis];
        let mut y = x - lo;
        if !(0.0..l).contains(&y) {
            y -= l * (y / l).floor();
            if y >= l {
                y -= l;
            }
            if y < 0.0 {
                y = 0.0;
            }
        }
        lo + y
    }

    /// Minimum-image difference along an axis.
    #[inline]
    pub fn min_image(&self, axis: usize, d: f64) -> f64 {
        if self.periodic[axis] {
            let l = self.len[axis];
            d - l * (d / l).round()
        } else {
            d
        }
    }
}

/// ⌊v⌋ clamped to 0..n (0 for a negative or NaN v): the bin of a coordinate in units of the
/// bin width. Truncation is the floor for v ≥ 0, so no `floor` call (a libm call on baseline
/// x86-64, which has no rounding instruction) in the per-particle loops.
#[inline(always)]
pub fn bin_index(v: f64, n: usize) -> usize {
    if v < 0.0 {
        0
    } else {
        (v as usize).min(n.saturating_sub(1))
    }
}
