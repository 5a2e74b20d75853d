//! Checkpoint of an [`NsSolver`]: the velocity and pressure fields, the BDF2 history (previous
//! velocity and advection terms), the last corrections and pressure increment (the initial
//! guesses of the next step's solves, so they converge to the same bits), the work arrays
//! (entries a step does not overwrite enter the next step's solves), the Dirichlet data with
//! its flux correction, the step count and time. What the configuration determines (grid,
//! operators, multigrid hierarchies) is rebuilt from the case and checked against the file.

use super::NsSolver;
use crate::boundary::Boundary;
use crate::error::NsError;
use crate::grid::Array2;
use crate::multigrid::SolveStats;
use serde::{Deserialize, Serialize};

#[derive(Serialize)]
struct StateRef<'a> {
    nx: usize,
    ny: usize,
    dt: f64,
    nu: f64,
    active: &'a Vec<bool>,
    bnd: &'a Boundary,
    u: &'a Array2,
    v: &'a Array2,
    u_prev: &'a Array2,
    v_prev: &'a Array2,
    nu_prev: &'a Vec<f64>,
    nv_prev: &'a Vec<f64>,
    have_prev: bool,
    p: &'a Vec<f64>,
    phi: &'a Vec<f64>,
    du: &'a Vec<f64>,
    dv: &'a Vec<f64>,
    work: [&'a Vec<f64>; 7],
    steps: u64,
    time: f64,
    stats: [SolveStats; 3],
    timing: [f64; 3],
}

/// The owned twin of [`StateRef`] (same fields in the same order).
#[derive(Deserialize)]
struct State {
    nx: usize,
    ny: usize,
    dt: f64,
    nu: f64,
    active: Vec<bool>,
    bnd: Boundary,
    u: Array2,
    v: Array2,
    u_prev: Array2,
    v_prev: Array2,
    nu_prev: Vec<f64>,
    nv_prev: Vec<f64>,
    have_prev: bool,
    p: Vec<f64>,
    phi: Vec<f64>,
    du: Vec<f64>,
    dv: Vec<f64>,
    work: [Vec<f64>; 7],
    steps: u64,
    time: f64,
    stats: [SolveStats; 3],
    timing: [f64; 3],
}

fn bad(reason: impl std::fmt::Display) -> NsError {
    NsError::Checkpoint {
        reason: reason.to_string(),
    }
}

impl NsSolver {
    /// Write the state (bincode) to `out`.
    pub fn save_state(&self, out: &mut dyn std::io::Write) -> Result<(), NsError> {
        let s = StateRef {
            nx: self.cfg.nx,
            ny: self.cfg.ny,
            dt: self.cfg.dt,
            nu: self.cfg.nu,
            active: &self.grid.active,
            bnd: &self.bnd,
            u: &self.u,
            v: &self.v,
            u_prev: &self.u_prev,
            v_prev: &self.v_prev,
            nu_prev: &self.nu_prev,
            nv_prev: &self.nv_prev,
            have_prev: self.have_prev,
            p: &self.p,
            phi: &self.phi,
            du: &self.du,
            dv: &self.dv,
            work: [
                &self.nu_cur,
                &self.nv_cur,
                &self.bu,
                &self.bv,
                &self.ru,
                &self.rv,
                &self.div,
            ],
            steps: self.steps,
            time: self.time,
            stats: self.stats,
            timing: self.timing,
        };
        bincode::serialize_into(out, &s).map_err(bad)
    }

    /// Replace the state with one from [`NsSolver::save_state`] of a solver built from the same
    /// configuration; a file of another grid, time step, viscosity or mask is refused.
    pub fn restore_state(&mut self, input: &mut dyn std::io::Read) -> Result<(), NsError> {
        let s: State = bincode::deserialize_from(input).map_err(bad)?;
        let c = &self.cfg;
        if (s.nx, s.ny) != (c.nx, c.ny) || s.dt != c.dt || s.nu != c.nu {
            return Err(bad(format!(
                "written for a {}×{} grid with dt {} and ν {}; this solver has {}×{}, dt {}, ν {}",
                s.nx, s.ny, s.dt, s.nu, c.nx, c.ny, c.dt, c.nu
            )));
        }
        if s.active != self.grid.active {
            return Err(bad("the mask of inactive cells differs from this solver's"));
        }
        let n = c.nx * c.ny;
        let sizes_ok = [&s.nu_prev, &s.nv_prev, &s.p, &s.phi, &s.du, &s.dv]
            .iter()
            .chain(s.work.iter().collect::<Vec<_>>().iter())
            .all(|a| a.len() == n)
            && [
                (&s.u, &self.u),
                (&s.v, &self.v),
                (&s.u_prev, &self.u),
                (&s.v_prev, &self.v),
            ]
            .iter()
            .all(|(a, b)| a.d.len() == b.d.len() && (a.w, a.h) == (b.w, b.h));
        if !sizes_ok {
            return Err(bad("array sizes differ from this solver's grid"));
        }
        self.bnd = s.bnd;
        self.u = s.u;
        self.v = s.v;
        self.u_prev = s.u_prev;
        self.v_prev = s.v_prev;
        self.nu_prev = s.nu_prev;
        self.nv_prev = s.nv_prev;
        self.have_prev = s.have_prev;
        self.p = s.p;
        self.phi = s.phi;
        self.du = s.du;
        self.dv = s.dv;
        [
            self.nu_cur,
            self.nv_cur,
            self.bu,
            self.bv,
            self.ru,
            self.rv,
            self.div,
        ] = s.work;
        self.steps = s.steps;
        self.time = s.time;
        self.stats = s.stats;
        self.timing = s.timing;
        Ok(())
    }
}
