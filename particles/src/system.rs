//! A particle region: storage, box, cell list, pair force, Groot–Warren integrator, faces and
//! the boundary models acting at them ([`crate::fix`]), body force and sampling.

use crate::adaptive_shear::AdaptiveShear;
use crate::body_force::BodyForce;
use crate::boundary::{Face, FaceBoundary, FaceSpec, InsertionParams};
use crate::drift::{drift, DriftCtx, ExitBuffers};
pub use crate::error::SystemError;
use crate::fix::{EndOfStep, Exit, PreForce, Setup};
use crate::fix_adaptive_shear::AdaptiveShearForce;
use crate::fix_insertion::Insertion;
use crate::fix_pressure::PressureForce;
use crate::fix_registry::{external_force, Model, Registered};
use crate::force::PairForce;
use crate::insertion::{FluxBalance, InsertionPlacer, PlacementStats};
use crate::integrator::GrootWarren;
use crate::pressure_force::PressureTable;
use crate::rng::{pair_step_key, StreamRng};
use crate::sampling::{Sample, SampleGrid};
use crate::simbox::SimBox;
use crate::stage_timers::{Stage, StageTimers};
use crate::storage::Particles;
use crate::verlet::{Finish, VerletList, DEFAULT_SKIN};

#[path = "checkpoint.rs"]
mod checkpoint;

/// Run-time configuration of a [`System`].
#[derive(Clone, Debug)]
pub struct SystemConfig {
    pub integrator: GrootWarren,
    pub seed: u64,
    /// Worker threads for the force gather (0: rayon's default).
    pub threads: usize,
    /// Temperature (Maxwellian of initial and inserted particles).
    pub kbt: f64,
    /// Number density (initial fill and insertion flux).
    pub density: f64,
    /// Thickness of the insertion/deletion layer.
    pub insertion_layer: f64,
    /// Resolution of the sampling grid.
    pub sample_res: f64,
    /// Verlet skin of the neighbour list (shrunk to fit small periodic boxes).
    pub skin: f64,
}

impl Default for SystemConfig {
    fn default() -> Self {
        Self {
            integrator: GrootWarren::default(),
            seed: 1,
            threads: 0,
            kbt: 1.0,
            density: 3.0,
            insertion_layer: 0.5,
            sample_res: 0.5,
            skin: DEFAULT_SKIN,
        }
    }
}

/// A particle region advanced with a pair force `F`.
pub struct System<F: PairForce> {
    pub bx: SimBox,
    pub p: Particles,
    pub pf: F,
    /// Neighbour list (and the cell list that orders the particles).
    pub nlist: VerletList,
    pub integ: GrootWarren,
    pub seed: u64,
    /// Completed time steps.
    pub step: u64,
    pub faces: Vec<FaceBoundary>,
    pub body: BodyForce,
    pub grid: SampleGrid,
    /// Accumulate the sampling grid every step.
    pub sampling: bool,
    pub ins: InsertionParams,
    /// The boundary models of the faces, in registration order.
    models: Vec<Model>,
    /// Number of force evaluations (keys the pair noise).
    force_evals: u64,
    /// Worker threads; shared so that a whole run can execute inside the pool.
    pool: std::sync::Arc<rayon::ThreadPool>,
    pv: [Vec<f64>; 3],
    face_slot: FaceSlots,
    exited: Vec<Exit>,
    /// The drift's per-chunk exits (scratch, kept for its capacity).
    exit_buffers: ExitBuffers,
    /// Particles the `pre_force` hooks moved this step (scratch, kept for its capacity).
    jumped: Vec<usize>,
    forces_ready: bool,
    /// Largest squared displacement since the list was built, measured by the last drift.
    moved2: Option<f64>,
    /// Wall time per stage of the step.
    pub timers: StageTimers,
}

/// `face_slot[axis][0 = lo, 1 = hi]`: index of a face in the region's faces.
type FaceSlots = [[Option<usize>; 2]; 3];

