//! The four in-plane sides of a rectangular region, in the order of the protocol's boundary
//! indices (0 left, 1 right, 2 bottom, 3 top), with their case-file names.

use serde::{Deserialize, Serialize};

/// A side of a region: left (x = x0), right (x = x1), bottom (y = y0) or top (y = y1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    Right,
    Bottom,
    Top,
}

impl Side {
    /// All sides in boundary-index order.
    pub const ALL: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];

    /// Case-file names of [`Side::ALL`].
    pub const NAMES: [&'static str; 4] = ["left", "right", "bottom", "top"];

    /// Boundary index of the protocol.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The side of a boundary index (None beyond 3).
    pub fn from_index(i: usize) -> Option<Side> {
        Side::ALL.get(i).copied()
    }

    /// Case-file name: `left`, `right`, `bottom`, `top`.
    pub fn name(self) -> &'static str {
        Side::NAMES[self.index()]
    }

    /// Axis normal to the side: 0 (x) for left and right, 1 (y) for bottom and top.
    pub fn normal_axis(self) -> usize {
        self.index() / 2
    }

    /// Axis along the side.
    pub fn along_axis(self) -> usize {
        1 - self.normal_axis()
    }

    /// Whether the side is at the lower end of its normal axis (left, bottom).
    pub fn is_lo(self) -> bool {
        matches!(self, Side::Left | Side::Bottom)
    }

    /// Sign of the outward normal along the normal axis: −1 for left and bottom, +1 otherwise.
    pub fn outward_sign(self) -> f64 {
        if self.is_lo() {
            -1.0
        } else {
            1.0
        }
    }

    /// Unit normal pointing out of the region.
    pub fn outward_normal(self) -> [f64; 2] {
        let mut n = [0.0; 2];
        n[self.normal_axis()] = self.outward_sign();
        n
    }

    /// (tangential, normal) components of a velocity (u, v) on the side.
    pub fn tangential_normal(self, u: f64, v: f64) -> (f64, f64) {
        if self.normal_axis() == 0 {
            (v, u)
        } else {
            (u, v)
        }
    }

    /// The side facing this one across the region.
    pub fn opposite(self) -> Side {
        Side::ALL[self.index() ^ 1]
    }
}

impl From<Side> for usize {
    fn from(s: Side) -> usize {
        s.index()
    }
}

impl TryFrom<usize> for Side {
    type Error = usize;
    /// The side of a boundary index; the index itself when it is not 0..4.
    fn try_from(i: usize) -> Result<Side, usize> {
        Side::from_index(i).ok_or(i)
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_names_and_normals_agree_with_the_protocol() {
        for (i, s) in Side::ALL.into_iter().enumerate() {
            assert_eq!(s.index(), i);
            assert_eq!(Side::try_from(i), Ok(s));
            assert_eq!(s.name(), crate::case::SIDES[i]);
            assert_eq!(s.opposite().opposite(), s);
            assert_ne!(s.opposite(), s);
            assert_eq!(s.normal_axis() + s.along_axis(), 1);
        }
        assert_eq!(Side::try_from(4), Err(4));
        assert_eq!(Side::Left.outward_normal(), [-1.0, 0.0]);
        assert_eq!(Side::Top.outward_normal(), [0.0, 1.0]);
        assert_eq!(Side::Bottom.opposite(), Side::Top);
    }
}
