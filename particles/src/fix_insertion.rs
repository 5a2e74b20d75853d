//! Insertion and deletion at coupled faces from the normal flux n dt A v_n, as a
//! [`BoundaryModel`]: a particle beyond a coupled face after the drift has left the region;
//! before the force evaluation the flux of every bin is added to its running balance, the
//! particles that left are re-inserted where an insertion is most due, and due deletions are
//! matched with due insertions, so that N stays constant. Positions: uniform in the layer or a
//! region's [`InsertionPlacer`] (USHER in MD); velocities: Maxwellian about the bin's boundary
//! velocity.

use crate::boundary::{FaceBoundary, FaceKind};
use crate::fix::{BoundaryModel, Crossing, PreForce, Setup};
use crate::insertion::{FluxBalance, InsertionPlacer, InsertionSite, PlacementStats};
use crate::rng::StreamRng;
use crate::simbox::SimBox;

/// Insertion/deletion state of a region.
pub struct Insertion {
    pub flux: FluxBalance,
    /// Region-chosen insertion positions (None: uniform random in the layer).
    pub placer: Option<Box<dyn InsertionPlacer>>,
    rng: StreamRng,
}

type State = (FluxBalance, StreamRng, Option<Vec<u8>>);

impl Insertion {
    /// Counters of the placer, if it keeps them.
    pub fn placer_stats(&self) -> Option<PlacementStats> {
        self.placer.as_ref().and_then(|p| p.stats())
    }

    /// The particle closest to face slot `s` within bin `b` (deletion candidate).
    fn nearest_in_bin(ctx: &PreForce<'_>, s: usize, b: usize) -> Option<usize> {
        let fb = &ctx.faces[s];
        let a = fb.face().axis();
        let mut best: Option<(usize, f64)> = None;
        for i in 0..ctx.p.len() {
            let pos = ctx.p.pos(i);
            let h = fb.face().distance(ctx.bx, pos[a]);
            if h <= ctx.ins.layer && fb.bin_of(pos) == b && best.is_none_or(|(_, bh)| h < bh) {
                best = Some((i, h));
            }
        }
        best.map(|(i, _)| i)
    }

    /// Move particle i to a random position in the insertion layer of (s, b) with a
    /// Maxwellian velocity around the bin's boundary velocity. With a [`InsertionPlacer`] the
    /// position is the placer's; returns false (particle untouched) if it finds none.
    fn relocate(&mut self, ctx: &mut PreForce<'_>, i: usize, s: usize, b: usize) -> bool {
        let (bx, ins, faces) = (ctx.bx, ctx.ins, ctx.faces);
        let fb = &faces[s];
        let a = fb.face().axis();
        let (blo, bhi) = fb.bin_range(b);
        let mut pos = [0.0; 3];
        if let Some(placer) = self.placer.as_mut() {
            let site = InsertionSite {
                bx,
                p: &*ctx.p,
                face: fb,
                bin: b,
                layer: ins.layer,
                moving: i,
            };
            match placer.place(&site, &mut self.rng) {
                Some(q) => pos = q,
                None => return false,
            }
        } else {
            for (k, q) in pos.iter_mut().enumerate() {
                if k == a {
                    let h = ins.layer * self.rng.uniform();
                    *q = if fb.face().is_lo() {
                        bx.lo[a] + h
                    } else {
                        bx.hi(a) - h
                    };
                } else if k == fb.spec.bin_axis {
                    *q = blo + (bhi - blo) * self.rng.uniform();
                } else {
                    *q = bx.lo[k] + bx.len[k] * self.rng.uniform();
                }
            }
        }
        let sd = ins.kbt.sqrt();
        let vb = fb.velocity[b];
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = vb[k] + sd * self.rng.gaussian();
        }
        ctx.p.set_pos(i, pos);
        ctx.p.set_vel(i, v);
        // the particle jumped: its neighbours are not in the list
        ctx.jumped.push(i);
        if ctx.pv[0].len() == ctx.p.len() {
            for k in 0..3 {
                ctx.pv[k][i] = v[k];
            }
        }
        self.flux.due[s][b] -= 1;
        self.flux.net_in[s][b] += 1;
        self.flux.inserted += 1;
        true
    }

    /// Count the deletion of a particle in (s, b), or undo it (`undo`) when its insertion
    /// found no position.
    fn count_deletion(&mut self, s: usize, b: usize, undo: bool) {
        let d = if undo { -1 } else { 1 };
        self.flux.due[s][b] += d;
        self.flux.net_in[s][b] -= d;
        if undo {
            self.flux.deleted -= 1;
            self.flux.failed += 1;
        } else {
            self.flux.deleted += 1;
        }
    }
}