/// Bounds (lo, hi) per axis strictly inside which every face is farther than `rc`, with a
/// margin for rounding: the wall models exert no force there (they act for h < r_c).
fn beyond_faces(faces: &[FaceBoundary], bx: &SimBox, rc: f64) -> [[f64; 2]; 3] {
    let mut b = [[f64::NEG_INFINITY, f64::INFINITY]; 3];
    for fb in faces {
        let (face, a) = (fb.face(), fb.face().axis());
        let margin = rc + 1e-9 * (rc + bx.len[a]);
        if face.is_lo() {
            b[a][0] = b[a][0].max(bx.lo[a] + margin);
        } else {
            b[a][1] = b[a][1].min(bx.hi(a) - margin);
        }
    }
    b
}

/// The faces of a region in slot order, `face_slot[axis][lo, hi]` and the boundary models
/// they use ([`Model::build_all`]); every non-periodic axis needs a face on both sides.
fn layout(
    bx: &SimBox,
    faces: Vec<FaceSpec>,
    rc: f64,
    seed: u64,
) -> Result<(Vec<FaceBoundary>, FaceSlots, Vec<Model>), SystemError> {
    let mut face_slot = [[None; 2]; 3];
    let mut fb = Vec::new();
    for spec in faces {
        let a = spec.face.axis();
        if bx.periodic[a] {
            return Err(SystemError::FaceOnPeriodicAxis {
                axis: a,
                face: spec.face.name(),
            });
        }
        face_slot[a][usize::from(!spec.face.is_lo())] = Some(fb.len());
        fb.push(FaceBoundary::new(spec, bx));
    }
    for a in 0..3 {
        if bx.periodic[a] {
            if bx.len[a] < 2.0 * rc {
                return Err(SystemError::BoxTooSmall {
                    axis: a,
                    len: bx.len[a],
                    two_rc: 2.0 * rc,
                });
            }
        } else if face_slot[a][0].is_none() || face_slot[a][1].is_none() {
            return Err(SystemError::MissingFace(a));
        }
    }
    let models = Model::build_all(&Setup {
        bx,
        faces: &fb,
        face_slot: &face_slot,
        rc,
        seed,
    });
    Ok((fb, face_slot, models))
}

/// A boundary model a region will build: its registered name ([`Model::name`]), its label
/// and the faces it acts at ([`crate::fix::BoundaryModel::describe`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedModel {
    pub name: &'static str,
    pub label: &'static str,
    pub at: Vec<Face>,
}

/// The boundary models a region of box `bx`, `faces` and pair cutoff `rc` builds (those of
/// [`System::new`], without particles), in hook order (`coupler check`: docs/boundaries.md,
/// "What a region models").
pub fn planned_models(
    bx: &SimBox,
    faces: Vec<FaceSpec>,
    rc: f64,
) -> Result<Vec<PlannedModel>, SystemError> {
    let (fb, _, models) = layout(bx, faces, rc, 0)?;
    Ok(models
        .iter()
        .map(|m| {
            let (label, at) = m.describe(&fb);
            let at = fb.iter().zip(at).filter(|(_, a)| *a).map(|(f, _)| f.face());
            PlannedModel {
                name: m.name(),
                label,
                at: at.collect(),
            }
        })
        .collect())
}

