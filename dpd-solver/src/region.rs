//! The DPD region model as a library type: a fluid in a box with per-face boundary specs.

use crate::fluid::{DpdFluid, DpdForce};
use particles::pressure_tabulation::TabulationParams;
use particles::region::{self, ParticleRegion, RegionBuild, TableFluid};
use particles::{Face, FaceSpec, PressureTable, SystemError};
use std::ops::{Deref, DerefMut};
use std::path::PathBuf;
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
    region::pressure_table_key(&fluid.key(), dt, tp)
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
    let key = fluid.key();
    let tf = TableFluid {
        key: &key,
        kbt: fluid.kbt,
        density: fluid.density,
    };
    Ok(region::pressure_table(
        tf,
        fluid.force(),
        dt,
        seed,
        threads,
        cache_dir,
        tp,
    )?)
}

/// A DPD region: the particle region (system, sampling; its calls through `Deref`) plus its
/// fluid.
pub struct DpdRegion {
    pub region: ParticleRegion<DpdForce>,
    pub fluid: DpdFluid,
}

impl DpdRegion {
    /// Build the region and fill it at the fluid's density with a Maxwellian at k_BT.
    pub fn new(spec: DpdRegionSpec) -> Result<Self, RegionError> {
        spec.fluid.validate().map_err(RegionError::Fluid)?;
        let fl = &spec.fluid;
        let b = RegionBuild {
            box_len: spec.box_len,
            faces: &spec.faces,
            seed: spec.seed,
            dt: spec.dt,
            lambda: spec.lambda,
            threads: spec.threads,
            kbt: fl.kbt,
            density: fl.density,
            insertion_layer: 0.5 * fl.rc,
            sample_res: spec.sample_res,
        };
        let mut region = ParticleRegion::build(fl.force(), &b, spec.sample_cell, || {
            let seed = spec.seed ^ 0x7ab1e;
            let dir = spec.cache_dir.clone();
            pressure_table(fl, spec.dt, seed, spec.threads, dir, &spec.tabulation).map(|t| t.0)
        })?;
        region.sys.fill_density();
        Ok(Self {
            region,
            fluid: spec.fluid,
        })
    }
}

impl Deref for DpdRegion {
    type Target = ParticleRegion<DpdForce>;
    fn deref(&self) -> &Self::Target {
        &self.region
    }
}

impl DerefMut for DpdRegion {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.region
    }
}
