//! Non-periodic faces of a particle region: walls or coupled boundaries, split into bins along
//! the face, each bin with a target boundary velocity.

use crate::adaptive_shear::{AdaptiveShear, AdaptiveShearParams};
use crate::pressure_force::PressureTable;
use crate::simbox::SimBox;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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

/// What a face is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaceKind {
    /// Solid wall: reflection, adaptive shear, pressure force; no normal flux.
    Wall,
    /// Coupled boundary: as a wall, plus insertion/deletion from the normal flux.
    Coupled,
}

/// Configuration of one non-periodic face.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FaceSpec {
    pub face: Face,
    pub kind: FaceKind,
    /// Number of bins along `bin_axis`.
    pub nbins: usize,
    pub bin_axis: usize,
    /// Adaptive shear force (None: no tangential forcing, slip wall).
    pub shear: Option<AdaptiveShearParams>,
    /// Apply the boundary pressure force F_p(h) (needs a table).
    pub pressure: bool,
    /// Initial boundary velocity of every bin.
    pub velocity: [f64; 3],
}

impl FaceSpec {
    /// A wall at rest (or sliding with `velocity`) with adaptive shear and pressure force.
    pub fn wall(face: Face, velocity: [f64; 3]) -> Self {
        Self {
            face,
            kind: FaceKind::Wall,
            nbins: 1,
            bin_axis: face.default_bin_axis(),
            shear: Some(AdaptiveShearParams::default()),
            pressure: true,
            velocity,
        }
    }

    /// A coupled boundary with `nbins` bins.
    pub fn coupled(face: Face, nbins: usize) -> Self {
        Self {
            face,
            kind: FaceKind::Coupled,
            nbins,
            bin_axis: face.default_bin_axis(),
            shear: Some(AdaptiveShearParams::default()),
            pressure: true,
            velocity: [0.0; 3],
        }
    }
}

/// Run-time state of one face.
#[derive(Clone, Debug)]
pub struct FaceBoundary {
    pub spec: FaceSpec,
    /// Target boundary velocity per bin (global frame).
    pub velocity: Vec<[f64; 3]>,
    pub shear: Option<AdaptiveShear>,
    pub pressure: Option<Arc<PressureTable>>,
    bin_lo: f64,
    bin_len: f64,
}

impl FaceBoundary {
    pub fn new(spec: FaceSpec, bx: &SimBox, rc: f64) -> Self {
        let nb = spec.nbins.max(1);
        let shear = spec.shear.map(|p| AdaptiveShear::new(p, spec.face, nb, rc));
        Self {
            velocity: vec![spec.velocity; nb],
            shear,
            pressure: None,
            bin_lo: bx.lo[spec.bin_axis],
            bin_len: bx.len[spec.bin_axis] / nb as f64,
            spec: FaceSpec { nbins: nb, ..spec },
        }
    }

    pub fn nbins(&self) -> usize {
        self.spec.nbins
    }

    pub fn face(&self) -> Face {
        self.spec.face
    }

    /// Bin index of a position.
    #[inline]
    pub fn bin_of(&self, pos: [f64; 3]) -> usize {
        crate::simbox::bin_index(
            (pos[self.spec.bin_axis] - self.bin_lo) / self.bin_len,
            self.spec.nbins,
        )
    }

    /// Extent [lo, hi) of bin b along the bin axis.
    pub fn bin_range(&self, b: usize) -> (f64, f64) {
        let lo = self.bin_lo + b as f64 * self.bin_len;
        (lo, lo + self.bin_len)
    }

    /// Face area of one bin.
    pub fn bin_area(&self, bx: &SimBox) -> f64 {
        let a = self.spec.face.axis();
        let other = (0..3)
            .find(|&k| k != a && k != self.spec.bin_axis)
            .unwrap_or(2);
        self.bin_len * bx.len[other]
    }

    /// Inward normal component of the boundary velocity in bin b.
    pub fn inward_velocity(&self, b: usize) -> f64 {
        self.velocity[b][self.spec.face.axis()] * self.spec.face.inward()
    }
}