impl BoundaryModel for Insertion {
    /// Built only if a face is coupled: a wall (or a zero-overlap interface, also a wall here)
    /// has no normal velocity, so a region of walls and periodic sides has no flux to realise.
    /// A coupled face's normal velocity arrives at run time (`set_face_bins`), so it keeps the
    /// model even where the normal velocity is zero on average (a channel).
    fn build(setup: &Setup) -> Option<Self> {
        if !setup.faces.iter().any(|f| f.spec.kind == FaceKind::Coupled) {
            return None;
        }
        let bins: Vec<usize> = setup.faces.iter().map(FaceBoundary::nbins).collect();
        let mut flux = FluxBalance::new(&bins);
        // an exited particle is re-inserted at a coupled face, never at a wall
        flux.open = setup
            .faces
            .iter()
            .map(|f| f.spec.kind == FaceKind::Coupled)
            .collect();
        Some(Insertion {
            flux,
            placer: None,
            rng: StreamRng::new(setup.seed, 0xb0b),
        })
    }

    #[inline]
    fn post_drift(&self, face: &FaceBoundary, _bx: &SimBox, c: &mut Crossing) {
        if face.spec.kind == FaceKind::Coupled {
            c.exit = true;
        }
    }

    fn pre_force(&mut self, ctx: &mut PreForce<'_>) {
        let mut any = false;
        for (s, fb) in ctx.faces.iter().enumerate() {
            if fb.spec.kind != FaceKind::Coupled {
                continue;
            }
            let area = fb.bin_area(ctx.bx);
            for b in 0..fb.nbins() {
                let vin = fb.inward_velocity(b);
                if vin == 0.0 {
                    continue;
                }
                let q = ctx.ins.density * ctx.dt * area * vin;
                let k = FluxBalance::stochastic_round(q, self.rng.uniform());
                self.flux.due[s][b] += k;
                any = true;
            }
        }
        // particles that left through a coupled face: their deletion is counted in their bin
        // and they are re-inserted where an insertion is most due.
        for &(i, s, b) in ctx.exited {
            self.count_deletion(s, b, false);
            let target = self.flux.best_insertion().unwrap_or((s, b));
            if !self.relocate(ctx, i, target.0, target.1) {
                // no acceptable position: the particle stays (reflected) and is not deleted
                self.count_deletion(s, b, true);
            }
        }
        if !any {
            return;
        }
        while let (Some(ins), Some(del)) = (self.flux.max_insertion(), self.flux.max_deletion()) {
            let Some(i) = Self::nearest_in_bin(ctx, del.0, del.1) else {
                break;
            };
            self.count_deletion(del.0, del.1, false);
            if !self.relocate(ctx, i, ins.0, ins.1) {
                self.count_deletion(del.0, del.1, true);
                break;
            }
        }
    }

    fn describe(&self, _faces: &[FaceBoundary]) -> (&'static str, Vec<bool>) {
        ("insertion/deletion", self.flux.open.clone())
    }

    fn save_state(&self) -> Result<Vec<u8>, String> {
        let placer = self.placer.as_ref().map(|p| p.save_state());
        bincode::serialize(&(&self.flux, &self.rng, placer)).map_err(|e| e.to_string())
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), String> {
        let (flux, rng, placer): State = bincode::deserialize(state).map_err(|e| e.to_string())?;
        if placer.is_some() != self.placer.is_some() {
            return Err("the insertion placer differs from the region's".into());
        }
        if let (Some(p), Some(b)) = (self.placer.as_mut(), &placer) {
            p.restore_state(b)?;
        }
        self.flux = flux;
        self.rng = rng;
        Ok(())
    }
}
