//! A particle region in a coupled run: a [`System`] behind the [`proto::Solver`] trait, shared
//! by the DPD and MD solvers.
//!
//! The region's box is [0, Lx] × [0, Ly] × [0, depth] locally; the case places it at
//! (x0, y0) (in the region's units), so positions arriving from the coupler are shifted by the
//! origin. Sides ([`proto::Side`]) map to faces: left → XLo, right → XHi, bottom → YLo,
//! top → YHi; periodic sides have no face; z is periodic. Coupled sides are split into bins of `bin_width`; the values the
//! coupler sends at points along a side are interpolated linearly to the bin centres and become
//! the bins' target velocities (adaptive shear force, Eq. 5, and insertion/deletion by normal
//! flux).

use crate::adaptive_shear::AdaptiveShearParams;
use crate::boundary::{Face, FaceSpec};
use crate::case_keys::ParticleParams;
use crate::coupled_checkpoint::{self as checkpoint, CouplingState};
use crate::force::PairForce;
use crate::health::HealthMonitor;
use crate::open_boundary::{correct_mass_flux, OpenBoundaryReport};
use crate::system::System;
use proto::case::{Boundary, SolverKind};
use proto::payload::{Health, PointValue, SampleRecord};
use proto::{Side, Solver, SolverContext};
use std::collections::HashMap;

/// Error of a coupled particle region.
#[derive(Debug, thiserror::Error)]
pub enum CoupledError {
    /// The case section cannot be turned into a region.
    #[error("region `{region}`: {reason}")]
    Setup { region: String, reason: String },
    /// The coupler sent something the region cannot use.
    #[error("region `{region}`: {reason}")]
    Exchange { region: String, reason: String },
}

/// Box size (region units) and face specs of a particle region from its case section.
pub fn box_and_faces(ctx: &SolverContext) -> Result<([f64; 3], Vec<FaceSpec>), CoupledError> {
    let r = ctx.region;
    let p = params(ctx)?;
    let l = ctx.units.length;
    let v = ctx.units.velocity;
    let box_len = [(r.x[1] - r.x[0]) * l, (r.y[1] - r.y[0]) * l, p.depth];
    let shear = p.shear.as_ref().map(|s| AdaptiveShearParams {
        alpha: s.alpha,
        m: s.m,
        gain_decay: s.gain_decay,
        alpha_min: s.alpha_min,
        weight_power: s.weight_power,
        ..AdaptiveShearParams::default()
    });
    let mut faces = Vec::new();
    for s in Side::ALL {
        let face = Face::from(s);
        let along = box_len[face.default_bin_axis()];
        let mut spec = match r.side(s) {
            Boundary::Periodic => continue,
            Boundary::Wall { velocity } => {
                let mut w = FaceSpec::wall(face, [velocity[0] * v, velocity[1] * v, 0.0]);
                // a wall that ends at other walls or coupled sides (a cavity, an open channel)
                // carries a varying stress along it: bins of `bin_width` as a coupled side; a
                // wall along a periodic direction keeps one bin
                let mut ends = Side::ALL
                    .into_iter()
                    .filter(|e| e.normal_axis() == s.along_axis());
                if ends.any(|e| !matches!(r.side(e), Boundary::Periodic)) {
                    w.nbins = ((along / p.bin_width).round() as usize).max(1);
                }
                w
            }
            Boundary::Coupled { .. } => {
                let nb = ((along / p.bin_width).round() as usize).max(1);
                FaceSpec::coupled(face, nb)
            }
            Boundary::Interface { .. } => {
                // a reflecting face whose tangential force the coupler sets (α = 0: no update
                // of its own); the pressure force keeps the density flat against it
                let nb = ((along / p.bin_width).round() as usize).max(1);
                let mut f = FaceSpec::wall(face, [0.0; 3]);
                f.nbins = nb;
                faces.push(FaceSpec {
                    shear: Some(AdaptiveShearParams {
                        alpha: 0.0,
                        gain_decay: None,
                        ..shear.unwrap_or_default()
                    }),
                    pressure: p.pressure_force,
                    ..f
                });
                continue;
            }
        };
        if matches!(r.side(s), Boundary::Wall { velocity } if velocity[s.normal_axis()] != 0.0) {
            return Err(CoupledError::Setup {
                region: r.name.clone(),
                reason: format!(
                    "{}: a particle wall cannot move in its normal direction",
                    s.name()
                ),
            });
        }
        if let Some(sh) = shear {
            spec.shear = Some(sh);
        }
        spec.pressure = p.pressure_force;
        faces.push(spec);
    }
    Ok((box_len, faces))
}

