//! A particle region as the solvers drive it: a [`System`] built from a box, its faces and the
//! run settings, with the boundary pressure-force table (7) attached to the faces that ask for
//! it, and the calls of a region driver (boundary bins, body force, stepping, sampling).
//! [`crate::fluid_region::FluidRegion`] wraps it with a fluid's pair force, for every particle
//! solver.

use crate::adaptive_shear::AdaptiveShear;
use crate::body_force::BodyForce;
use crate::boundary::{Face, FaceSpec};
use crate::force::PairForce;
use crate::integrator::GrootWarren;
use crate::pressure_force::PressureTable;
use crate::pressure_tabulation::TabulationParams;
use crate::sampling::Sample;
use crate::simbox::SimBox;
use crate::system::{System, SystemConfig, SystemError};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What a region is built from besides its pair force.
#[derive(Clone, Debug)]
pub struct RegionBuild<'a> {
    pub box_len: [f64; 3],
    /// Non-periodic faces; an axis with faces is bounded, the others periodic.
    pub faces: &'a [FaceSpec],
    pub seed: u64,
    pub dt: f64,
    /// Groot–Warren λ.
    pub lambda: f64,
    pub threads: usize,
    /// Temperature and number density of the fluid.
    pub kbt: f64,
    pub density: f64,
    /// Thickness of the insertion/deletion layer.
    pub insertion_layer: f64,
    /// Resolution of the sampling grid.
    pub sample_res: f64,
}

/// Cache key of the F_p(h) table of a fluid (named by `fluid_key`) at a time step.
pub fn pressure_table_key(fluid_key: &str, dt: f64, tp: &TabulationParams) -> String {
    format!(
        "{} dt={:?} | fictitious-plane v1 box={:?} equil={} steps={} every={} nbins={}",
        fluid_key, dt, tp.box_len, tp.equil_steps, tp.steps, tp.every, tp.nbins
    )
}

/// The fluid a pressure table is measured for.
#[derive(Clone, Copy, Debug)]
pub struct TableFluid<'a> {
    /// Names the fluid's parameters (see [`pressure_table_key`]).
    pub key: &'a str,
    pub kbt: f64,
    pub density: f64,
}

/// Load (or tabulate with `force` and cache in `dir`, default
/// [`PressureTable::default_cache_dir`]) F_p(h) of a fluid at a time step. Returns the table
/// and whether it came from the cache.
pub fn pressure_table<F: PairForce>(
    fluid: TableFluid,
    force: F,
    dt: f64,
    seed: u64,
    threads: usize,
    dir: Option<PathBuf>,
    tp: &TabulationParams,
) -> Result<(PressureTable, bool), SystemError> {
    let dir = dir.unwrap_or_else(PressureTable::default_cache_dir);
    let key = pressure_table_key(fluid.key, dt, tp);
    let cfg = SystemConfig {
        integrator: GrootWarren::new(dt),
        seed,
        threads,
        kbt: fluid.kbt,
        density: fluid.density,
        ..SystemConfig::default()
    };
    PressureTable::load_or_make(&dir, &key, || PressureTable::measure(&key, force, cfg, tp))
}

/// Where [`pressure_table`] caches the table of a fluid in `dir`.
pub fn pressure_table_path(dir: &Path, fluid_key: &str, dt: f64, tp: &TabulationParams) -> PathBuf {
    PressureTable::cache_path(dir, &pressure_table_key(fluid_key, dt, tp))
}

/// A particle region: the system and the sampling cell of its probes.
pub struct ParticleRegion<F: PairForce> {
    pub sys: System<F>,
    /// Sampling cell size (x, y) around each requested point.
    pub sample_cell: [f64; 2],
}

impl<F: PairForce> ParticleRegion<F> {
    /// Build an empty region (the solver fills it); `table` is called once if a face needs the
    /// pressure force.
    pub fn build<E: From<SystemError>>(
        force: F,
        b: &RegionBuild,
        sample_cell: [f64; 2],
        table: impl FnOnce() -> Result<PressureTable, E>,
    ) -> Result<Self, E> {
        let mut periodic = [true; 3];
        for f in b.faces {
            periodic[f.face.axis()] = false;
        }
        let bx = SimBox::new(b.box_len, periodic);
        let cfg = SystemConfig {
            integrator: GrootWarren::new(b.dt).with_lambda(b.lambda),
            seed: b.seed,
            threads: b.threads,
            kbt: b.kbt,
            density: b.density,
            insertion_layer: b.insertion_layer,
            sample_res: b.sample_res,
            ..SystemConfig::default()
        };
        let mut sys = System::new(force, bx, b.faces.to_vec(), cfg)?;
        if b.faces.iter().any(|f| f.pressure) {
            sys.set_pressure_table(Arc::new(table()?));
        }
        Ok(Self { sys, sample_cell })
    }

    /// Set the target boundary velocity of every bin of a face.
    pub fn set_face_bins(
        &mut self,
        face: Face,
        velocities: &[[f64; 3]],
    ) -> Result<(), SystemError> {
        self.sys.set_face_bins(face, velocities)
    }

    /// Adaptive shear state of a face.
    pub fn shear(&self, face: Face) -> Option<&AdaptiveShear> {
        self.sys.shear(face)
    }

    /// Replace the body force.
    pub fn set_body_force(&mut self, b: BodyForce) {
        self.sys.set_body_force(b);
    }

    /// Advance n time steps.
    pub fn step(&mut self, n: usize) {
        self.sys.run(n);
    }

    /// Start a new sampling window.
    pub fn reset_window(&mut self) {
        self.sys.reset_window();
    }

    /// Window statistics at points (x, y) over cells of `sample_cell` size.
    pub fn sample(&self, points: &[[f64; 2]]) -> Vec<Sample> {
        self.sys.sample(points, self.sample_cell)
    }

    pub fn num_particles(&self) -> usize {
        self.sys.p.len()
    }
}
