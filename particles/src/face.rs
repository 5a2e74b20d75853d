//! The six axis-aligned faces of a particle box and the one mapping from a region side
//! ([`proto::Side`]) to its face.

use crate::simbox::SimBox;
use serde::{Deserialize, Serialize};

/// One of the six axis-aligned faces of the box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Face {
    XLo,
    XHi,
    YLo,
    YHi,
    ZLo,
    ZHi,
}

impl Face {
    pub const ALL: [Face; 6] = [
        Face::XLo,
        Face::XHi,
        Face::YLo,
        Face::YHi,
        Face::ZLo,
        Face::ZHi,
    ];

    pub fn axis(self) -> usize {
        match self {
            Face::XLo | Face::XHi => 0,
            Face::YLo | Face::YHi => 1,
            Face::ZLo | Face::ZHi => 2,
        }
    }

    pub fn is_lo(self) -> bool {
        matches!(self, Face::XLo | Face::YLo | Face::ZLo)
    }

    /// +1 if the inward normal points along +axis (lower faces), -1 otherwise.
    pub fn inward(self) -> f64 {
        if self.is_lo() {
            1.0
        } else {
            -1.0
        }
    }

    /// Coordinate of the face plane.
    pub fn position(self, bx: &SimBox) -> f64 {
        let a = self.axis();
        if self.is_lo() {
            bx.lo[a]
        } else {
            bx.hi(a)
        }
    }

    /// Distance h >= 0 (inside) of coordinate `c` (along the face's axis) from the face.
    #[inline]
    pub fn distance(self, bx: &SimBox, c: f64) -> f64 {
        let a = self.axis();
        if self.is_lo() {
            c - bx.lo[a]
        } else {
            bx.hi(a) - c
        }
    }

    /// Default axis along which a face is split into bins: the in-plane (x–y) tangential axis.
    pub fn default_bin_axis(self) -> usize {
        match self.axis() {
            0 => 1,
            1 => 0,
            _ => 0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Face::XLo => "x-lo",
            Face::XHi => "x-hi",
            Face::YLo => "y-lo",
            Face::YHi => "y-hi",
            Face::ZLo => "z-lo",
            Face::ZHi => "z-hi",
        }
    }

    pub fn parse(s: &str) -> Option<Face> {
        Face::ALL.into_iter().find(|f| f.name() == s)
    }
}

impl From<proto::Side> for Face {
    /// The face of a region side: left → x-lo, right → x-hi, bottom → y-lo, top → y-hi.
    fn from(s: proto::Side) -> Face {
        match s {
            proto::Side::Left => Face::XLo,
            proto::Side::Right => Face::XHi,
            proto::Side::Bottom => Face::YLo,
            proto::Side::Top => Face::YHi,
        }
    }
}
