//! The region of a particle solver, generic over its fluid: the [`RegionFluid`] a solver crate
//! implements (parameters, pair force, initial fill), the [`RegionSpec`] a region is built from,
//! the F_p(h) table of Eq. (7) for the fluid, and the [`FluidRegion`] itself (a
//! [`ParticleRegion`] filled at the fluid's density).

use crate::boundary::{Face, FaceSpec};
use crate::error::SystemError;
use crate::force::PairForce;
use crate::pressure_force::PressureTable;
use crate::pressure_tabulation::TabulationParams;
use crate::region::{self, ParticleRegion, RegionBuild, TableFluid};
use crate::system::System;
use std::ops::{Deref, DerefMut};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a fluid region or its pressure table could not be built.
#[derive(Debug, Error)]
pub enum RegionError {
    /// The fluid parameters fail their checks; the reason names the parameter.
    #[error("invalid fluid: {0}")]
    Fluid(String),
    #[error(transparent)]
    System(#[from] SystemError),
}

/// The range checks of a fluid's parameters: `(name, ok)` pairs; the first not ok is the error
/// `fluid parameter NAME out of range`.
pub fn check_ranges(checks: &[(&str, bool)]) -> Result<(), String> {
    match checks.iter().find(|(_, ok)| !ok) {
        Some((n, _)) => Err(format!("fluid parameter {n} out of range")),
        None => Ok(()),
    }
}

/// The fluctuation–dissipation relation of the DPD thermostat, sigma^2 = 2 gamma k_BT (Eq. 10b),
/// to 1e-9 relative (absolute below 2 gamma k_BT = 1).
pub fn check_fluctuation_dissipation(gamma: f64, sigma: f64, kbt: f64) -> Result<(), String> {
    let fdt = 2.0 * gamma * kbt;
    if (sigma * sigma - fdt).abs() > 1e-9 * fdt.max(1.0) {
        return Err(format!(
            "sigma^2 = {} but 2 gamma k_BT = {} (fluctuation-dissipation)",
            sigma * sigma,
            fdt
        ));
    }
    Ok(())
}

/// A particle fluid as a region needs it (unit mass).
pub trait RegionFluid: Clone + std::fmt::Debug + 'static {
    /// The pair force of the fluid.
    type Force: PairForce;

    /// Check the parameters; the reason names the parameter.
    fn validate(&self) -> Result<(), String>;
    /// Canonical parameter text (the cache key of its F_p(h) table).
    fn key(&self) -> String;
    /// The pair force with these parameters.
    fn force(&self) -> Self::Force;
    /// k_B T.
    fn kbt(&self) -> f64;
    /// Number density n.
    fn density(&self) -> f64;
    /// Cutoff r_c.
    fn cutoff(&self) -> f64;

    /// The tabulation run of F_p(h) a region spec starts with.
    fn tabulation() -> TabulationParams {
        TabulationParams::default()
    }

    /// The tabulation run actually made for this fluid from `tp` (e.g. a box grown for a long
    /// cutoff).
    fn tabulation_for(&self, tp: &TabulationParams) -> TabulationParams {
        tp.clone()
    }

    /// Fill the empty `sys` at the fluid's density, velocities Maxwellian at k_BT.
    fn fill(&self, sys: &mut System<Self::Force>, seed: u64) {
        let _ = seed;
        sys.fill_density();
    }
}

/// Everything needed to build a [`FluidRegion`].
#[derive(Clone, Debug)]
pub struct RegionSpec<F> {
    pub fluid: F,
    pub box_len: [f64; 3],
    /// Non-periodic faces; an axis with faces is bounded, others periodic.
    pub faces: Vec<FaceSpec>,
    pub seed: u64,
    pub dt: f64,
    /// Groot–Warren λ.
    pub lambda: f64,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Cache directory for F_p(h) tables (None: default).
    pub cache_dir: Option<PathBuf>,
    /// Sampling cell size (x, y) around each requested point.
    pub sample_cell: [f64; 2],
    /// Resolution of the sampling grid.
    pub sample_res: f64,
    /// Tabulation run for F_p(h), if a face needs it and no table is cached.
    pub tabulation: TabulationParams,
    /// Thickness of the insertion/deletion layer (None: 0.5 r_c).
    pub insertion_layer: Option<f64>,
}

impl<F: RegionFluid> RegionSpec<F> {
    /// A periodic box of `fluid`: seed 1, dt 0.005, λ 0.5, all cores, unit sampling cells.
    pub fn new(fluid: F, box_len: [f64; 3]) -> Self {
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
            tabulation: F::tabulation(),
            insertion_layer: None,
        }
    }

    /// Walls normal to y at y=0 (velocity `v0`) and y=L_y (velocity `v1`).
    pub fn with_y_walls(mut self, v0: [f64; 3], v1: [f64; 3]) -> Self {
        self.faces = vec![FaceSpec::wall(Face::YLo, v0), FaceSpec::wall(Face::YHi, v1)];
        self
    }
}

/// Load (or tabulate with the run `tp` and cache in `cache_dir`) F_p(h) for a fluid. Returns
/// the table and whether it was cached.
pub fn pressure_table<F: RegionFluid>(
    fluid: &F,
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
        kbt: fluid.kbt(),
        density: fluid.density(),
    };
    let tp = fluid.tabulation_for(tp);
    let force = fluid.force();
    Ok(region::pressure_table(
        tf, force, dt, seed, threads, cache_dir, &tp,
    )?)
}

/// Where [`pressure_table`] caches the table of a fluid in `dir` for the fluid's default
/// tabulation run.
pub fn pressure_table_path<F: RegionFluid>(dir: &Path, fluid: &F, dt: f64) -> PathBuf {
    let tp = fluid.tabulation_for(&F::tabulation());
    region::pressure_table_path(dir, &fluid.key(), dt, &tp)
}

/// A particle region of one fluid: the particle region (system, sampling; its calls through
/// `Deref`) plus the fluid.
pub struct FluidRegion<F: RegionFluid> {
    pub region: ParticleRegion<F::Force>,
    pub fluid: F,
}

impl<F: RegionFluid> FluidRegion<F> {
    /// Build the region and fill it at the fluid's density ([`RegionFluid::fill`]).
    pub fn new(spec: RegionSpec<F>) -> Result<Self, RegionError> {
        spec.fluid.validate().map_err(RegionError::Fluid)?;
        let fl = &spec.fluid;
        let b = RegionBuild {
            box_len: spec.box_len,
            faces: &spec.faces,
            seed: spec.seed,
            dt: spec.dt,
            lambda: spec.lambda,
            threads: spec.threads,
            kbt: fl.kbt(),
            density: fl.density(),
            insertion_layer: spec.insertion_layer.unwrap_or(0.5 * fl.cutoff()),
            sample_res: spec.sample_res,
        };
        let mut region = ParticleRegion::build(fl.force(), &b, spec.sample_cell, || {
            let seed = spec.seed ^ 0x7ab1e;
            let dir = spec.cache_dir.clone();
            pressure_table(fl, spec.dt, seed, spec.threads, dir, &spec.tabulation).map(|t| t.0)
        })?;
        fl.fill(&mut region.sys, spec.seed);
        Ok(Self {
            region,
            fluid: spec.fluid,
        })
    }
}

impl<F: RegionFluid> Deref for FluidRegion<F> {
    type Target = ParticleRegion<F::Force>;
    fn deref(&self) -> &Self::Target {
        &self.region
    }
}

impl<F: RegionFluid> DerefMut for FluidRegion<F> {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.region
    }
}