/// The region's `[region.particles]` ([`crate::case_keys::particle_params`]), for this
/// process: replica k ≥ 1 of a replicated region runs on seed [`replica_seed`], and with
/// `threads = 0` every replica takes its share of the cores (all of them run at once).
pub fn params(ctx: &SolverContext) -> Result<ParticleParams, CoupledError> {
    let mut p = crate::case_keys::particle_params(ctx.case, ctx.region_index).map_err(|e| {
        CoupledError::Setup {
            region: ctx.region.name.clone(),
            reason: e.to_string(),
        }
    })?;
    p.seed = replica_seed(p.seed, ctx.replica);
    let copies = ctx.region.replicas.max(1) as usize;
    if p.threads == 0 && copies > 1 {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        p.threads = (cores / copies).max(1);
    }
    Ok(p)
}

/// Seed of replica `k` of a region whose case seed is `seed`: the seed itself for k = 0, a
/// SplitMix64 mix of (seed, k) otherwise, so that every replica has streams of its own.
pub fn replica_seed(seed: u64, k: u32) -> u64 {
    if k == 0 {
        return seed;
    }
    let mut z = seed ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A particle region serving the coupler.
pub struct CoupledParticles<F: PairForce> {
    pub(crate) sys: System<F>,
    pub(crate) name: String,
    model: String,
    kind: SolverKind,
    origin: [f64; 2],
    sample_cell: [f64; 2],
    pub(crate) probes: HashMap<u32, Vec<[f64; 2]>>,
    pub(crate) window_steps: u64,
    /// Sides that are zero-overlap interfaces.
    interface: [bool; 4],
    /// Apply the mass-flux correction to the bins (`schedule.mass_flux_correction`).
    correct_flux: bool,
    /// Boundary values changed since the last correction.
    pub(crate) flux_dirty: bool,
    pub(crate) flux_corrections: u64,
    pub(crate) last_flux_correction: f64,
    pub(crate) max_flux_correction: f64,
    pub(crate) initial_particles: u64,
    /// Temperature, density extremes and insertion balance, measured once per exchange.
    health: HealthMonitor,
}

impl<F: PairForce> CoupledParticles<F> {
    /// Wrap a built system; `model` describes the fluid for `describe`, `kind` is what the
    /// region announces itself as.
    pub fn new(
        ctx: &SolverContext,
        sys: System<F>,
        model: String,
        kind: SolverKind,
    ) -> Result<Self, CoupledError> {
        let r = ctx.region;
        let p = params(ctx)?;
        let l = ctx.units.length;
        Ok(CoupledParticles {
            name: ctx.instance.clone(),
            model,
            kind,
            origin: [r.x[0] * l, r.y[0] * l],
            sample_cell: p.sample_cell,
            probes: HashMap::new(),
            window_steps: 0,
            interface: Side::ALL.map(|s| matches!(r.side(s), Boundary::Interface { .. })),
            correct_flux: ctx.case.schedule.mass_flux_correction,
            flux_dirty: false,
            flux_corrections: 0,
            last_flux_correction: 0.0,
            max_flux_correction: 0.0,
            initial_particles: sys.p.len() as u64,
            health: HealthMonitor::new(&sys.grid, sys.ins.kbt, sys.integ.dt),
            sys,
        })
    }

    /// Insertions, deletions, the pending flux balance, the mass-flux corrections and the
    /// placer's counters since the region was built.
    /// Add the flow `u(x, y)` (box coordinates and velocities, region units) to every
    /// particle's velocity.
    pub fn add_flow(&mut self, u: impl Fn(f64, f64) -> [f64; 2]) {
        crate::initial_flow::add_flow(&mut self.sys.p, u);
    }

    /// Start the adaptive shear force (5) of every face that adapts at the traction the flow
    /// `u(x, y)` (box coordinates and velocities, region units) of a fluid of kinematic
    /// viscosity `nu` (region units) exerts across it: per bin, t = m n ν ∂u_t/∂n_out with the
    /// outward-normal derivative taken over one cutoff inside the face (m = 1), and
    /// C = t / (n r_c / (p + 1)) (the inverse of the force's integral). Instead of C = 0, which
    /// leaves the faces without their stress until C has adapted.
    pub fn start_boundary_forces(&mut self, u: impl Fn(f64, f64) -> [f64; 2], nu: f64) {
        let (n, rc) = (self.sys.ins.density, self.sys.pf.cutoff());
        let bx = self.sys.bx;
        for slot in 0..self.sys.faces.len() {
            let fb = &self.sys.faces[slot];
            let (face, along) = (fb.spec.face, fb.spec.bin_axis);
            let a = face.axis();
            let at = face.position(&bx);
            let centres: Vec<f64> = (0..fb.nbins())
                .map(|b| {
                    let (lo, hi) = fb.bin_range(b);
                    0.5 * (lo + hi)
                })
                .collect();
            let Some(sh) = self.sys.shear_at_mut(slot) else {
                continue;
            };
            if !sh.params.adapts() || a > 1 || along > 1 {
                continue;
            }
            let per_c = sh.params.stress_per_c(n, rc);
            for (b, &s) in centres.iter().enumerate() {
                let point = |h: f64| {
                    let mut q = [0.0; 2];
                    q[along] = s;
                    q[a] = at + face.inward() * h;
                    u(q[0], q[1])
                };
                let (u0, u1) = (point(0.0), point(rc));
                let mut c = [0.0; 3];
                for k in 0..2 {
                    // ∂u/∂n_out = (u(face) − u(one cutoff inside)) / r_c
                    c[k] = n * nu * (u0[k] - u1[k]) / rc / per_c;
                }
                c[a] = 0.0; // tangential only
                if b < sh.c.len() {
                    sh.c[b] = c;
                }
            }
        }
    }

    pub fn open_boundary_report(&self) -> OpenBoundaryReport {
        OpenBoundaryReport {
            particles: self.sys.p.len() as u64,
            initial_particles: self.initial_particles,
            flux_corrections: self.flux_corrections,
            last_flux_correction: self.last_flux_correction,
            max_flux_correction: self.max_flux_correction,
            placement: self.sys.placer_stats(),
            ..OpenBoundaryReport::from_flux(self.sys.flux())
        }
    }

    /// Zero the net inward flux of the bins (paper §3.2) once after new boundary values, if
    /// the case asks for it; the size is kept for [`Solver::flux_correction`].
    fn apply_flux_correction(&mut self) {
        if !(self.correct_flux && self.flux_dirty) {
            return;
        }
        self.flux_dirty = false;
        let dv = correct_mass_flux(&mut self.sys.faces, &self.sys.bx);
        self.flux_corrections += 1;
        self.last_flux_correction = dv;
        if dv.abs() > self.max_flux_correction.abs() {
            self.max_flux_correction = dv;
        }
    }

    /// The wrapped system.
    pub fn system(&self) -> &System<F> {
        &self.sys
    }
}

impl<F: PairForce> CoupledParticles<F> {
    /// The error of a checkpoint that could not be written or read.
    fn checkpoint_failed(&self, e: String) -> CoupledError {
        CoupledError::Exchange {
            region: self.name.clone(),
            reason: format!("checkpoint: {e}"),
        }
    }

    fn face_slot(&self, side: usize) -> Result<(Face, usize), CoupledError> {
        let s = Side::from_index(side).ok_or_else(|| CoupledError::Exchange {
            region: self.name.clone(),
            reason: format!(
                "boundary index {side} does not exist (0 left, 1 right, 2 bottom, 3 top)"
            ),
        })?;
        let face = Face::from(s);
        let slot = self
            .sys
            .face_slot(face)
            .map_err(|e| CoupledError::Exchange {
                region: self.name.clone(),
                reason: format!("{s}: {e}"),
            })?;
        Ok((face, slot))
    }

    /// Bin-centre values of point data along a face (linear in the along-face coordinate).
    fn to_bins(
        &self,
        face: Face,
        slot: usize,
        values: &[PointValue],
    ) -> Result<Vec<[f64; 2]>, CoupledError> {
        if values.is_empty() {
            return Err(CoupledError::Exchange {
                region: self.name.clone(),
                reason: "empty boundary data".into(),
            });
        }
        let along = face.default_bin_axis();
        let mut pts: Vec<(f64, [f64; 2])> = values
            .iter()
            .map(|p| {
                (
                    [p.x - self.origin[0], p.y - self.origin[1]][along],
                    [p.u, p.v],
                )
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let fb = &self.sys.faces[slot];
        Ok((0..fb.nbins())
            .map(|b| {
                let (lo, hi) = fb.bin_range(b);
                interp(&pts, 0.5 * (lo + hi))
            })
            .collect())
    }

    /// The side of an interface a local point lies on, if any.
    fn on_interface(&self, q: [f64; 2]) -> Option<Side> {
        let l = self.sys.bx.len;
        let eps = 1e-9 * l[0].max(l[1]).max(1.0);
        Side::ALL.into_iter().find(|&s| {
            let a = s.normal_axis();
            let at = if s.is_lo() { 0.0 } else { l[a] };
            self.interface[s.index()] && (q[a] - at).abs() < eps
        })
    }
}

/// Linear interpolation of (s, value) pairs sorted by s, constant beyond the ends.
fn interp(pts: &[(f64, [f64; 2])], s: f64) -> [f64; 2] {
    if s <= pts[0].0 {
        return pts[0].1;
    }
    let last = pts.len() - 1;
    if s >= pts[last].0 {
        return pts[last].1;
    }
    let k = pts.partition_point(|p| p.0 < s).clamp(1, last);
    let (s0, a) = pts[k - 1];
    let (s1, b) = pts[k];
    let t = if s1 > s0 { (s - s0) / (s1 - s0) } else { 0.0 };
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

impl<F: PairForce> Solver for CoupledParticles<F> {
    type Error = CoupledError;

    fn describe(&self) -> String {
        format!(
            "{}: {} particles in {:.3}×{:.3}×{:.3}, dt {}",
            self.model,
            self.sys.p.len(),
            self.sys.bx.len[0],
            self.sys.bx.len[1],
            self.sys.bx.len[2],
            self.sys.integ.dt
        )
    }
    fn kind(&self) -> SolverKind {
        self.kind
    }
    fn dt(&self) -> f64 {
        self.sys.integ.dt
    }
    fn time(&self) -> f64 {
        self.sys.step as f64 * self.sys.integ.dt
    }
    fn particles(&self) -> u64 {
        self.sys.p.len() as u64
    }
    fn set_boundary(&mut self, side: usize, values: &[PointValue]) -> Result<(), CoupledError> {
        let (face, slot) = self.face_slot(side)?;
        let bins = self.to_bins(face, slot, values)?;
        let fb = &mut self.sys.faces[slot];
        for (b, uv) in bins.into_iter().enumerate() {
            fb.velocity[b] = [uv[0], uv[1], 0.0];
        }
        self.flux_dirty = true;
        Ok(())
    }
    /// The interface stress τ (force per area) becomes the adaptive-force amplitude of Eq. (5):
    /// the force on a particle at distance h is C w(h), w = (1 − h/r_c)⁴, and the particles of a
    /// layer of area A feel in total n A C ∫₀^{r_c} w dh = n A C r_c/5, so C = 5τ/(n r_c).
    fn set_interface_stress(
        &mut self,
        side: usize,
        stress: &[PointValue],
    ) -> Option<Result<(), CoupledError>> {
        Some((|| {
            if !self.interface.get(side).copied().unwrap_or(false) {
                return Err(CoupledError::Exchange {
                    region: self.name.clone(),
                    reason: format!(
                        "{} is not an interface side",
                        Side::from_index(side).map_or("?", Side::name)
                    ),
                });
            }
            let (face, slot) = self.face_slot(side)?;
            let bins = self.to_bins(face, slot, stress)?;
            let (n, rc) = (self.sys.ins.density, self.sys.pf.cutoff());
            let a = face.axis();
            let Some(sh) = self.sys.shear_at_mut(slot) else {
                return Err(CoupledError::Exchange {
                    region: self.name.clone(),
                    reason: "interface face has no adaptive force".into(),
                });
            };
            let k = 1.0 / sh.params.stress_per_c(n, rc);
            for (b, t) in bins.into_iter().enumerate() {
                let mut c = [t[0] * k, t[1] * k, 0.0];
                c[a] = 0.0; // tangential only
                sh.c[b] = c;
            }
            Ok(())
        })())
    }
    fn define_probes(&mut self, set: u32, points: &[[f64; 2]]) -> Result<(), CoupledError> {
        self.probes.insert(set, points.to_vec());
        Ok(())
    }
    fn begin_window(&mut self) {
        self.sys.reset_window();
        self.health.new_window();
        self.window_steps = 0;
    }
    fn step(&mut self) -> Result<(), CoupledError> {
        self.apply_flux_correction();
        self.sys.step_once();
        self.window_steps += 1;
        Ok(())
    }
    /// All `steps` on the region's worker threads in one hand-over ([`System::run`]); called
    /// step by step from the serving thread, every parallel pass of a step would wake the
    /// pool and put the caller to sleep (three times a step).
    fn advance(&mut self, steps: u64) -> Result<(), CoupledError> {
        self.apply_flux_correction();
        self.sys.run(steps as usize);
        self.window_steps += steps;
        Ok(())
    }
    fn sample(&mut self, set: u32, out: &mut Vec<SampleRecord>) -> Result<(), CoupledError> {
        out.clear();
        let pts = self
            .probes
            .get(&set)
            .ok_or_else(|| CoupledError::Exchange {
                region: self.name.clone(),
                reason: format!("probe set {set} was never defined"),
            })?;
        let local: Vec<[f64; 2]> = pts
            .iter()
            .map(|p| [p[0] - self.origin[0], p[1] - self.origin[1]])
            .collect();
        let mut s = self.sys.sample(&local, self.sample_cell);
        // on an interface: the velocity extrapolated to the face from two layers of width w
        // next to it, v_face = (3 v1 - v2)/2 with layer centres at w/2 and 3w/2 (as v_est of Eq. 5)
        let w = 0.5;
        for (k, q) in local.iter().enumerate() {
            if let Some(side) = self.on_interface(*q) {
                let out = side.outward_normal();
                let at = |h: f64| [q[0] - out[0] * h, q[1] - out[1] * h];
                let cell = if side.normal_axis() == 0 {
                    [w, self.sample_cell[1]]
                } else {
                    [self.sample_cell[0], w]
                };
                let l = self.sys.sample(&[at(0.5 * w), at(1.5 * w)], cell);
                let (a, b) = (&l[0], &l[1]);
                s[k].u = 1.5 * a.u - 0.5 * b.u;
                s[k].v = 1.5 * a.v - 0.5 * b.v;
                // variance of the extrapolated mean: 2.25 Var1/n1 + 0.25 Var2/n2; reported as a
                // per-sample variance with the first layer's count
                let scale = |v1: f64, v2: f64| {
                    if a.count == 0 || b.count == 0 {
                        v1
                    } else {
                        (2.25 * v1 / a.count as f64 + 0.25 * v2 / b.count as f64) * a.count as f64
                    }
                };
                s[k].var_u = scale(a.var_u, b.var_u);
                s[k].var_v = scale(a.var_v, b.var_v);
                s[k].count = a.count;
                s[k].density = a.density;
            }
        }
        out.extend(s.iter().zip(pts).map(|(s, p)| SampleRecord {
            x: p[0],
            y: p[1],
            u: s.u,
            v: s.v,
            var_u: s.var_u,
            var_v: s.var_v,
            count: s.count as f64,
            density: s.density,
        }));
        Ok(())
    }
    fn window_steps(&self) -> u64 {
        self.window_steps
    }
    /// [`HealthMonitor::measure`] of the particles now (O(N), once per exchange), its block
    /// positions moved from the box's corner to the wire's coordinates (case × length unit).
    fn health(&mut self) -> Option<Health> {
        let mut h = self.health.measure(
            &self.sys.p,
            &self.sys.grid,
            self.sys.flux(),
            self.initial_particles,
            self.sys.bx.volume(),
        );
        for k in 0..2 {
            h.density_max_at[k] += self.origin[k];
            h.density_min_at[k] += self.origin[k];
        }
        Some(h)
    }
    /// The inward velocity removed from every coupled bin by the last mass-flux correction.
    fn flux_correction(&self) -> f64 {
        self.last_flux_correction
    }
    fn save_state(&self, out: &mut dyn std::io::Write) -> Option<Result<(), CoupledError>> {
        let state = CouplingState {
            window_steps: self.window_steps,
            probes: self.probes.iter().map(|(k, v)| (*k, v.clone())).collect(),
            flux: (
                self.flux_dirty,
                self.flux_corrections,
                self.last_flux_correction,
                self.max_flux_correction,
                self.initial_particles,
            ),
        };
        Some(checkpoint::save(&state, &self.sys, out).map_err(|e| self.checkpoint_failed(e)))
    }
    fn restore_state(&mut self, input: &mut dyn std::io::Read) -> Option<Result<(), CoupledError>> {
        let state = match checkpoint::restore(&mut self.sys, input) {
            Ok(s) => s,
            Err(e) => return Some(Err(self.checkpoint_failed(e))),
        };
        self.window_steps = state.window_steps;
        self.probes = state.probes.into_iter().collect();
        (
            self.flux_dirty,
            self.flux_corrections,
            self.last_flux_correction,
            self.max_flux_correction,
            self.initial_particles,
        ) = state.flux;
        Some(Ok(()))
    }
    fn write_output(&mut self, dir: &std::path::Path) -> Result<(), CoupledError> {
        let faces: Vec<serde_json::Value> = self
            .sys
            .faces
            .iter()
            .enumerate()
            .map(|(slot, f)| {
                let shear = self.sys.shear_at(slot);
                let adapting = shear.filter(|s| s.params.adapts());
                serde_json::json!({
                    "face": f.face().name(),
                    "target_velocity": f.velocity,
                    "adaptive_force_c": shear.map(|s| s.c.clone()),
                    // none where C is set from outside (an interface: no estimate is made)
                    "estimated_velocity": adapting.map(|s| s.last_vest.clone()),
                    "velocity_error": adapting.map(|s| s.last_dv.clone()),
                    "updates": shear.map(|s| s.updates),
                    // C averaged over the second half of its updates (the single last value
                    // carries the noise of one estimation window)
                    "adaptive_force_c_late_mean": shear.and_then(|s| {
                        let late = &s.history[s.history.len() / 2..];
                        (!late.is_empty()).then(|| {
                            let mut m = vec![[0.0f64; 3]; s.c.len()];
                            for (c, _) in late {
                                for (mb, cb) in m.iter_mut().zip(c) {
                                    for k in 0..3 {
                                        mb[k] += cb[k] / late.len() as f64;
                                    }
                                }
                            }
                            m
                        })
                    }),
                    // the tangential stress that C stands for, n r_c C / (p + 1) (force per
                    // area on a fluid of uniform density n)
                    "stress_per_c": shear.map(|s| {
                        s.params.stress_per_c(self.sys.ins.density, self.sys.pf.cutoff())
                    }),
                })
            })
            .collect();
        let p = dir.join(format!("{}-faces.json", self.name));
        let text = serde_json::to_string_pretty(&serde_json::json!({
            "region": self.name,
            "particles": self.sys.p.len(),
            "steps": self.sys.step,
            // each insertion moves a particle, which invalidates the neighbour list
            "neighbour_builds": self.sys.nlist.builds(),
            "inserted": self.sys.flux().inserted,
            "deleted": self.sys.flux().deleted,
            "open_boundaries": self.open_boundary_report(),
            // wall seconds per stage of the step (stage_timers::Stage)
            "stages": self.sys.timers.report(),
            "faces": faces,
        }))
        .unwrap_or_default();
        std::fs::write(&p, text).map_err(|e| CoupledError::Exchange {
            region: self.name.clone(),
            reason: format!("cannot write {}: {e}", p.display()),
        })
    }
}

#[cfg(test)]
mod replica_tests {
    use super::replica_seed;

    /// Replica 0 keeps the case's seed (a region with `replicas = 1` runs as before); every
    /// other replica of every seed gets a seed of its own.
    #[test]
    fn every_replica_has_a_seed_of_its_own() {
        assert_eq!(replica_seed(7, 0), 7);
        let mut seen = std::collections::HashSet::new();
        for seed in 0..50u64 {
            for k in 0..64u32 {
                assert!(
                    seen.insert(replica_seed(seed, k)),
                    "seed {seed}, replica {k}"
                );
            }
        }
    }
}