impl<F: PairForce> System<F> {
    /// Build a region. Every non-periodic axis needs a [`FaceSpec`] on both sides.
    pub fn new(
        pf: F,
        bx: SimBox,
        faces: Vec<FaceSpec>,
        cfg: SystemConfig,
    ) -> Result<Self, SystemError> {
        let rc = pf.cutoff();
        if cfg.integrator.dt.is_nan() || cfg.integrator.dt <= 0.0 {
            return Err(SystemError::Invalid(format!(
                "dt must be > 0, got {}",
                cfg.integrator.dt
            )));
        }
        let (fb, face_slot, models) = layout(&bx, faces, rc, cfg.seed)?;
        let mut builder = rayon::ThreadPoolBuilder::new();
        if cfg.threads > 0 {
            builder = builder.num_threads(cfg.threads);
        }
        let pool = builder
            .build()
            .map_err(|e| SystemError::Pool(e.to_string()))?;
        Ok(Self {
            nlist: VerletList::new(&bx, rc, cfg.skin),
            grid: SampleGrid::new(&bx, cfg.sample_res),
            bx,
            p: Particles::default(),
            pf,
            integ: cfg.integrator,
            seed: cfg.seed,
            step: 0,
            faces: fb,
            body: BodyForce::None,
            sampling: true,
            ins: InsertionParams {
                layer: cfg.insertion_layer,
                kbt: cfg.kbt,
                density: cfg.density,
            },
            models,
            force_evals: 0,
            pool: std::sync::Arc::new(pool),
            pv: [Vec::new(), Vec::new(), Vec::new()],
            face_slot,
            exited: Vec::new(),
            exit_buffers: ExitBuffers::default(),
            jumped: Vec::new(),
            forces_ready: false,
            moved2: None,
            timers: StageTimers::default(),
        })
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Fill the box with `n` particles at uniformly random positions and Maxwellian
    /// velocities at `kbt` (zero total momentum).
    pub fn fill_random(&mut self, n: usize) {
        let mut rng = StreamRng::new(self.seed, 0xf111);
        self.p = Particles::with_capacity(n);
        let sd = self.ins.kbt.sqrt();
        let mut vel = Vec::with_capacity(n);
        for _ in 0..n {
            let mut pos = [0.0; 3];
            for (a, q) in pos.iter_mut().enumerate() {
                let u = if self.bx.periodic[a] {
                    rng.uniform()
                } else {
                    1e-6 + (1.0 - 2e-6) * rng.uniform()
                };
                *q = self.bx.lo[a] + u * self.bx.len[a];
            }
            let v = [
                sd * rng.gaussian(),
                sd * rng.gaussian(),
                sd * rng.gaussian(),
            ];
            vel.push(v);
            self.p.push(pos, [0.0; 3]);
        }
        let mut mean = [0.0; 3];
        for v in &vel {
            for a in 0..3 {
                mean[a] += v[a] / n as f64;
            }
        }
        for (i, v) in vel.iter().enumerate() {
            self.p
                .set_vel(i, [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]]);
        }
        self.forces_ready = false;
    }

    /// Fill at the configured density.
    pub fn fill_density(&mut self) {
        let n = (self.ins.density * self.bx.volume()).round() as usize;
        self.fill_random(n);
    }

    /// Mark forces stale (after editing particles by hand).
    pub fn invalidate_forces(&mut self) {
        self.forces_ready = false;
        self.nlist.invalidate();
    }

    /// Pair noise key of the most recent force evaluation.
    pub fn force_evals(&self) -> u64 {
        self.force_evals
    }

