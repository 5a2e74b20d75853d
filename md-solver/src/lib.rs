//! MD physics of triple-decker (Fedosov & Karniadakis 2009, §2.1): Lennard-Jones truncated at
//! r_c with the DPD thermostat (k = 1), the fluid presets of Tables 1 and 2, and the MD region
//! model with its boundaries and USHER insertion. The calibration runs (viscosity,
//! pressure-force table, benchmark), the command line and the coupled-run region are shared
//! with `dpd-solver` in [`particles::cli`], through the [`particles::cli::ParticleFluid`] impl
//! of [`MdFluid`].

#![allow(clippy::needless_range_loop)] // index loops over x/y/z components read best here

pub mod lennard_jones;
pub mod region;
pub mod usher;

pub use lennard_jones::{LjForce, MdFluid};
pub use particles::bench::BenchResult;
pub use particles::cli::{bench, measure_viscosity};
pub use particles::viscosity::{ViscosityParams, ViscosityResult};
pub use region::{
    fill_lattice, min_pair_distance, potential_energy, pressure_table, MdRegion, MdRegionSpec,
    RegionError,
};
pub use usher::{Usher, UsherParams, UsherRecord, UsherStats, UsherTarget};
