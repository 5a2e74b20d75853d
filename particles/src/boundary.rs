//! Non-periodic faces of a particle region: walls or coupled boundaries, split into bins along
//! the face, each bin with a target boundary velocity; the near-boundary layer of insertion.

use crate::adaptive_shear::AdaptiveShearParams;
pub use crate::face::Face;
use crate::simbox::SimBox;
use serde::{Deserialize, Serialize};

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
    bin_lo: f64,
    bin_len: f64,
}

impl FaceBoundary {
    pub fn new(spec: FaceSpec, bx: &SimBox) -> Self {
        let nb = spec.nbins.max(1);
        Self {
            velocity: vec![spec.velocity; nb],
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

/// Parameters of insertion/deletion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InsertionParams {
    /// Thickness of the near-boundary layer where particles are inserted or deleted.
    pub layer: f64,
    /// Temperature of the Maxwellian of inserted particles.
    pub kbt: f64,
    /// Number density n of the flux n dt A v_n.
    pub density: f64,
}