    /// Update the neighbour list, evaluate pair forces at the predicted velocities, add
    /// boundary and body forces; with `kick`, also the second half kick v ← v + dt/2 f of the
    /// Groot–Warren step, in the same sweep.
    fn compute_forces(&mut self, kick: bool) {
        let half = self.integ.is_half() || self.pv[0].len() != self.p.len();
        let moved2 = self.moved2.take();
        {
            let [a, b, c] = &mut self.pv;
            let mut pvs = [a, b, c];
            let extra: &mut [&mut Vec<f64>] = if half { &mut [] } else { &mut pvs };
            let (nlist, bx, p) = (&mut self.nlist, &self.bx, &mut self.p);
            let pool = &self.pool;
            self.timers.time(Stage::Neighbours, || {
                pool.install(|| nlist.update_moved(bx, p, extra, moved2))
            });
        }
        let (seed, step, dt) = (self.seed, self.force_evals, self.integ.dt);
        self.force_evals += 1;
        let rc = self.pf.cutoff();
        let (pf, nlist, p, pv) = (&self.pf, &mut self.nlist, &mut self.p, &self.pv);
        let (faces, models, body, bx) = (&self.faces[..], &self.models[..], &self.body, &self.bx);
        let external = |pos: [f64; 3]| {
            let mut f = body.at(pos);
            external_force(models, faces, bx, rc, pos, &mut f);
            f
        };
        let has_external = !body.is_none() || !faces.is_empty();
        let what = Finish {
            external: has_external.then_some(&external as &(dyn Fn([f64; 3]) -> [f64; 3] + Sync)),
            external_zero_inside: body.is_none().then(|| beyond_faces(faces, bx, rc)),
            kick_dt: kick.then_some(dt),
            next_step_key: Some(pair_step_key(seed, step + 1)),
        };
        let timers = &mut self.timers;
        self.pool.install(|| {
            timers.time(Stage::PairForces, || {
                if half {
                    let vx = std::mem::take(&mut p.vx);
                    let vy = std::mem::take(&mut p.vy);
                    let vz = std::mem::take(&mut p.vz);
                    nlist.pair_pass(pf, p, [&vx, &vy, &vz], seed, step, dt);
                    p.vx = vx;
                    p.vy = vy;
                    p.vz = vz;
                } else {
                    nlist.pair_pass(pf, p, [&pv[0], &pv[1], &pv[2]], seed, step, dt);
                }
            });
            timers.time(Stage::Finish, || nlist.finish(p, what));
        });
        self.forces_ready = true;
    }

    /// Sum of r_ij · F_ij over all pairs at the last force evaluation.
    pub fn virial_sum(&self) -> f64 {
        self.nlist.virial_sum()
    }

    /// Visit every pair closer than `cut` (≤ r_c) once, as (i, j, r_i − r_j, r²), at the
    /// positions of the last force evaluation (current after a completed step).
    pub fn for_each_pair(&self, cut: f64, f: impl FnMut(usize, usize, [f64; 3], f64)) {
        self.nlist.for_each_pair(&self.p, cut, f);
    }

