//! A particle region: storage, box, cell list, pair force, Groot–Warren integrator, faces with
//! their boundary models, body force and sampling.

use crate::body_force::BodyForce;
use crate::boundary::{FaceBoundary, FaceKind, FaceSpec};
use crate::drift::{drift, DriftCtx};
use crate::force::PairForce;
use crate::insertion::{FluxBalance, InsertionParams, InsertionPlacer, InsertionSite};
use crate::integrator::GrootWarren;
use crate::rng::{pair_step_key, StreamRng};
use crate::sampling::{Sample, SampleGrid};
use crate::simbox::SimBox;
use crate::storage::Particles;
use crate::verlet::{Finish, VerletList, DEFAULT_SKIN};
use thiserror::Error;

#[path = "checkpoint.rs"]
mod checkpoint;

#[derive(Debug, Error)]
pub enum SystemError {
    #[error("axis {axis} is periodic but has a face spec ({face})")]
    FaceOnPeriodicAxis { axis: usize, face: &'static str },
    #[error("non-periodic axis {0} needs face specs on both sides")]
    MissingFace(usize),
    #[error("periodic box length {len} along axis {axis} is shorter than 2 r_c = {two_rc}")]
    BoxTooSmall { axis: usize, len: f64, two_rc: f64 },
    #[error("invalid parameter: {0}")]
    Invalid(String),
    #[error("thread pool: {0}")]
    Pool(String),
    #[error("face {0} is not a boundary of this region")]
    NoSuchFace(&'static str),
    #[error("face {face} has {expected} bins, got {got} velocities")]
    BinCount {
        face: &'static str,
        expected: usize,
        got: usize,
    },
}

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
    pub flux: FluxBalance,
    pub ins: InsertionParams,
    /// Region-chosen insertion positions (None: uniform random in the layer).
    pub placer: Option<Box<dyn InsertionPlacer>>,
    /// Number of force evaluations (keys the pair noise).
    force_evals: u64,
    /// Worker threads; shared so that a whole run can execute inside the pool.
    pool: std::sync::Arc<rayon::ThreadPool>,
    pv: [Vec<f64>; 3],
    face_slot: [[Option<usize>; 2]; 3],
    rng: StreamRng,
    exited: Vec<(usize, usize, usize)>,
    forces_ready: bool,
    /// Largest squared displacement since the list was built, measured by the last drift.
    moved2: Option<f64>,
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
            fb.push(FaceBoundary::new(spec, &bx, rc));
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
        mark_singular_corners(&mut fb, &face_slot, &bx);
        let mut builder = rayon::ThreadPoolBuilder::new();
        if cfg.threads > 0 {
            builder = builder.num_threads(cfg.threads);
        }
        let pool = builder
            .build()
            .map_err(|e| SystemError::Pool(e.to_string()))?;
        let bins: Vec<usize> = fb.iter().map(|f| f.nbins()).collect();
        let mut flux = FluxBalance::new(&bins);
        // an exited particle is re-inserted at a coupled face, never at a wall
        flux.open = fb
            .iter()
            .map(|f| f.spec.kind == FaceKind::Coupled)
            .collect();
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
            flux,
            ins: InsertionParams {
                layer: cfg.insertion_layer,
                kbt: cfg.kbt,
                density: cfg.density,
            },
            placer: None,
            force_evals: 0,
            pool: std::sync::Arc::new(pool),
            pv: [Vec::new(), Vec::new(), Vec::new()],
            face_slot,
            rng: StreamRng::new(cfg.seed, 0xb0b),
            exited: Vec::new(),
            forces_ready: false,
            moved2: None,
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
            let mut extra: Vec<&mut Vec<f64>> = if half { Vec::new() } else { vec![a, b, c] };
            let (nlist, bx, p) = (&mut self.nlist, &self.bx, &mut self.p);
            self.pool
                .install(|| nlist.update_moved(bx, p, &mut extra, moved2));
        }
        let (seed, step, dt) = (self.seed, self.force_evals, self.integ.dt);
        self.force_evals += 1;
        let rc = self.pf.cutoff();
        let (pf, nlist, p, pv) = (&self.pf, &mut self.nlist, &mut self.p, &self.pv);
        let (faces, body, bx) = (&self.faces[..], &self.body, &self.bx);
        let external = |pos: [f64; 3]| external_force(faces, body, bx, rc, pos);
        let has_external = !body.is_none() || !faces.is_empty();
        let what = Finish {
            external: has_external.then_some(&external as &(dyn Fn([f64; 3]) -> [f64; 3] + Sync)),
            kick_dt: kick.then_some(dt),
            next_step_key: Some(pair_step_key(seed, step + 1)),
        };
        self.pool.install(|| {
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
            nlist.finish(p, what);
        });
        self.forces_ready = true;
    }

    /// Sum of r_ij · F_ij over all pairs at the last force evaluation.
    pub fn virial_sum(&self) -> f64 {
        self.nlist.virial_sum()
    }

    /// Visit every pair closer than `cut` (≤ r_c + skin) once, as (i, j, r_i − r_j, r²), at
    /// the positions of the last force evaluation (current after a completed step).
    pub fn for_each_pair(&self, cut: f64, f: impl FnMut(usize, usize, [f64; 3], f64)) {
        self.nlist.for_each_pair(&self.p, cut, f);
    }

    /// Advance `n` steps. The steps run on the region's worker threads (one hand-over per
    /// call, not one per parallel pass: the calling thread would otherwise sleep and wake
    /// several times a step).
    pub fn run(&mut self, n: usize) {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            for _ in 0..n {
                self.step_once();
            }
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
                dt,
                lambda: lam,
                reference: self.nlist.reference_positions(n),
            };
            let pv = if half { None } else { Some(&mut self.pv) };
            let (p, exited) = (&mut self.p, &mut self.exited);
            self.moved2 = self.pool.install(|| drift(&ctx, p, pv, exited));
        }
        self.insert_delete();
        // the pair forces at t + dt, then v(t + dt) = v + dt/2 (f(t) + f(t + dt))
        self.compute_forces(true);
        self.after_step();
        self.step += 1;
    }

    fn after_step(&mut self) {
        for fb in self.faces.iter_mut() {
            let Some(sh) = fb.shear.as_mut() else {
                continue;
            };
            let a = fb.spec.face.axis();
            let hmax = sh.params.layer_offset + 2.0 * sh.params.layer_width;
            for i in 0..self.p.len() {
                let pos = [self.p.x[i], self.p.y[i], self.p.z[i]];
                let h = fb.spec.face.distance(&self.bx, pos[a]);
                if h < hmax {
                    let b = {
                        let bl = self.bx.len[fb.spec.bin_axis] / fb.spec.nbins as f64;
                        crate::simbox::bin_index(
                            (pos[fb.spec.bin_axis] - self.bx.lo[fb.spec.bin_axis]) / bl,
                            fb.spec.nbins,
                        )
                    };
                    sh.accumulate_particle(b, h, [self.p.vx[i], self.p.vy[i], self.p.vz[i]]);
                }
            }
            sh.end_step(&fb.velocity);
        }
        if self.sampling {
            self.grid.accumulate(&self.p);
        }
    }

    /// Insertion/deletion from the normal flux at coupled faces, keeping N constant.
    fn insert_delete(&mut self) {
        let dt = self.integ.dt;
        let mut any = false;
        for (s, fb) in self.faces.iter().enumerate() {
            if fb.spec.kind != FaceKind::Coupled {
                continue;
            }
            let area = fb.bin_area(&self.bx);
            for b in 0..fb.nbins() {
                let vin = fb.inward_velocity(b);
                if vin == 0.0 {
                    continue;
                }
                let q = self.ins.density * dt * area * vin;
                let k = FluxBalance::stochastic_round(q, self.rng.uniform());
                self.flux.due[s][b] += k;
                any = true;
            }
        }
        // particles that left through a coupled face: their deletion is counted in their bin
        // and they are re-inserted where an insertion is most due.
        let exited = std::mem::take(&mut self.exited);
        for &(i, s, b) in &exited {
            self.flux.due[s][b] += 1;
            self.flux.net_in[s][b] -= 1;
            self.flux.deleted += 1;
            let target = self.flux.best_insertion().unwrap_or((s, b));
            if !self.relocate(i, target.0, target.1) {
                // no acceptable position: the particle stays (reflected) and is not deleted
                self.flux.due[s][b] -= 1;
                self.flux.net_in[s][b] += 1;
                self.flux.deleted -= 1;
                self.flux.failed += 1;
            }
        }
        self.exited = exited;
        if !any {
            return;
        }
        while let (Some(ins), Some(del)) = (self.flux.max_insertion(), self.flux.max_deletion()) {
            let Some(i) = self.nearest_in_bin(del.0, del.1) else {
                break;
            };
            self.flux.due[del.0][del.1] += 1;
            self.flux.net_in[del.0][del.1] -= 1;
            self.flux.deleted += 1;
            if !self.relocate(i, ins.0, ins.1) {
                self.flux.due[del.0][del.1] -= 1;
                self.flux.net_in[del.0][del.1] += 1;
                self.flux.deleted -= 1;
                self.flux.failed += 1;
                break;
            }
        }
    }

    /// The particle closest to face slot `s` within bin `b` (deletion candidate).
    fn nearest_in_bin(&self, s: usize, b: usize) -> Option<usize> {
        let fb = &self.faces[s];
        let a = fb.face().axis();
        let mut best: Option<(usize, f64)> = None;
        for i in 0..self.p.len() {
            let pos = self.p.pos(i);
            let h = fb.face().distance(&self.bx, pos[a]);
            if h <= self.ins.layer && fb.bin_of(pos) == b && best.is_none_or(|(_, bh)| h < bh) {
                best = Some((i, h));
            }
        }
        best.map(|(i, _)| i)
    }

    /// Move particle i to a random position in the insertion layer of (s, b) with a
    /// Maxwellian velocity around the bin's boundary velocity. With a [`InsertionPlacer`] the
    /// position is the placer's; returns false (particle untouched) if it finds none.
    fn relocate(&mut self, i: usize, s: usize, b: usize) -> bool {
        let fb = &self.faces[s];
        let a = fb.face().axis();
        let (blo, bhi) = fb.bin_range(b);
        let mut pos = [0.0; 3];
        if let Some(placer) = self.placer.as_mut() {
            let site = InsertionSite {
                bx: &self.bx,
                p: &self.p,
                face: fb,
                bin: b,
                layer: self.ins.layer,
                moving: i,
            };
            match placer.place(&site, &mut self.rng) {
                Some(q) => pos = q,
                None => return false,
            }
        }
        if self.placer.is_none() {
            for (k, q) in pos.iter_mut().enumerate() {
                if k == a {
                    let h = self.ins.layer * self.rng.uniform();
                    *q = if fb.face().is_lo() {
                        self.bx.lo[a] + h
                    } else {
                        self.bx.hi(a) - h
                    };
                } else if k == fb.spec.bin_axis {
                    *q = blo + (bhi - blo) * self.rng.uniform();
                } else {
                    *q = self.bx.lo[k] + self.bx.len[k] * self.rng.uniform();
                }
            }
        }
        let sd = self.ins.kbt.sqrt();
        let vb = fb.velocity[b];
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = vb[k] + sd * self.rng.gaussian();
        }
        self.p.set_pos(i, pos);
        self.p.set_vel(i, v);
        // the particle jumped: its neighbours are not in the list
        self.nlist.invalidate();
        if self.pv[0].len() == self.p.len() {
            for k in 0..3 {
                self.pv[k][i] = v[k];
            }
        }
        self.flux.due[s][b] -= 1;
        self.flux.net_in[s][b] += 1;
        self.flux.inserted += 1;
        true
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

    /// Adaptive shear state of a face.
    pub fn shear(
        &self,
        face: crate::boundary::Face,
    ) -> Option<&crate::adaptive_shear::AdaptiveShear> {
        let s = self.face_slot(face).ok()?;
        self.faces[s].shear.as_ref()
    }

    /// Replace the body force.
    pub fn set_body_force(&mut self, b: BodyForce) {
        self.body = b;
        self.invalidate_forces();
    }

    /// Reset the sampling window.
    pub fn reset_window(&mut self) {
        self.grid.reset();
    }

    /// Window statistics at points (x, y) over cells of size `cell`.
    pub fn sample(&self, points: &[[f64; 2]], cell: [f64; 2]) -> Vec<Sample> {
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

/// A wall whose bins end at another wall moving with a different velocity (the lid of a cavity
/// at its side walls) cannot reach its target in the end bin: the end bin takes the adaptive
/// force of its inner neighbour ([`crate::adaptive_shear::AdaptiveShear::follow`]). Corners of
/// walls with equal velocities, and of walls with coupled sides, adapt every bin.
fn mark_singular_corners(faces: &mut [FaceBoundary], slot: &[[Option<usize>; 2]; 3], bx: &SimBox) {
    for f in 0..faces.len() {
        let (ba, n) = (faces[f].spec.bin_axis, faces[f].nbins());
        if faces[f].spec.kind != FaceKind::Wall || bx.periodic[ba] || n < 2 {
            continue;
        }
        for (end, bin, inner) in [(0, 0, 1), (1, n - 1, n - 2)] {
            let Some(o) = slot[ba][end] else { continue };
            let other = &faces[o];
            if other.spec.kind == FaceKind::Wall && other.spec.velocity != faces[f].spec.velocity {
                if let Some(sh) = faces[f].shear.as_mut() {
                    sh.follow[bin] = Some(inner);
                }
            }
        }
    }
}

/// External force on a particle at `pos`: body force plus, within r_c of each face, the
/// adaptive shear force (5) of its bin and the pressure force (7) along the inward normal.
fn external_force(
    faces: &[FaceBoundary],
    body: &BodyForce,
    bx: &SimBox,
    rc: f64,
    pos: [f64; 3],
) -> [f64; 3] {
    let mut f = body.at(pos);
    for fb in faces {
        let a = fb.face().axis();
        let h = fb.face().distance(bx, pos[a]);
        if h >= rc {
            continue;
        }
        if let Some(sh) = &fb.shear {
            let ft = sh.force(fb.bin_of(pos), h);
            for k in 0..3 {
                f[k] += ft[k];
            }
        }
        if let Some(tab) = &fb.pressure {
            f[a] += fb.face().inward() * tab.eval(h);
        }
    }
    f
}
