//! Adaptive shear force, Eq. (5), as a [`BoundaryModel`]: the tangential force C_k w(h) of its
//! bin on a particle within r_c of a face; every step the velocities of the estimation layers
//! are accumulated, every m steps C is updated ([`AdaptiveShear::end_step`]). A face whose C
//! is set from outside ([`crate::adaptive_shear::AdaptiveShearParams::adapts`]
//! false) accumulates nothing.

use crate::adaptive_shear::AdaptiveShear;
use crate::boundary::{FaceBoundary, FaceKind};
use crate::fix::{BoundaryModel, EndOfStep, Near, Setup};

/// Adaptive shear state per face slot (None: the face has no tangential forcing).
#[derive(Clone, Debug)]
pub struct AdaptiveShearForce {
    pub faces: Vec<Option<AdaptiveShear>>,
    /// The particles near a face, in index order (scratch of `end_of_step`).
    near: Vec<u32>,
}

/// A wall whose bins end at another wall moving with a different velocity (the lid of a cavity
/// at its side walls) cannot reach its target in the end bin: the end bin takes the adaptive
/// force of its inner neighbour ([`AdaptiveShear::follow`]). Corners of walls with equal
/// velocities, and of walls with coupled sides, adapt every bin.
fn mark_singular_corners(shear: &mut [Option<AdaptiveShear>], setup: &Setup) {
    let faces = setup.faces;
    for f in 0..faces.len() {
        let (ba, n) = (faces[f].spec.bin_axis, faces[f].nbins());
        if faces[f].spec.kind != FaceKind::Wall || setup.bx.periodic[ba] || n < 2 {
            continue;
        }
        for (end, bin, inner) in [(0, 0, 1), (1, n - 1, n - 2)] {
            let Some(o) = setup.face_slot[ba][end] else {
                continue;
            };
            let other = &faces[o];
            if other.spec.kind == FaceKind::Wall && other.spec.velocity != faces[f].spec.velocity {
                if let Some(sh) = shear[f].as_mut() {
                    sh.follow[bin] = Some(inner);
                }
            }
        }
    }
}

impl BoundaryModel for AdaptiveShearForce {
    fn build(setup: &Setup) -> Option<Self> {
        let mut faces: Vec<Option<AdaptiveShear>> = setup
            .faces
            .iter()
            .map(|f| {
                f.spec
                    .shear
                    .map(|p| AdaptiveShear::new(p, f.face(), f.nbins(), setup.rc))
            })
            .collect();
        mark_singular_corners(&mut faces, setup);
        faces
            .iter()
            .any(Option::is_some)
            .then_some(AdaptiveShearForce {
                faces,
                near: Vec::new(),
            })
    }

    fn describe(&self, _faces: &[FaceBoundary]) -> (&'static str, Vec<bool>) {
        (
            "adaptive shear force (Eq. 5)",
            self.faces.iter().map(Option::is_some).collect(),
        )
    }

    #[inline]
    fn external_force(&self, at: &Near<'_>, f: &mut [f64; 3]) {
        if let Some(sh) = &self.faces[at.slot] {
            let ft = sh.force(at.face.bin_of(at.pos), at.h);
            for k in 0..3 {
                f[k] += ft[k];
            }
        }
    }

    fn end_of_step(&mut self, ctx: &EndOfStep<'_>) {
        let p = ctx.p;
        for (fb, sh) in ctx.faces.iter().zip(self.faces.iter_mut()) {
            let Some(sh) = sh.as_mut() else {
                continue;
            };
            if !sh.params.adapts() {
                // C is set from outside: no estimate, only the step count and C's history
                sh.end_step(&fb.velocity);
                continue;
            }
            let (face, a) = (fb.face(), fb.face().axis());
            let hmax = sh.params.layer_offset + 2.0 * sh.params.layer_width;
            // the particles within hmax, found by a branch-free pass over one coordinate, then
            // accumulated in index order (the order of one loop over all particles)
            let c = &p.coord(a)[..p.len()];
            self.near.resize(c.len() + 1, 0);
            let mut m = 0;
            for (i, &ci) in c.iter().enumerate() {
                self.near[m] = i as u32;
                m += usize::from(face.distance(ctx.bx, ci) < hmax);
            }
            for &i in &self.near[..m] {
                let i = i as usize;
                let pos = [p.x[i], p.y[i], p.z[i]];
                let h = face.distance(ctx.bx, pos[a]);
                sh.accumulate_particle(fb.bin_of(pos), h, [p.vx[i], p.vy[i], p.vz[i]]);
            }
            sh.end_step(&fb.velocity);
        }
    }

    fn save_state(&self) -> Result<Vec<u8>, String> {
        bincode::serialize(&self.faces).map_err(|e| e.to_string())
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), String> {
        let faces: Vec<Option<AdaptiveShear>> =
            bincode::deserialize(state).map_err(|e| e.to_string())?;
        let layout = |v: &[Option<AdaptiveShear>]| -> Vec<Option<usize>> {
            v.iter().map(|s| s.as_ref().map(|s| s.c.len())).collect()
        };
        if layout(&faces) != layout(&self.faces) {
            return Err(format!(
                "adaptive shear bins per face {:?}, the region has {:?}",
                layout(&faces),
                layout(&self.faces)
            ));
        }
        self.faces = faces;
        Ok(())
    }
}