    /// Advance `n` steps. The steps run on the region's worker threads (one hand-over per
    /// call, not one per parallel pass: the calling thread would otherwise sleep and wake
    /// several times a step).
    pub fn run(&mut self, n: usize) {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            crate::hot_pool::hot(|| {
                for _ in 0..n {
                    self.step_once();
                }
            })
        });
    }

    /// One Groot–Warren step with boundaries.
    pub fn step_once(&mut self) {
        if !self.forces_ready {
            self.compute_forces(false);
        }
        let dt = self.integ.dt;
        let lam = self.integ.lambda;
        let half = self.integ.is_half();
        let n = self.p.len();
        if !half {
            for v in self.pv.iter_mut() {
                v.resize(n, 0.0);
            }
        }
        {
            let ctx = DriftCtx {
                bx: &self.bx,
                faces: &self.faces,
                face_slot: &self.face_slot,
                models: &self.models,
                dt,
                lambda: lam,
                reference: self.nlist.reference_positions(n),
            };
            let pv = if half { None } else { Some(&mut self.pv) };
            let (p, exited, bufs) = (&mut self.p, &mut self.exited, &mut self.exit_buffers);
            let pool = &self.pool;
            self.moved2 = self.timers.time(Stage::Drift, || {
                pool.install(|| drift(&ctx, p, pv, exited, bufs))
            });
        }
        let t = std::time::Instant::now();
        self.pre_force();
        self.timers.add(Stage::Insertion, t.elapsed());
        // the pair forces at t + dt, then v(t + dt) = v + dt/2 (f(t) + f(t + dt))
        self.compute_forces(true);
        self.after_step();
        self.step += 1;
    }

    /// The models' `pre_force` hooks: insertion and deletion from the normal flux.
    fn pre_force(&mut self) {
        let mut jumped = std::mem::take(&mut self.jumped);
        jumped.clear();
        let mut ctx = PreForce {
            bx: &self.bx,
            faces: &self.faces,
            ins: &self.ins,
            dt: self.integ.dt,
            p: &mut self.p,
            pv: &mut self.pv,
            exited: &self.exited,
            jumped: &mut jumped,
        };
        for m in self.models.iter_mut() {
            m.pre_force(&mut ctx);
        }
        for &i in &jumped {
            self.nlist.relocated(i, self.p.pos(i));
        }
        self.jumped = jumped;
    }

    /// The models' `end_of_step` hooks and the sampling grid, side by side.
    fn after_step(&mut self) {
        let ctx = EndOfStep {
            bx: &self.bx,
            faces: &self.faces,
            p: &self.p,
        };
        // the two read the particles only and write their own state: they run side by side
        let (models, grid, p) = (&mut self.models, &mut self.grid, &self.p);
        let sampling = self.sampling;
        let (tm, ts) = self.pool.install(|| {
            rayon::join(
                || {
                    let t = std::time::Instant::now();
                    for m in models.iter_mut() {
                        m.end_of_step(&ctx);
                    }
                    t.elapsed()
                },
                || {
                    let t = std::time::Instant::now();
                    if sampling {
                        grid.accumulate(p);
                    }
                    t.elapsed()
                },
            )
        });
        self.timers.add(Stage::Models, tm);
        self.timers.add(Stage::Sampling, ts);
    }

    /// Virial pressure P = n k_B T + sum(r.F)/(3V) at the last force evaluation.
    pub fn pressure(&self) -> f64 {
        let n = self.p.len() as f64;
        let v = self.bx.volume();
        let w = self.virial_sum();
        n * self.p.temperature() / v + w / (3.0 * v)
    }

    /// Index of a face in `faces`.
    pub fn face_slot(&self, face: crate::boundary::Face) -> Result<usize, SystemError> {
        self.faces
            .iter()
            .position(|f| f.face() == face)
            .ok_or(SystemError::NoSuchFace(face.name()))
    }

    /// Set the target boundary velocity of every bin of a face.
    pub fn set_face_bins(
        &mut self,
        face: crate::boundary::Face,
        velocities: &[[f64; 3]],
    ) -> Result<(), SystemError> {
        let s = self.face_slot(face)?;
        let fb = &mut self.faces[s];
        if velocities.len() != fb.nbins() {
            return Err(SystemError::BinCount {
                face: face.name(),
                expected: fb.nbins(),
                got: velocities.len(),
            });
        }
        fb.velocity.copy_from_slice(velocities);
        Ok(())
    }

    /// The registered model of type `T`, if the region has one.
    pub fn model<T: Registered>(&self) -> Option<&T> {
        self.models.iter().find_map(T::of)
    }

    /// The registered model of type `T`, mutably.
    pub fn model_mut<T: Registered>(&mut self) -> Option<&mut T> {
        self.models.iter_mut().find_map(T::of_mut)
    }

    /// The region's boundary models in hook order.
    pub fn models(&self) -> &[Model] {
        &self.models
    }

    /// Adaptive shear state of face slot `slot`.
    pub fn shear_at(&self, slot: usize) -> Option<&AdaptiveShear> {
        self.model::<AdaptiveShearForce>()?
            .faces
            .get(slot)?
            .as_ref()
    }

    /// Adaptive shear state of face slot `slot`, mutably.
    pub fn shear_at_mut(&mut self, slot: usize) -> Option<&mut AdaptiveShear> {
        self.model_mut::<AdaptiveShearForce>()?
            .faces
            .get_mut(slot)?
            .as_mut()
    }

    /// Adaptive shear state of a face.
    pub fn shear(&self, face: crate::boundary::Face) -> Option<&AdaptiveShear> {
        self.shear_at(self.face_slot(face).ok()?)
    }

    /// Use the pressure table F_p(h) (7) at every face that asks for the pressure force.
    pub fn set_pressure_table(&mut self, table: std::sync::Arc<PressureTable>) {
        if let Some(m) = self.model_mut::<PressureForce>() {
            m.set_table(table);
        }
    }

    /// Choose insertion positions with `placer` (e.g. USHER) instead of uniformly in the layer.
    pub fn set_placer(&mut self, placer: Box<dyn InsertionPlacer>) -> Result<(), SystemError> {
        let m = self.model_mut::<Insertion>().ok_or_else(|| {
            SystemError::Invalid(
                "an insertion placer was given to a region without coupled faces (it builds no \
                     insertion model): give the region a coupled face (FaceSpec::coupled), or \
                     no placer"
                    .into(),
            )
        })?;
        m.placer = Some(placer);
        Ok(())
    }

    /// Counters of the insertion placer, if there is one that keeps them.
    pub fn placer_stats(&self) -> Option<PlacementStats> {
        self.model::<Insertion>()?.placer_stats()
    }

    /// Insertion/deletion balance (empty for a region without coupled faces).
    pub fn flux(&self) -> &FluxBalance {
        static NONE: FluxBalance = FluxBalance::empty();
        self.model::<Insertion>().map_or(&NONE, |m| &m.flux)
    }

    /// Replace the body force.
    pub fn set_body_force(&mut self, b: BodyForce) {
        self.body = b;
        self.invalidate_forces();
    }

    /// Reset the sampling window.
    pub fn reset_window(&mut self) {
        self.grid.reset();
        for m in self.models.iter_mut() {
            m.reset_window();
        }
    }

    /// Window statistics at points (x, y) over cells of size `cell`.
    pub fn sample(&self, points: &[[f64; 2]], cell: [f64; 2]) -> Vec<Sample> {
        if self.grid.steps == 0 {
            // nothing accumulated yet (before the first step of a run or window): the
            // particles as they are now, one step's sample, not an empty average
            let mut now = self.grid.clone();
            now.accumulate(&self.p);
            return now.sample(points, cell);
        }
        self.grid.sample(points, cell)
    }

    /// Approximate heap bytes per particle held by the system.
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.p.len().max(1) as f64;
        let extra =
            8 * self.pv.iter().map(|v| v.capacity()).sum::<usize>() + self.nlist.heap_bytes();
        self.p.bytes_per_particle() + extra as f64 / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The finish sweep does not call the external force strictly inside `beyond_faces`: every
    /// point there is farther than r_c from every face, so the force there is exactly zero; the
    /// bounds sit at r_c from each face, up to the rounding margin.
    #[test]
    fn no_wall_force_strictly_inside_the_skipped_bounds() {
        let bx = SimBox::new([6.0, 8.0, 4.0], [false, false, true]);
        let faces = [Face::XLo, Face::XHi, Face::YLo, Face::YHi]
            .map(|f| FaceSpec::wall(f, [0.3, 0.0, 0.0]))
            .to_vec();
        let rc = 1.0;
        let (fb, _, models) = layout(&bx, faces, rc, 1).expect("layout");
        let b = beyond_faces(&fb, &bx, rc);
        for a in 0..2 {
            assert!((b[a][0] - (bx.lo[a] + rc)).abs() < 1e-6, "{b:?}");
            assert!((b[a][1] - (bx.hi(a) - rc)).abs() < 1e-6, "{b:?}");
        }
        assert_eq!(b[2], [f64::NEG_INFINITY, f64::INFINITY]);
        let mut inside = 0;
        for i in 0..=60 {
            for j in 0..=80 {
                let pos = [i as f64 * 0.1, j as f64 * 0.1, 1.0];
                if (0..3).all(|a| pos[a] > b[a][0] && pos[a] < b[a][1]) {
                    let mut f = [0.0; 3];
                    external_force(&models, &fb, &bx, rc, pos, &mut f);
                    assert_eq!(f.map(f64::to_bits), [0.0f64.to_bits(); 3], "{pos:?}");
                    inside += 1;
                }
            }
        }
        assert!(inside > 1000, "{inside}");
    }
}
