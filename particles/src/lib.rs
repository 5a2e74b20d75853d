//! Shared particle engine for the MD and DPD regions of triple-decker: structure-of-arrays
//! storage with persistent tags, cell and Verlet lists, a deterministic parallel force loop over a
//! [`PairForce`], the Groot–Warren integrator, counter-based pair noise, and the boundary
//! models of Fedosov & Karniadakis (2009) §2.1.2 as plug-ins ([`fix`]): specular reflection (6),
//! adaptive shear force (5), boundary pressure force (7), insertion/deletion, and bin sampling.

#![allow(clippy::needless_range_loop)] // index loops over x/y/z components read best here

pub mod adaptive_shear;
pub mod bench;
pub mod body_force;
pub mod boundary;
pub mod case_keys;
pub mod cell_list;
pub mod cli;
pub mod coupled;
mod coupled_checkpoint;
mod drift;
pub mod eos;
pub mod error;
pub mod face;
pub mod fix;
pub mod fix_adaptive_shear;
pub mod fix_insertion;
pub mod fix_pressure;
pub mod fix_reflection;
pub mod fix_registry;
pub mod fluid_region;
pub mod force;
pub mod health;
pub mod hot_pool;
pub mod initial_flow;
pub mod insertion;
pub mod integrator;
mod list_build;
pub mod open_boundary;
mod pair_pass;
pub mod pressure_force;
pub mod pressure_tabulation;
pub mod reflection;
pub mod region;
pub mod rng;
pub mod sampling;
pub mod simbox;
pub mod simd;
mod slab;
pub mod stage_timers;
pub mod storage;
pub mod system;
pub mod verlet;
pub mod viscosity;

pub use adaptive_shear::{AdaptiveShear, AdaptiveShearParams};
pub use body_force::BodyForce;
pub use boundary::{FaceBoundary, FaceKind, FaceSpec, InsertionParams};
pub use cell_list::CellList;
pub use error::SystemError;
pub use face::Face;
pub use fix::BoundaryModel;
pub use fix_registry::Model;
pub use fluid_region::{FluidRegion, RegionError, RegionFluid, RegionSpec};
pub use force::{GatherParams, PairForce, PairNoise, PairOut};
pub use insertion::{FluxBalance, InsertionPlacer, InsertionSite, PlacementStats};
pub use integrator::GrootWarren;
pub use open_boundary::OpenBoundaryReport;
pub use pressure_force::PressureTable;
pub use region::{ParticleRegion, RegionBuild};
pub use sampling::{Sample, SampleGrid};
pub use simbox::SimBox;
pub use storage::Particles;
pub use system::{System, SystemConfig};
pub use verlet::VerletList;
