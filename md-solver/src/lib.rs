//! MD physics of triple-decker (Fedosov & Karniadakis 2009, §2.1): Lennard-Jones truncated at
//! r_c with the DPD thermostat (k = 1), the fluid presets of Tables 1 and 2, the MD region model
//! with its boundaries and USHER insertion, and calibration runs (viscosity, pressure-force
//! table, benchmark).

#![allow(clippy::needless_range_loop)] // index loops over x/y/z components read best here

pub mod bench;
pub mod coupled;
pub mod lennard_jones;
pub mod region;
pub mod usher;
pub mod viscosity;

pub use bench::{bench, BenchResult};
pub use lennard_jones::{LjForce, MdFluid};
pub use region::{
    fill_lattice, min_pair_distance, potential_energy, pressure_table, MdRegion, MdRegionSpec,
    RegionError,
};
pub use usher::{Usher, UsherParams, UsherRecord, UsherStats, UsherTarget};
pub use viscosity::{measure_viscosity, ViscosityParams, ViscosityResult};
