//! The MD region model as a library type: an LJ fluid in a box with per-face boundary specs,
//! USHER insertion at coupled faces.

use crate::lennard_jones::{LjForce, MdFluid};
use crate::usher::{Usher, UsherParams, UsherStats};
use particles::pressure_tabulation::TabulationParams;
use particles::region::{self, ParticleRegion, RegionBuild, TableFluid};
use particles::rng::StreamRng;
use particles::{Face, FaceKind, FaceSpec, Particles, PressureTable, System, SystemError};
use std::ops::{Deref, DerefMut};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum RegionError {
    #[error("invalid fluid: {0}")]
    Fluid(String),
    #[error(transparent)]
    System(#[from] SystemError),
}

/// Everything needed to build an [`MdRegion`].
#[derive(Clone, Debug)]
pub struct MdRegionSpec {
    pub fluid: MdFluid,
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
    /// Thickness of the insertion/deletion layer (default 0.5 r_c).
    pub insertion_layer: Option<f64>,
    /// USHER parameters for insertions at coupled faces.
    pub usher: UsherParams,
}

impl MdRegionSpec {
    pub fn new(fluid: MdFluid, box_len: [f64; 3]) -> Self {
        Self {
            usher: UsherParams::for_fluid(&fluid),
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
            tabulation: md_tabulation(),
            insertion_layer: None,
        }
    }

    /// Walls normal to y at y=0 (velocity `v0`) and y=L_y (velocity `v1`).
    pub fn with_y_walls(mut self, v0: [f64; 3], v1: [f64; 3]) -> Self {
        self.faces = vec![FaceSpec::wall(Face::YLo, v0), FaceSpec::wall(Face::YHi, v1)];
        self
    }
}

/// Tabulation run for MD fluids: as the engine default but with 2000 equilibration steps,
/// because the tabulation starts from uniformly random positions (capped LJ overlaps heat the
/// fluid, and the thermostat needs ~10 time units to remove that heat).
pub fn md_tabulation() -> TabulationParams {
    TabulationParams {
        equil_steps: 2000,
        ..TabulationParams::default()
    }
}

/// The tabulation box must hold 2 r_c per axis; grow the default box for long cutoffs.
fn tabulation_for(fluid: &MdFluid, tp: &TabulationParams) -> TabulationParams {
    let mut t = tp.clone();
    for l in t.box_len.iter_mut() {
        *l = l.max(3.0 * fluid.rc);
    }
    t
}

/// Load (or tabulate and cache) F_p(h) for a fluid. Returns the table and whether it was cached.
pub fn pressure_table(
    fluid: &MdFluid,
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
    let tp = tabulation_for(fluid, tp);
    Ok(region::pressure_table(
        tf,
        fluid.force(),
        dt,
        seed,
        threads,
        cache_dir,
        &tp,
    )?)
}

/// Path of the cached table for the CLI.
pub fn pressure_table_path(dir: &std::path::Path, fluid: &MdFluid, dt: f64) -> PathBuf {
    let tp = tabulation_for(fluid, &md_tabulation());
    region::pressure_table_path(dir, &fluid.key(), dt, &tp)
}

/// Fill `sys` with `n` particles on a jittered simple-cubic lattice (random subset of the
/// sites) with Maxwellian velocities at `kbt` and zero total momentum. LJ needs this instead of
/// the engine's uniformly random fill, which creates overlaps.
pub fn fill_lattice(sys: &mut System<LjForce>, n: usize, kbt: f64, seed: u64) {
    let bx = sys.bx;
    let mut rng = StreamRng::new(seed, 0x1a77);
    let a0 = (bx.volume() / n.max(1) as f64).cbrt();
    let mut m = [0usize; 3];
    for k in 0..3 {
        m[k] = ((bx.len[k] / a0).ceil() as usize).max(1);
    }
    while m[0] * m[1] * m[2] < n {
        let k = (0..3)
            .max_by(|&i, &j| {
                (bx.len[i] / m[i] as f64)
                    .partial_cmp(&(bx.len[j] / m[j] as f64))
                    .unwrap()
            })
            .unwrap();
        m[k] += 1;
    }
    let d = [
        bx.len[0] / m[0] as f64,
        bx.len[1] / m[1] as f64,
        bx.len[2] / m[2] as f64,
    ];
    let total = m[0] * m[1] * m[2];
    let mut sites: Vec<usize> = (0..total).collect();
    // partial Fisher-Yates: the first n entries are a uniform random subset
    for i in 0..n.min(total) {
        let j = i + rng.below(total - i);
        sites.swap(i, j);
    }
    let mut p = Particles::with_capacity(n);
    let sd = kbt.sqrt();
    let mut vel = Vec::with_capacity(n);
    for &s in &sites[..n] {
        let idx = [s / (m[1] * m[2]), (s / m[2]) % m[1], s % m[2]];
        let mut pos = [0.0; 3];
        for k in 0..3 {
            let jit = 0.1 * (rng.uniform() - 0.5);
            pos[k] = bx.lo[k] + (idx[k] as f64 + 0.5 + jit) * d[k];
        }
        vel.push([
            sd * rng.gaussian(),
            sd * rng.gaussian(),
            sd * rng.gaussian(),
        ]);
        p.push(pos, [0.0; 3]);
    }
    let mut mean = [0.0; 3];
    for v in &vel {
        for k in 0..3 {
            mean[k] += v[k] / n as f64;
        }
    }
    for (i, v) in vel.iter().enumerate() {
        p.set_vel(i, [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]]);
    }
    sys.p = p;
    sys.invalidate_forces();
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

/// An MD region: the particle region (system, sampling; its calls through `Deref`) plus its
/// fluid and USHER counters.
pub struct MdRegion {
    pub region: ParticleRegion<LjForce>,
    pub fluid: MdFluid,
    usher: Option<Arc<Mutex<UsherStats>>>,
}

impl MdRegion {
    /// Build the region and fill it at the fluid's density (jittered lattice, Maxwellian at
    /// k_BT). Coupled faces get USHER insertion.
    pub fn new(spec: MdRegionSpec) -> Result<Self, RegionError> {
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
            insertion_layer: spec.insertion_layer.unwrap_or(0.5 * fl.rc),
            sample_res: spec.sample_res,
        };
        let mut region = ParticleRegion::build(fl.force(), &b, spec.sample_cell, || {
            let seed = spec.seed ^ 0x7ab1e;
            let dir = spec.cache_dir.clone();
            pressure_table(fl, spec.dt, seed, spec.threads, dir, &spec.tabulation).map(|t| t.0)
        })?;
        let sys = &mut region.sys;
        let usher = if spec.faces.iter().any(|f| f.kind == FaceKind::Coupled) {
            let u = Usher::new(fl.force(), spec.usher.clone());
            let stats = u.stats();
            sys.set_placer(Box::new(u))?;
            Some(stats)
        } else {
            None
        };
        let n = (fl.density * sys.bx.volume()).round() as usize;
        fill_lattice(sys, n, fl.kbt, spec.seed);
        Ok(Self {
            region,
            fluid: spec.fluid,
            usher,
        })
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
    type Target = ParticleRegion<LjForce>;
    fn deref(&self) -> &Self::Target {
        &self.region
    }
}

impl DerefMut for MdRegion {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.region
    }
}
