//! The MD region: a [`FluidRegion`] of the LJ fluid with USHER insertion at coupled faces,
//! and the LJ energy diagnostics.

use crate::lennard_jones::{LjForce, MdFluid};
use crate::usher::{Usher, UsherParams, UsherStats};
use particles::fluid_region::{FluidRegion, RegionError, RegionFluid, RegionSpec};
use particles::{FaceKind, System};
use std::ops::{Deref, DerefMut};
use std::sync::{Arc, Mutex};

/// Everything needed to build an [`MdRegion`]: the region spec (its fields through `Deref`)
/// and the USHER parameters for insertions at coupled faces.
#[derive(Clone, Debug)]
pub struct MdRegionSpec {
    pub region: RegionSpec<MdFluid>,
    /// USHER parameters for insertions at coupled faces.
    pub usher: UsherParams,
}

impl MdRegionSpec {
    /// A periodic box of `fluid` (defaults of [`RegionSpec::new`]), USHER tuned to the fluid.
    pub fn new(fluid: MdFluid, box_len: [f64; 3]) -> Self {
        Self::from_region(RegionSpec::new(fluid, box_len))
    }

    /// The region spec `region` with USHER tuned to its fluid.
    pub fn from_region(region: RegionSpec<MdFluid>) -> Self {
        Self {
            usher: UsherParams::for_fluid(&region.fluid),
            region,
        }
    }

    /// Walls normal to y at y=0 (velocity `v0`) and y=L_y (velocity `v1`).
    pub fn with_y_walls(self, v0: [f64; 3], v1: [f64; 3]) -> Self {
        Self {
            region: self.region.with_y_walls(v0, v1),
            ..self
        }
    }
}

impl Deref for MdRegionSpec {
    type Target = RegionSpec<MdFluid>;
    fn deref(&self) -> &Self::Target {
        &self.region
    }
}

impl DerefMut for MdRegionSpec {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.region
    }
}

/// Total LJ potential energy (each pair once) from the neighbour list of the last force
/// evaluation, which is current after a completed step. `shifted`: U(r) - U(r_c).
pub fn potential_energy(sys: &System<LjForce>, shifted: bool) -> f64 {
    if !sys.nlist.is_current(sys.p.len()) {
        return f64::NAN;
    }
    let mut e = 0.0;
    sys.for_each_pair(sys.pf.rc, |_, _, _, r2| {
        if r2 > 0.0 {
            e += if shifted {
                sys.pf.energy_shifted(r2)
            } else {
                sys.pf.energy(r2)
            };
        }
    });
    e
}

/// Smallest pair distance in the system (minimum image) among the pairs of the neighbour list
/// (all pairs closer than r_c + skin); infinity if there are none.
pub fn min_pair_distance(sys: &System<LjForce>) -> f64 {
    if !sys.nlist.is_current(sys.p.len()) {
        return f64::NAN;
    }
    let mut m = f64::INFINITY;
    sys.for_each_pair(f64::INFINITY, |_, _, _, r2| m = m.min(r2));
    m.sqrt()
}

/// An MD region: the fluid region (system, sampling, fluid; through `Deref`) plus its USHER
/// counters.
pub struct MdRegion {
    pub region: FluidRegion<MdFluid>,
    usher: Option<Arc<Mutex<UsherStats>>>,
}

impl MdRegion {
    /// Build the region and fill it at the fluid's density (jittered lattice, Maxwellian at
    /// k_BT). Coupled faces get USHER insertion.
    pub fn new(spec: MdRegionSpec) -> Result<Self, RegionError> {
        let coupled = spec.faces.iter().any(|f| f.kind == FaceKind::Coupled);
        let mut region = FluidRegion::new(spec.region)?;
        let usher = if coupled {
            let u = Usher::new(region.fluid.force(), spec.usher);
            let stats = u.stats();
            region.sys.set_placer(Box::new(u))?;
            Some(stats)
        } else {
            None
        };
        Ok(Self { region, usher })
    }

    /// The system, e.g. for a coupled-run adapter (the USHER counters stay readable through
    /// [`MdRegion::usher_handle`]).
    pub fn into_system(self) -> System<LjForce> {
        self.region.region.sys
    }

    /// USHER counters (None if the region has no coupled face).
    pub fn usher_stats(&self) -> Option<UsherStats> {
        self.usher
            .as_ref()
            .map(|s| s.lock().expect("usher stats").clone())
    }

    /// Shared handle on the USHER counters, still valid after `sys` is moved out (e.g. into a
    /// coupled-run adapter).
    pub fn usher_handle(&self) -> Option<Arc<Mutex<UsherStats>>> {
        self.usher.clone()
    }

    /// Total LJ potential energy at the current state (see [`potential_energy`]).
    pub fn potential_energy(&self, shifted: bool) -> f64 {
        potential_energy(&self.sys, shifted)
    }

    /// Kinetic energy sum v^2 / 2 (unit mass).
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.sys.p;
        0.5 * (0..p.len())
            .map(|i| p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i])
            .sum::<f64>()
    }
}

impl Deref for MdRegion {
    type Target = FluidRegion<MdFluid>;
    fn deref(&self) -> &Self::Target {
        &self.region
    }
}

impl DerefMut for MdRegion {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.region
    }
}
