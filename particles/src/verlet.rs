//! Verlet neighbour list with a skin (each pair stored once) and the slab-coloured force loop
//! that uses Newton's third law.
//!
//! **List.** Pairs with |r_i − r_j| < r_c + skin are found from a cell list of edge ≥ r_c + skin
//! over a half stencil (13 neighbour cells and the upper half of a particle's own cell). The list
//! stays valid while no particle has moved more than skin/2 since it was built; it is rebuilt
//! (and the particles re-sorted by cell) only then, when the particle count changes, or when
//! asked to. The skin is shrunk on a small periodic box so that L ≥ 2 (r_c + skin) holds on
//! every periodic axis: then at most one periodic image of a pair is in range, and the force
//! loop can take the minimum image instead of storing image shifts.
//!
//! **Force loop.** The particles are sorted by cell with x the slowest index, so the cells of
//! one x-slab hold a contiguous range of particles, and the half stencil of a slab only reaches
//! the slab itself and the next one. Slabs of one colour (even, odd, and the last slab of an odd
//! periodic count on its own) therefore write disjoint particle ranges and run in parallel
//! without locks; colours run one after the other. Each pair is evaluated once and added to i
//! and subtracted from j (F_ij = −F_ji, exact for an antisymmetric pair force). The order in
//! which contributions are added to a particle depends on the slabs alone, so forces are
//! bit-identical for any number of threads.

use crate::cell_list::CellList;
use crate::force::{PairForce, PairNoise};
use crate::rng::{pair_step_key, tag_key};
use crate::simbox::SimBox;
use crate::storage::Particles;
use rayon::prelude::*;

/// Default Verlet skin (reduced units), as LAMMPS' `neighbor 0.3 bin`.
pub const DEFAULT_SKIN: f64 = 0.3;

/// Candidates filtered per batch in the force loop and the list build.
const CHUNK: usize = 64;

/// Particles per task of the per-particle parallel passes.
const PASS_CHUNK: usize = 4096;

/// Neighbour list of one x-slab of cells.
#[derive(Clone, Debug, Default)]
struct Slab {
    /// Particle range `lo..hi` of the slab (sorted order at the last build).
    lo: usize,
    hi: usize,
    /// `js[off[k]..off[k + 1]]` are the neighbours of particle `lo + k`.
    off: Vec<u32>,
    js: Vec<u32>,
}

/// Verlet list with skin and its cell list.
#[derive(Clone, Debug)]
pub struct VerletList {
    rc: f64,
    skin: f64,
    /// Cell list of edge ≥ r_c + skin; it orders the particles.
    pub cells: CellList,
    slabs: Vec<Slab>,
    /// Slab indices of each colour, in increasing order.
    colours: Vec<Vec<usize>>,
    /// Positions at the last build.
    x0: [Vec<f64>; 3],
    built_for: Option<usize>,
    dirty: bool,
    builds: u64,
    half_len: [f64; 3],
    len: [f64; 3],
    /// Per-particle noise key of the current force evaluation.
    keys: Vec<u64>,
    /// Per-slab sum of pair virials r_ij · F_ij.
    slab_virial: Vec<f64>,
}

/// Mutable view of the force arrays a slab may write: `base..` in `a`, `0..b.len()` in `b`
/// (the first slab's range, for the last slab of a periodic axis).
struct Window<'a> {
    base: usize,
    a: [&'a mut [f64]; 3],
    b: [&'a mut [f64]; 3],
}

impl Window<'_> {
    #[inline(always)]
    fn add(&mut self, j: usize, f: [f64; 3]) {
        if j >= self.base {
            let k = j - self.base;
            self.a[0][k] += f[0];
            self.a[1][k] += f[1];
            self.a[2][k] += f[2];
        } else {
            self.b[0][j] += f[0];
            self.b[1][j] += f[1];
            self.b[2][j] += f[2];
        }
    }
}

impl VerletList {
    /// A list for pair cutoff `rc` with the requested `skin` (shrunk to fit small periodic
    /// boxes, see the module docs).
    pub fn new(bx: &SimBox, rc: f64, skin: f64) -> Self {
        let mut skin = skin.max(0.0);
        let mut half_len = [f64::INFINITY; 3];
        for a in 0..3 {
            if bx.periodic[a] {
                skin = skin.min(0.5 * bx.len[a] - rc).max(0.0);
                half_len[a] = 0.5 * bx.len[a];
            }
        }
        let cells = CellList::new(bx, rc + skin);
        let nsl = cells.nc[0];
        let mut colours = vec![Vec::new(), Vec::new(), Vec::new()];
        for s in 0..nsl {
            let c = if bx.periodic[0] && nsl % 2 == 1 && nsl > 1 && s == nsl - 1 {
                2
            } else {
                s % 2
            };
            colours[c].push(s);
        }
        colours.retain(|c| !c.is_empty());
        Self {
            rc,
            skin,
            cells,
            slabs: vec![Slab::default(); nsl],
            colours,
            x0: [Vec::new(), Vec::new(), Vec::new()],
            built_for: None,
            dirty: true,
            builds: 0,
            half_len,
            len: bx.len,
            keys: Vec::new(),
            slab_virial: vec![0.0; nsl],
        }
    }

