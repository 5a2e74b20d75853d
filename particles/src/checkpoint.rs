//! Checkpoint of a [`System`]: everything its future trajectory depends on — particles with
//! their tags, velocities and forces (the first half kick of the next step uses them), the
//! Verlet list as built (its pair order and the particle order it sorted, so that forces are
//! summed in the same order, and the positions it measures displacements from), step and force
//! counters (they key the pair noise), the stream generator of insertions, per face the target
//! velocities and the adaptive shear state, the flux balance, the sampling accumulators and
//! the insertion placer's state. What the case determines (box, pair force, faces' models,
//! body force, pressure tables) is rebuilt from the case and checked against the file.

use super::{System, SystemError};
use crate::adaptive_shear::AdaptiveShear;
use crate::force::PairForce;
use crate::insertion::FluxBalance;
use crate::rng::StreamRng;
use crate::sampling::SampleGrid;
use crate::storage::Particles;
use crate::verlet::VerletList;
use serde::{Deserialize, Serialize};

#[derive(Serialize)]
struct FaceRef<'a> {
    velocity: &'a Vec<[f64; 3]>,
    shear: Option<&'a AdaptiveShear>,
}

#[derive(Serialize)]
struct StateRef<'a> {
    box_len: [f64; 3],
    dt: f64,
    seed: u64,
    p: &'a Particles,
    nlist: &'a VerletList,
    step: u64,
    force_evals: u64,
    faces: Vec<FaceRef<'a>>,
    grid: &'a SampleGrid,
    sampling: bool,
    flux: &'a FluxBalance,
    rng: &'a StreamRng,
    pv: &'a [Vec<f64>; 3],
    exited: &'a Vec<(usize, usize, usize)>,
    forces_ready: bool,
    moved2: Option<f64>,
    placer: Option<Vec<u8>>,
}

/// The owned twin of [`FaceRef`] (same fields in the same order).
#[derive(Deserialize)]
struct FaceState {
    velocity: Vec<[f64; 3]>,
    shear: Option<AdaptiveShear>,
}

/// The owned twin of [`StateRef`] (same fields in the same order).
#[derive(Deserialize)]
struct State {
    box_len: [f64; 3],
    dt: f64,
    seed: u64,
    p: Particles,
    nlist: VerletList,
    step: u64,
    force_evals: u64,
    faces: Vec<FaceState>,
    grid: SampleGrid,
    sampling: bool,
    flux: FluxBalance,
    rng: StreamRng,
    pv: [Vec<f64>; 3],
    exited: Vec<(usize, usize, usize)>,
    forces_ready: bool,
    moved2: Option<f64>,
    placer: Option<Vec<u8>>,
}

fn bad(reason: impl std::fmt::Display) -> SystemError {
    SystemError::Invalid(format!("checkpoint: {reason}"))
}

impl<F: PairForce> System<F> {
    /// Write the state (bincode) to `out`.
    pub fn save_state(&self, out: &mut dyn std::io::Write) -> Result<(), SystemError> {
        let s = StateRef {
            box_len: self.bx.len,
            dt: self.integ.dt,
            seed: self.seed,
            p: &self.p,
            nlist: &self.nlist,
            step: self.step,
            force_evals: self.force_evals,
            faces: self
                .faces
                .iter()
                .map(|f| FaceRef {
                    velocity: &f.velocity,
                    shear: f.shear.as_ref(),
                })
                .collect(),
            grid: &self.grid,
            sampling: self.sampling,
            flux: &self.flux,
            rng: &self.rng,
            pv: &self.pv,
            exited: &self.exited,
            forces_ready: self.forces_ready,
            moved2: self.moved2,
            placer: self.placer.as_ref().map(|p| p.save_state()),
        };
        bincode::serialize_into(out, &s).map_err(bad)
    }

    /// Replace the state with one from [`System::save_state`] of a system built from the same
    /// case; a file of another box, time step, seed or face layout is refused.
    pub fn restore_state(&mut self, input: &mut dyn std::io::Read) -> Result<(), SystemError> {
        let s: State = bincode::deserialize_from(input).map_err(bad)?;
        let same_faces = s.faces.len() == self.faces.len()
            && s.faces.iter().zip(&self.faces).all(|(a, b)| {
                a.velocity.len() == b.velocity.len() && a.shear.is_some() == b.shear.is_some()
            });
        if s.box_len != self.bx.len || s.dt != self.integ.dt || s.seed != self.seed || !same_faces {
            return Err(bad(format!(
                "written for box {:?}, dt {}, seed {} and {} faces; this region has box {:?}, dt {}, seed {} and {} faces",
                s.box_len,
                s.dt,
                s.seed,
                s.faces.len(),
                self.bx.len,
                self.integ.dt,
                self.seed,
                self.faces.len()
            )));
        }
        if s.placer.is_some() != self.placer.is_some() {
            return Err(bad("the insertion placer differs from the region's"));
        }
        if let (Some(p), Some(b)) = (self.placer.as_mut(), &s.placer) {
            p.restore_state(b).map_err(bad)?;
        }
        for (f, st) in self.faces.iter_mut().zip(s.faces) {
            f.velocity = st.velocity;
            f.shear = st.shear;
        }
        self.p = s.p;
        self.nlist = s.nlist;
        self.step = s.step;
        self.force_evals = s.force_evals;
        self.grid = s.grid;
        self.sampling = s.sampling;
        self.flux = s.flux;
        self.rng = s.rng;
        self.pv = s.pv;
        self.exited = s.exited;
        self.forces_ready = s.forces_ready;
        self.moved2 = s.moved2;
        Ok(())
    }
}
