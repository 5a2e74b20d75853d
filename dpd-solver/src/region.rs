//! The DPD region model as a library type: a fluid in a box with per-face boundary specs.

use crate::fluid::{DpdFluid, DpdForce};
use particles::pressure_force::TabulationParams;
use particles::{
    AdaptiveShear, BodyForce, Face, FaceSpec, GrootWarren, PressureTable, Sample, SimBox, System,
    SystemConfig, SystemError,
};
use std::path::PathBuf;
use std::sync::Arc;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum RegionError {
    #[error("invalid fluid: {0}")]
    Fluid(String),
    #[error(transparent)]
    System(#[from] SystemError),
}

/// Everything needed to build a [`DpdRegion`].
#[derive(Clone, Debug)]
pub struct DpdRegionSpec {
    pub fluid: DpdFluid,
    pub box_len: [f64; 3],
    /// Non-periodic faces; an axis with faces is bounded, others periodic.
    pub faces: Vec<FaceSpec>,
    pub seed: u64,
    pub dt: f64,
    pub lambda: f64,
    pub threads: usize,
    /// Cache directory for F_p(h) tables (None: default).
    pub cache_dir: Option<PathBuf>,
    /// Sampling cell size (x, y) around each requested point.
    pub sample_cell: [f64; 2],
    /// Resolution of the sampling grid.
    pub sample_res: f64,
    /// Tabulation run for F_p(h), if a face needs it and no table is cached.
    pub tabulation: TabulationParams,
}

impl DpdRegionSpec {
    pub fn new(fluid: DpdFluid, box_len: [f64; 3]) -> Self {
        Self {
            fluid,
            box_len,
            faces: Vec::new(),
            seed: 1,
            dt: 0.005,
            lambda: 0.5,
            threads: 0,
            cache_dir: None,
            sample_cell: [1.0, 1.0],
            sample_res: 0.5,
            tabulation: TabulationParams::default(),
        }
    }

    /// Walls normal to y at y=0 (velocity `v0`) and y=L_y (velocity `v1`).
    pub fn with_y_walls(mut self, v0: [f64; 3], v1: [f64; 3]) -> Self {
        self.faces = vec![FaceSpec::wall(Face::YLo, v0), FaceSpec::wall(Face::YHi, v1)];
        self
    }
}

/// Cache key of the F_p(h) table of a fluid at a time step.
pub fn pressure_table_key(fluid: &DpdFluid, dt: f64, tp: &TabulationParams) -> String {
    format!(
        "{} dt={:?} | fictitious-plane v1 box={:?} equil={} steps={} every={} nbins={}",
        fluid.key(),
        dt,
        tp.box_len,
        tp.equil_steps,
        tp.steps,
        tp.every,
        tp.nbins
    )
}

/// Load (or tabulate and cache) F_p(h) for a fluid. Returns the table and whether it was cached.
pub fn pressure_table(
    fluid: &DpdFluid,
    dt: f64,
    seed: u64,
    threads: usize,
    cache_dir: Option<PathBuf>,
    tp: &TabulationParams,
) -> Result<(PressureTable, bool), RegionError> {
    fluid.validate().map_err(RegionError::Fluid)?;
    let dir = cache_dir.unwrap_or_else(PressureTable::default_cache_dir);
    let key = pressure_table_key(fluid, dt, tp);
    let cfg = SystemConfig {
        integrator: GrootWarren::new(dt),
        seed,
        threads,
        kbt: fluid.kbt,
        density: fluid.density,
        ..SystemConfig::default()
    };
    Ok(PressureTable::load_or_make(&dir, &key, || {
        PressureTable::measure(&key, fluid.force(), cfg, tp)
    })?)
}

/// A DPD region: the particle system plus its fluid.
pub struct DpdRegion {
    pub sys: System<DpdForce>,
    pub fluid: DpdFluid,
    pub sample_cell: [f64; 2],
}

impl DpdRegion {
    /// Build the region and fill it at the fluid's density with a Maxwellian at k_BT.
    pub fn new(spec: DpdRegionSpec) -> Result<Self, RegionError> {
        spec.fluid.validate().map_err(RegionError::Fluid)?;
        let mut periodic = [true; 3];
        for f in &spec.faces {
            periodic[f.face.axis()] = false;
        }
        let bx = SimBox::new(spec.box_len, periodic);
        let cfg = SystemConfig {
            integrator: GrootWarren::new(spec.dt).with_lambda(spec.lambda),
            seed: spec.seed,
            threads: spec.threads,
            kbt: spec.fluid.kbt,
            density: spec.fluid.density,
            insertion_layer: 0.5 * spec.fluid.rc,
            sample_res: spec.sample_res,
            ..SystemConfig::default()
        };
        let needs_table = spec.faces.iter().any(|f| f.pressure);
        let mut sys = System::new(spec.fluid.force(), bx, spec.faces.clone(), cfg)?;
        if needs_table {
            let (t, _) = pressure_table(
                &spec.fluid,
                spec.dt,
                spec.seed ^ 0x7ab1e,
                spec.threads,
                spec.cache_dir.clone(),
                &spec.tabulation,
            )?;
            let t = Arc::new(t);
            for fb in sys.faces.iter_mut() {
                if fb.spec.pressure {
                    fb.pressure = Some(t.clone());
                }
            }
        }
        sys.fill_density();
        Ok(Self {
            sys,
            fluid: spec.fluid,
            sample_cell: spec.sample_cell,
        })
    }

    /// Set the target boundary velocity of every bin of a face.
    pub fn set_face_bins(
        &mut self,
        face: Face,
        velocities: &[[f64; 3]],
    ) -> Result<(), RegionError> {
        Ok(self.sys.set_face_bins(face, velocities)?)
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
