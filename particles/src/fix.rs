//! Boundary models of a particle region as plug-ins with hooks at fixed points of the
//! Groot–Warren step, after LAMMPS's `Fix` (`src/fix.h`):
//!
//! 1. drift r ← r + dt v + dt²/2 f, v ← v + dt/2 f; per particle beyond a face:
//!    [`BoundaryModel::post_drift`] (reflection, Eq. 6; exits through open faces);
//! 2. [`BoundaryModel::pre_force`] (insertion and deletion from the normal flux);
//! 3. pair forces, then per particle within r_c of a face: [`BoundaryModel::external_force`]
//!    (adaptive shear, Eq. 5; pressure force, Eq. 7), dispatched statically through the
//!    registered enum ([`crate::fix_registry::Model`]); second half kick;
//! 4. [`BoundaryModel::end_of_step`] (adaptive shear accumulation and update of C).
//!
//! The implementations are the `fix_*.rs` files; they are registered in
//! [`crate::fix_registry`] (docs/boundaries.md, "Adding a boundary model").

use crate::boundary::{FaceBoundary, InsertionParams};
use crate::simbox::SimBox;
use crate::storage::Particles;

/// A particle that left through a face: (particle, face slot, bin).
pub type Exit = (usize, usize, usize);

/// What a model is built from: the region's faces in slot order.
pub struct Setup<'a> {
    pub bx: &'a SimBox,
    pub faces: &'a [FaceBoundary],
    /// `face_slot[axis][0 = lo, 1 = hi]`: index into `faces`.
    pub face_slot: &'a [[Option<usize>; 2]; 3],
    /// Pair cutoff r_c.
    pub rc: f64,
    pub seed: u64,
}

/// A particle beyond face `slot` after the drift, along the face's normal axis `axis`.
#[derive(Clone, Copy, Debug)]
pub struct Crossing {
    pub slot: usize,
    pub axis: usize,
    /// Bin of the face the particle crossed.
    pub bin: usize,
    /// Normal coordinate before and after the drift.
    pub old: f64,
    pub new: f64,
    /// Normal velocity after the half kick, and the predicted normal velocity ṽ.
    pub v: f64,
    pub pv: f64,
    pub dt: f64,
    /// The particle leaves the region if it is still beyond the face after every model.
    pub exit: bool,
}

/// A particle at `pos` within r_c of face `face` (slot `slot`), at distance 0 <= h < r_c.
#[derive(Clone, Copy)]
pub struct Near<'a> {
    pub slot: usize,
    pub face: &'a FaceBoundary,
    pub h: f64,
    pub pos: [f64; 3],
}

/// The region as insertion and deletion see it, between the drift and the force evaluation.
pub struct PreForce<'a> {
    pub bx: &'a SimBox,
    pub faces: &'a [FaceBoundary],
    pub ins: &'a InsertionParams,
    pub dt: f64,
    pub p: &'a mut Particles,
    /// Predicted velocities ṽ (empty for λ = ½).
    pub pv: &'a mut [Vec<f64>; 3],
    /// Particles that left through a face in this step's drift, in particle order.
    pub exited: &'a [Exit],
    /// Particles a model moved to a new place (an insertion): the neighbour list finds their
    /// new pairs from its cells until its next build.
    pub jumped: &'a mut Vec<usize>,
}

/// The region at the end of a step.
pub struct EndOfStep<'a> {
    pub bx: &'a SimBox,
    pub faces: &'a [FaceBoundary],
    pub p: &'a Particles,
}

/// A boundary model. Every hook has a no-op default; state a later step depends on goes
/// through `save_state` / `restore_state` (checkpoints).
pub trait BoundaryModel: Send + Sync {
    /// The model for the region's faces, None if no face uses it.
    fn build(setup: &Setup) -> Option<Self>
    where
        Self: Sized;

    /// What the model is (one short label, e.g. `reflection (Eq. 6)`) and the face slots it
    /// acts at (`coupler check` lists them: docs/boundaries.md, "What a region models").
    fn describe(&self, faces: &[FaceBoundary]) -> (&'static str, Vec<bool>);

    /// A particle is beyond face `face` (slot `c.slot`) after the drift.
    fn post_drift(&self, _face: &FaceBoundary, _bx: &SimBox, _c: &mut Crossing) {}

    /// After the drift, before the pair forces at t + dt.
    fn pre_force(&mut self, _ctx: &mut PreForce<'_>) {}

    /// Add the force on a particle near a face to `f`.
    fn external_force(&self, _at: &Near<'_>, _f: &mut [f64; 3]) {}

    /// After the second half kick.
    fn end_of_step(&mut self, _ctx: &EndOfStep<'_>) {}

    /// A new sampling window starts.
    fn reset_window(&mut self) {}

    /// The model's state for a checkpoint (empty: none).
    fn save_state(&self) -> Result<Vec<u8>, String> {
        Ok(Vec::new())
    }

    /// Restore a state from [`BoundaryModel::save_state`].
    fn restore_state(&mut self, _state: &[u8]) -> Result<(), String> {
        Ok(())
    }
}
