//! The MD region model as a library type: an LJ fluid in a box with per-face boundary specs,
//! USHER insertion at coupled faces.

use crate::lennard_jones::{LjForce, MdFluid};
use crate::usher::{Usher, UsherParams, UsherStats};
use particles::pressure_force::TabulationParams;
use particles::rng::StreamRng;
use particles::{
    AdaptiveShear, BodyForce, Face, FaceKind, FaceSpec, GrootWarren, Particles, PressureTable,
    Sample, SimBox, System, SystemConfig, SystemError,
};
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

/// Cache key of the F_p(h) table of a fluid at a time step.
pub fn pressure_table_key(fluid: &MdFluid, dt: f64, tp: &TabulationParams) -> String {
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
    let tp = tabulation_for(fluid, tp);
    let dir = cache_dir.unwrap_or_else(PressureTable::default_cache_dir);
    let key = pressure_table_key(fluid, dt, &tp);
    let cfg = SystemConfig {
        integrator: GrootWarren::new(dt),
        seed,
        threads,
        kbt: fluid.kbt,
        density: fluid.density,
        ..SystemConfig::default()
    };
    Ok(PressureTable::load_or_make(&dir, &key, || {
        PressureTable::measure(&key, fluid.force(), cfg, &tp)
    })?)
}

/// Path of the cached table for the CLI.
pub fn pressure_table_path(dir: &std::path::Path, fluid: &MdFluid, dt: f64) -> PathBuf {
    let tp = tabulation_for(fluid, &md_tabulation());
    PressureTable::cache_path(dir, &pressure_table_key(fluid, dt, &tp))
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

/// An MD region: the particle system plus its fluid and USHER counters.
pub struct MdRegion {
    pub sys: System<LjForce>,
    pub fluid: MdFluid,
    pub sample_cell: [f64; 2],
    usher: Option<Arc<Mutex<UsherStats>>>,
}

impl MdRegion {
    /// Build the region and fill it at the fluid's density (jittered lattice, Maxwellian at
    /// k_BT). Coupled faces get USHER insertion.
    pub fn new(spec: MdRegionSpec) -> Result<Self, RegionError> {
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
            insertion_layer: spec.insertion_layer.unwrap_or(0.5 * spec.fluid.rc),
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
        let usher = if spec.faces.iter().any(|f| f.kind == FaceKind::Coupled) {
            let u = Usher::new(spec.fluid.force(), spec.usher.clone());
            let stats = u.stats();
            sys.placer = Some(Box::new(u));
            Some(stats)
        } else {
            None
        };
        let n = (spec.fluid.density * bx.volume()).round() as usize;
        fill_lattice(&mut sys, n, spec.fluid.kbt, spec.seed);
        Ok(Self {
            sys,
            fluid: spec.fluid,
            sample_cell: spec.sample_cell,
            usher,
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
