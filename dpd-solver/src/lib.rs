//! DPD physics of triple-decker (Fedosov & Karniadakis 2009, §2.2): the DPD pair force with
//! weight exponent k, the fluid presets of Tables 1 and 2, the DPD region model with its
//! boundaries, and calibration runs (viscosity, pressure-force table, benchmark).

#![allow(clippy::needless_range_loop)] // index loops over x/y/z components read best here

pub mod bench;
pub mod coupled;
pub mod fluid;
pub mod region;
pub mod viscosity;

pub use bench::{bench, BenchResult};
pub use fluid::{DpdFluid, DpdForce};
pub use region::{pressure_table, DpdRegion, DpdRegionSpec, RegionError};
pub use viscosity::{measure_viscosity, ViscosityParams, ViscosityResult};