    /// The skin in use.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// True when the list was built for `n` particles and not invalidated since (it may still
    /// need a rebuild for displacement; positions after a force evaluation are covered).
    pub fn is_current(&self, n: usize) -> bool {
        !self.dirty && self.built_for == Some(n)
    }

    /// Number of builds so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Force a rebuild at the next [`VerletList::update`].
    pub fn invalidate(&mut self) {
        self.dirty = true;
    }

    /// Sum of r_ij · F_ij over the pairs of the last force evaluation (conservative part).
    pub fn virial_sum(&self) -> f64 {
        self.slab_virial.iter().sum()
    }

    /// Total number of stored pairs.
    pub fn pairs(&self) -> usize {
        self.slabs.iter().map(|s| s.js.len()).sum()
    }

    /// Heap bytes held, for the memory report.
    pub fn heap_bytes(&self) -> usize {
        let lists: usize = self
            .slabs
            .iter()
            .map(|s| 4 * (s.off.capacity() + s.js.capacity()))
            .sum();
        lists
            + 8 * (self.x0.iter().map(|v| v.capacity()).sum::<usize>() + self.keys.capacity())
            + self.cells.heap_bytes()
    }

    /// Largest squared displacement of a particle since the last build (minimum image).
    fn max_disp2(&self, p: &Particles) -> f64 {
        let (h, l) = (self.half_len, self.len);
        let d = |a: usize, x: f64, x0: f64| {
            let mut d = x - x0;
            if d > h[a] {
                d -= l[a];
            } else if d < -h[a] {
                d += l[a];
            }
            d
        };
        let (x0, y0, z0) = (&self.x0[0], &self.x0[1], &self.x0[2]);
        (0..p.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| {
                let dx = d(0, p.x[i], x0[i]);
                let dy = d(1, p.y[i], y0[i]);
                let dz = d(2, p.z[i], z0[i]);
                dx * dx + dy * dy + dz * dz
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Rebuild if needed (see the module docs). `extra` per-particle arrays are permuted with
    /// the particles when they are re-sorted. Returns true when the list was rebuilt.
    pub fn update(&mut self, bx: &SimBox, p: &mut Particles, extra: &mut [&mut Vec<f64>]) -> bool {
        let n = p.len();
        let stale = self.dirty
            || self.built_for != Some(n)
            || self.max_disp2(p) > 0.25 * self.skin * self.skin;
        if !stale {
            return false;
        }
        self.build(bx, p, extra);
        true
    }

    fn build(&mut self, bx: &SimBox, p: &mut Particles, extra: &mut [&mut Vec<f64>]) {
        self.cells.rebuild(bx, p, extra);
        let n = p.len();
        let cells = &self.cells;
        let nc = cells.nc;
        let per_slab = nc[1] * nc[2];
        let cut2 = (self.rc + self.skin) * (self.rc + self.skin);
        let stencil = half_stencil();
        let (x, y, z) = (&p.x[..], &p.y[..], &p.z[..]);
        self.slabs.par_iter_mut().enumerate().for_each(|(s, sl)| {
            sl.lo = cells.cell_start[s * per_slab];
            sl.hi = cells.cell_start[(s + 1) * per_slab];
            sl.off.clear();
            sl.js.clear();
            sl.off.push(0);
            let mut nbr = [(0usize, [0.0f64; 3]); 14];
            let mut buf = [0u32; CHUNK];
            for cy in 0..nc[1] {
                for cz in 0..nc[2] {
                    let c = cells.cell_index([s, cy, cz]);
                    let mut nn = 0;
                    for d in &stencil {
                        if let Some(nb) = cells.offset_cell(bx, [s, cy, cz], *d) {
                            nbr[nn] = nb;
                            nn += 1;
                        }
                    }
                    let (clo, chi) = (cells.cell_start[c], cells.cell_start[c + 1]);
                    for i in clo..chi {
                        let (xi, yi, zi) = (x[i], y[i], z[i]);
                        for (q, &(nb, sh)) in nbr[..nn].iter().enumerate() {
                            // the own cell (first in the stencil) holds each pair once: j > i
                            let lo = if q == 0 { i + 1 } else { cells.cell_start[nb] };
                            let hi = cells.cell_start[nb + 1];
                            let (sx, sy, sz) = (xi - sh[0], yi - sh[1], zi - sh[2]);
                            let mut j0 = lo;
                            while j0 < hi {
                                let j1 = hi.min(j0 + CHUNK);
                                let mut m = 0;
                                for j in j0..j1 {
                                    let dx = sx - x[j];
                                    let dy = sy - y[j];
                                    let dz = sz - z[j];
                                    buf[m] = j as u32;
                                    m += usize::from(dx * dx + dy * dy + dz * dz < cut2);
                                }
                                sl.js.extend_from_slice(&buf[..m]);
                                j0 = j1;
                            }
                        }
                        sl.off.push(sl.js.len() as u32);
                    }
                }
            }
        });
        for a in 0..3 {
            self.x0[a].clear();
            self.x0[a].extend_from_slice(p.coord(a));
        }
        self.built_for = Some(n);
        self.dirty = false;
        self.builds += 1;
    }

    /// Visit every pair within `cut` (≤ r_c + skin) once, as (i, j, r_i − r_j minimum image,
    /// r²), serially in list order. The list must be current (as after a force evaluation).
    pub fn for_each_pair(
        &self,
        p: &Particles,
        cut: f64,
        mut f: impl FnMut(usize, usize, [f64; 3], f64),
    ) {
        let cut2 = cut * cut;
        for sl in &self.slabs {
            for i in sl.lo..sl.hi {
                let k = i - sl.lo;
                for &j in &sl.js[sl.off[k] as usize..sl.off[k + 1] as usize] {
                    let j = j as usize;
                    let dr = self.min_image([p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]]);
                    let r2 = dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2];
                    if r2 < cut2 {
                        f(i, j, dr, r2);
                    }
                }
            }
        }
    }

    #[inline(always)]
    fn min_image(&self, mut d: [f64; 3]) -> [f64; 3] {
        for a in 0..3 {
            if d[a] > self.half_len[a] {
                d[a] -= self.len[a];
            } else if d[a] < -self.half_len[a] {
                d[a] += self.len[a];
            }
        }
        d
    }

    /// Pair forces into `p.f*` (overwritten) at velocities `vel`, each pair evaluated once.
    /// The pair noise of (i, j) is keyed on (seed, step, tags) as [`crate::rng::pair_xi`].
    /// The list must be current ([`VerletList::update`]).
    pub fn forces<F: PairForce>(
        &mut self,
        pf: &F,
        p: &mut Particles,
        vel: [&[f64]; 3],
        seed: u64,
        step: u64,
        dt: f64,
    ) {
        let rc2 = pf.cutoff() * pf.cutoff();
        let step_key = pair_step_key(seed, step);
        let n = p.len();
        let Particles {
            x,
            y,
            z,
            fx,
            fy,
            fz,
            tag,
            ..
        } = p;
        let (x, y, z, tag) = (&x[..], &y[..], &z[..], &tag[..]);
        self.keys.resize(n, 0);
        // one parallel pass: zero the forces and key each particle's pair noise
        self.keys
            .par_chunks_mut(PASS_CHUNK)
            .zip(fx.par_chunks_mut(PASS_CHUNK))
            .zip(fy.par_chunks_mut(PASS_CHUNK))
            .zip(fz.par_chunks_mut(PASS_CHUNK))
            .zip(tag.par_chunks(PASS_CHUNK))
            .for_each(|((((k, fx), fy), fz), t)| {
                for (k, &t) in k.iter_mut().zip(t) {
                    *k = tag_key(step_key, t);
                }
                fx.fill(0.0);
                fy.fill(0.0);
                fz.fill(0.0);
            });
        let keys = &self.keys[..];
        let (h, l) = (self.half_len, self.len);
        let slabs = &self.slabs;
        let periodic_x = h[0].is_finite();
        let [vx, vy, vz] = vel;
        for colour in &self.colours {
            let wins = windows(
                [&mut fx[..], &mut fy[..], &mut fz[..]],
                slabs,
                colour,
                periodic_x,
            );
            let vir: Vec<(usize, f64)> = wins
                .into_par_iter()
                .zip(colour.par_iter())
                .map(|(mut w, &s)| {
                    let sl = &slabs[s];
                    let mut vir = 0.0;
                    // candidates are first filtered into a small buffer without branches,
                    // then the pairs inside r_c are evaluated back to back
                    let mut bj = [0u32; CHUNK];
                    let mut bd = [[0.0f64; 4]; CHUNK];
                    for i in sl.lo..sl.hi {
                        let k = i - sl.lo;
                        let (xi, yi, zi) = (x[i], y[i], z[i]);
                        let (vxi, vyi, vzi) = (vx[i], vy[i], vz[i]);
                        let (ti, ki) = (tag[i], keys[i]);
                        let mut acc = [0.0; 3];
                        let list = &sl.js[sl.off[k] as usize..sl.off[k + 1] as usize];
                        for chunk in list.chunks(CHUNK) {
                            let mut m = 0;
                            for &j in chunk {
                                let ju = j as usize;
                                let mut dx = xi - x[ju];
                                let mut dy = yi - y[ju];
                                let mut dz = zi - z[ju];
                                dx += l[0] * (f64::from(dx < -h[0]) - f64::from(dx > h[0]));
                                dy += l[1] * (f64::from(dy < -h[1]) - f64::from(dy > h[1]));
                                dz += l[2] * (f64::from(dz < -h[2]) - f64::from(dz > h[2]));
                                let r2 = dx * dx + dy * dy + dz * dz;
                                bj[m] = j;
                                bd[m] = [dx, dy, dz, r2];
                                m += usize::from(r2 < rc2 && r2 > 0.0);
                            }
                            for q in 0..m {
                                let j = bj[q] as usize;
                                let [dx, dy, dz, r2] = bd[q];
                                let tj = tag[j];
                                let noise = if ti < tj {
                                    PairNoise::from_key(ki, tj)
                                } else {
                                    PairNoise::from_key(keys[j], ti)
                                };
                                let out = pf.pair(
                                    r2,
                                    [dx, dy, dz],
                                    [vxi - vx[j], vyi - vy[j], vzi - vz[j]],
                                    noise,
                                    dt,
                                );
                                let f = [out.f_over_r * dx, out.f_over_r * dy, out.f_over_r * dz];
                                acc[0] += f[0];
                                acc[1] += f[1];
                                acc[2] += f[2];
                                w.add(j, [-f[0], -f[1], -f[2]]);
                                vir += out.virial;
                            }
                        }
                        w.add(i, acc);
                    }
                    (s, vir)
                })
                .collect();
            for (s, v) in vir {
                self.slab_virial[s] = v;
            }
        }
    }
}

/// Half stencil: (1, *, *), (0, 1, *), (0, 0, 1) and the own cell (0, 0, 0).
fn half_stencil() -> Vec<[i64; 3]> {
    let mut s = vec![[0, 0, 0]];
    for dy in -1..=1 {
        for dz in -1..=1 {
            s.push([1, dy, dz]);
        }
    }
    for dz in -1..=1 {
        s.push([0, 1, dz]);
    }
    s.push([0, 0, 1]);
    s
}

/// Carve the force arrays into the disjoint windows of the slabs of one colour: slab s owns
/// its own particles and those of slab s + 1 (the first slab for the last one when x is
/// periodic).
fn windows<'a>(
    f: [&'a mut [f64]; 3],
    slabs: &[Slab],
    colour: &[usize],
    periodic_x: bool,
) -> Vec<Window<'a>> {
    let nsl = slabs.len();
    let n = f[0].len();
    let [mut rx, mut ry, mut rz] = f;
    let wraps = |s: usize| periodic_x && nsl > 1 && s == nsl - 1;
    // the first slab's range goes to the wrapping slab, if it is in this colour
    let mut head: [&'a mut [f64]; 3] = [&mut [], &mut [], &mut []];
    let mut consumed = 0;
    if colour.iter().any(|&s| wraps(s)) {
        let cut = slabs[0].hi;
        let (hx, tx) = rx.split_at_mut(cut);
        let (hy, ty) = ry.split_at_mut(cut);
        let (hz, tz) = rz.split_at_mut(cut);
        head = [hx, hy, hz];
        (rx, ry, rz) = (tx, ty, tz);
        consumed = cut;
    }
    let mut out = Vec::with_capacity(colour.len());
    for &s in colour {
        let lo = slabs[s].lo;
        let end = if wraps(s) || s + 1 >= nsl {
            n
        } else {
            slabs[s + 1].hi
        };
        let skip = lo - consumed;
        let take = end - lo;
        let (_, tx) = rx.split_at_mut(skip);
        let (_, ty) = ry.split_at_mut(skip);
        let (_, tz) = rz.split_at_mut(skip);
        let (wx, tx) = tx.split_at_mut(take);
        let (wy, ty) = ty.split_at_mut(take);
        let (wz, tz) = tz.split_at_mut(take);
        (rx, ry, rz) = (tx, ty, tz);
        consumed = end;
        let b = if wraps(s) {
            std::mem::take(&mut head)
        } else {
            [&mut [][..], &mut [][..], &mut [][..]]
        };
        out.push(Window {
            base: lo,
            a: [wx, wy, wz],
            b,
        });
    }
    out
}
