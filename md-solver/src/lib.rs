//! MD physics of triple-decker (Fedosov & Karniadakis 2009, §2.1): Lennard-Jones truncated at
//! r_c with the DPD thermostat (k = 1), the fluid presets of Tables 1 and 2, and the MD region
//! (a [`particles::FluidRegion`] of [`MdFluid`]) with USHER insertion. The calibration runs (viscosity,
//! pressure-force table, benchmark), the command line and the coupled-run region are shared
//! with `dpd-solver` in [`particles::cli`], through the [`particles::cli::ParticleFluid`] impl
//! of [`MdFluid`].

#![allow(clippy::needless_range_loop)] // index loops over x/y/z components read best here

pub mod lattice;
pub mod lennard_jones;
pub mod particle_fluid;
pub mod region;
pub mod usher;

pub use lattice::fill_lattice;
pub use lennard_jones::{LjForce, MdFluid};
pub use particles::bench::BenchResult;
pub use particles::cli::{bench, measure_viscosity};
pub use particles::fluid_region::{pressure_table, RegionError};
pub use particles::viscosity::{ViscosityParams, ViscosityResult};
pub use region::{min_pair_distance, potential_energy, MdRegion, MdRegionSpec};
pub use usher::{Usher, UsherParams, UsherRecord, UsherStats, UsherTarget};
