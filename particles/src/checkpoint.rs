//! Checkpoint of a [`System`]: everything its future trajectory depends on — particles with
//! their tags, velocities and forces (the first half kick of the next step uses them), the
//! Verlet list as built (its pair order and the particle order it sorted, so that forces are
//! summed in the same order, and the positions it measures displacements from), step and force
//! counters (they key the pair noise), per face the target velocities, the sampling
//! accumulators and every boundary model's own state ([`crate::fix::BoundaryModel::save_state`]:
//! adaptive shear, flux balance, insertion stream and placer). What the case determines (box,
//! pair force, which models, body force, pressure tables) is rebuilt from the case and checked
//! against the file.

use super::{System, SystemError};
use crate::fix::Exit;
use crate::force::PairForce;
use crate::sampling::SampleGrid;
use crate::storage::Particles;
use crate::verlet::VerletList;
use serde::{Deserialize, Serialize};

/// A model's name and state.
type ModelState = (String, Vec<u8>);

#[derive(Serialize)]
struct StateRef<'a> {
    box_len: [f64; 3],
    dt: f64,
    seed: u64,
    p: &'a Particles,
    nlist: &'a VerletList,
    step: u64,
    force_evals: u64,
    faces: Vec<&'a Vec<[f64; 3]>>,
    grid: &'a SampleGrid,
    sampling: bool,
    pv: &'a [Vec<f64>; 3],
    exited: &'a Vec<Exit>,
    forces_ready: bool,
    moved2: Option<f64>,
    models: Vec<ModelState>,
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
    faces: Vec<Vec<[f64; 3]>>,
    grid: SampleGrid,
    sampling: bool,
    pv: [Vec<f64>; 3],
    exited: Vec<Exit>,
    forces_ready: bool,
    moved2: Option<f64>,
    models: Vec<ModelState>,
}

fn bad(reason: impl std::fmt::Display) -> SystemError {
    SystemError::Invalid(format!("checkpoint: {reason}"))
}

impl<F: PairForce> System<F> {
    /// Write the state (bincode) to `out`.
    pub fn save_state(&self, out: &mut dyn std::io::Write) -> Result<(), SystemError> {
        let models = self
            .models
            .iter()
            .map(|m| Ok((m.name().to_string(), m.save_state()?)))
            .collect::<Result<Vec<_>, String>>()
            .map_err(bad)?;
        let s = StateRef {
            box_len: self.bx.len,
            dt: self.integ.dt,
            seed: self.seed,
            p: &self.p,
            nlist: &self.nlist,
            step: self.step,
            force_evals: self.force_evals,
            faces: self.faces.iter().map(|f| &f.velocity).collect(),
            grid: &self.grid,
            sampling: self.sampling,
            pv: &self.pv,
            exited: &self.exited,
            forces_ready: self.forces_ready,
            moved2: self.moved2,
            models,
        };
        bincode::serialize_into(out, &s).map_err(bad)
    }

    /// Replace the state with one from [`System::save_state`] of a system built from the same
    /// case; a file of another box, time step, seed, face layout or set of models is refused.
    pub fn restore_state(&mut self, input: &mut dyn std::io::Read) -> Result<(), SystemError> {
        let s: State = bincode::deserialize_from(input).map_err(bad)?;
        let same_faces = s.faces.len() == self.faces.len()
            && s.faces
                .iter()
                .zip(&self.faces)
                .all(|(a, b)| a.len() == b.velocity.len());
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
        let names = |m: &mut dyn Iterator<Item = String>| m.collect::<Vec<_>>().join(", ");
        let theirs = names(&mut s.models.iter().map(|m| m.0.clone()));
        let ours = names(&mut self.models.iter().map(|m| m.name().to_string()));
        if theirs != ours {
            return Err(bad(format!(
                "written with the boundary models [{theirs}]; this region has [{ours}]"
            )));
        }
        for (m, (name, state)) in self.models.iter_mut().zip(&s.models) {
            m.restore_state(state)
                .map_err(|e| bad(format!("boundary model {name}: {e}")))?;
        }
        for (f, v) in self.faces.iter_mut().zip(s.faces) {
            f.velocity = v;
        }
        self.p = s.p;
        self.nlist = s.nlist;
        self.step = s.step;
        self.force_evals = s.force_evals;
        self.grid = s.grid;
        self.sampling = s.sampling;
        self.pv = s.pv;
        self.exited = s.exited;
        self.forces_ready = s.forces_ready;
        self.moved2 = s.moved2;
        Ok(())
    }
}
