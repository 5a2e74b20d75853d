//! First half of the Groot–Warren step (see [`crate::integrator`]):
//! r ← r + dt v + dt²/2 f,  v ← v + dt/2 f,  predicted ṽ = v + λ dt f,
//! with the boundary models' `post_drift` hooks ([`crate::fix`]: reflection (6), exits) at the
//! faces and wrapping on periodic axes. Particles are
//! independent here, so the drift runs in parallel over chunks (about four per thread); the
//! particles that left through a coupled face are reported in index order whatever the thread
//! count. The same sweep measures the largest displacement since the neighbour list was built,
//! so the list needs no pass of its own to decide whether to rebuild.

use crate::boundary::FaceBoundary;
use crate::fix::{Crossing, Exit};
use crate::fix_registry::Model;
use crate::simbox::SimBox;
use crate::storage::Particles;
use crate::verlet::RefPositions;
use rayon::prelude::*;

/// Fewest particles per parallel task.
const MIN_CHUNK: usize = 256;

/// What the drift needs to know about the region.
pub(crate) struct DriftCtx<'a> {
    pub bx: &'a SimBox,
    pub faces: &'a [FaceBoundary],
    /// `face_slot[axis][0 = lo, 1 = hi]`: index into `faces`.
    pub face_slot: &'a [[Option<usize>; 2]; 3],
    /// The boundary models, whose `post_drift` hooks see every particle beyond a face.
    pub models: &'a [Model],
    pub dt: f64,
    pub lambda: f64,
    /// Positions at the last neighbour-list build (None: the list will be rebuilt anyway).
    pub reference: Option<RefPositions<'a>>,
}

/// One chunk's arrays.
struct Chunk<'a> {
    base: usize,
    r: [&'a mut [f64]; 3],
    v: [&'a mut [f64]; 3],
    f: [&'a [f64]; 3],
    pv: Option<[&'a mut [f64]; 3]>,
}

/// The exits of each chunk, kept from step to step so that the drift allocates only while the
/// buffers grow.
#[derive(Default)]
pub(crate) struct ExitBuffers(Vec<Vec<Exit>>);

/// Drift all particles; `pv` (the predicted velocities) is written when given (λ ≠ ½).
/// `exits` receives (particle, face slot, bin) of the particles that left through a coupled
/// face (clamped onto it), in increasing particle order. Returns the largest squared
/// displacement (minimum image) from `ctx.reference`, if given.
pub(crate) fn drift(
    ctx: &DriftCtx,
    p: &mut Particles,
    pv: Option<&mut [Vec<f64>; 3]>,
    exits: &mut Vec<Exit>,
    buffers: &mut ExitBuffers,
) -> Option<f64> {
    let Particles {
        x,
        y,
        z,
        vx,
        vy,
        vz,
        fx,
        fy,
        fz,
        ..
    } = p;
    // about four tasks per thread (the result does not depend on the split)
    let threads = rayon::current_num_threads().max(1);
    let chunk = x.len().div_ceil(4 * threads).max(MIN_CHUNK);
    let mut pvi = pv.map(|[a, b, c]| {
        (
            a.chunks_mut(chunk),
            b.chunks_mut(chunk),
            c.chunks_mut(chunk),
        )
    });
    let mut chunks = Vec::with_capacity(x.len() / chunk + 1);
    let it = x
        .chunks_mut(chunk)
        .zip(y.chunks_mut(chunk))
        .zip(z.chunks_mut(chunk))
        .zip(vx.chunks_mut(chunk))
        .zip(vy.chunks_mut(chunk))
        .zip(vz.chunks_mut(chunk))
        .zip(fx.chunks(chunk))
        .zip(fy.chunks(chunk))
        .zip(fz.chunks(chunk));
    for (k, ((((((((x, y), z), vx), vy), vz), fx), fy), fz)) in it.enumerate() {
        let pv = pvi
            .as_mut()
            .and_then(|(a, b, c)| Some([a.next()?, b.next()?, c.next()?]));
        chunks.push(Chunk {
            base: k * chunk,
            r: [x, y, z],
            v: [vx, vy, vz],
            f: [fx, fy, fz],
            pv,
        });
    }
    let nc = chunks.len();
    let bufs = &mut buffers.0;
    if bufs.len() < nc {
        bufs.resize_with(nc, Vec::new);
    }
    let moved2 = chunks
        .into_par_iter()
        .zip(bufs[..nc].par_iter_mut())
        .map(|(c, e)| drift_chunk(ctx, c, e))
        .reduce(|| 0.0, f64::max);
    exits.clear();
    for e in &bufs[..nc] {
        exits.extend_from_slice(e);
    }
    ctx.reference.as_ref().map(|_| moved2)
}

/// Drift one chunk; its exits replace the contents of `exits`. Returns its largest squared
/// displacement.
fn drift_chunk(ctx: &DriftCtx, mut c: Chunk, exits: &mut Vec<Exit>) -> f64 {
    let (bx, dt, lam) = (ctx.bx, ctx.dt, ctx.lambda);
    exits.clear();
    let mut moved2: f64 = 0.0;
    for k in 0..c.r[0].len() {
        let f = [c.f[0][k], c.f[1][k], c.f[2][k]];
        let v = [c.v[0][k], c.v[1][k], c.v[2][k]];
        let old = [c.r[0][k], c.r[1][k], c.r[2][k]];
        let mut new = [0.0; 3];
        let mut vb = [0.0; 3];
        let mut pv = [0.0; 3];
        // a particle leaving through two coupled faces in a corner is one exit (the first axis)
        let mut gone = false;
        for a in 0..3 {
            new[a] = old[a] + dt * v[a] + 0.5 * dt * dt * f[a];
            vb[a] = v[a] + 0.5 * dt * f[a];
            pv[a] = v[a] + lam * dt * f[a];
        }
        for a in 0..3 {
            if bx.periodic[a] {
                new[a] = bx.wrap(a, new[a]);
                continue;
            }
            let side = if new[a] < bx.lo[a] {
                0
            } else if new[a] > bx.hi(a) {
                1
            } else {
                continue;
            };
            let Some(slot) = ctx.face_slot[a][side] else {
                continue;
            };
            let fb = &ctx.faces[slot];
            let mut cross = Crossing {
                slot,
                axis: a,
                bin: fb.bin_of(new),
                old: old[a],
                new: new[a],
                v: vb[a],
                pv: pv[a],
                dt,
                exit: false,
            };
            for m in ctx.models {
                m.post_drift(fb, bx, &mut cross);
            }
            (new[a], vb[a], pv[a]) = (cross.new, cross.v, cross.pv);
            let inside = new[a] >= bx.lo[a] && new[a] <= bx.hi(a);
            if !inside {
                if cross.exit && !gone {
                    exits.push((c.base + k, slot, cross.bin));
                    gone = true;
                }
                new[a] = new[a].clamp(bx.lo[a], bx.hi(a));
            }
        }
        for a in 0..3 {
            c.r[a][k] = new[a];
            c.v[a][k] = vb[a];
        }
        if let Some(r) = &ctx.reference {
            let i = c.base + k;
            let mut d2 = 0.0;
            for a in 0..3 {
                let mut d = new[a] - r.x0[a][i];
                if d > r.half_len[a] {
                    d -= r.len[a];
                } else if d < -r.half_len[a] {
                    d += r.len[a];
                }
                d2 += d * d;
            }
            moved2 = moved2.max(d2);
        }
        if let Some(pvs) = c.pv.as_mut() {
            for a in 0..3 {
                pvs[a][k] = pv[a];
            }
        }
    }
    moved2
}
