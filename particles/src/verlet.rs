//! Verlet neighbour list with a skin (each pair stored once) and the slab-parallel force loop
//! that uses Newton's third law.
//!
//! **List.** Pairs with |r_i − r_j| < r_c + skin are found from a cell list of edge ≥ r_c + skin
//! over a half stencil (13 neighbour cells and the upper half of a particle's own cell). The list
//! stays valid while no particle has moved more than skin/2 since it was built; it is rebuilt
//! (and the particles re-sorted by cell) only then, when the particle count changes, or when
//! asked to. A particle that an insertion moved to a new place ([`VerletList::relocated`])
//! does not force a rebuild: until the next one, its pairs that the list does not hold are
//! found from the cell list at every evaluation (the other particles are still within skin/2
//! of the positions they were sorted by), up to [`MAX_JUMPED`] such particles. The skin is shrunk on a small periodic box so that L ≥ 2 (r_c + skin) holds on
//! every periodic axis: then at most one periodic image of a pair is in range, and the force
//! loop can take the minimum image instead of storing image shifts.
//!
//! **Force loop.** The particles are sorted by cell with x the slowest index, so the cells of
//! one x-slab hold a contiguous range of particles, and the half stencil of a slab only reaches
//! the slab itself and the next one (the first, across a periodic x). Each pair is evaluated
//! once (F_ij = −F_ji, exact for an antisymmetric pair force): a slab adds its pairs' forces on
//! its own particles and on the next slab's particles into a force buffer of its own (own range
//! first, then the next slab's, so the slot of a partner j is j − lo or j − lo' + len without a
//! branch). Every buffer is written by exactly one slab, so all slabs run in one parallel pass
//! without locks or colours; a second pass ([`VerletList::finish`]) sums the two buffers that
//! hold each particle's force into `p.f*`, adds the external forces and can apply the second
//! half kick of the integrator in the same sweep. The order in which contributions are added
//! to a particle depends on the slabs alone, so forces are bit-identical for any number of
//! threads.
//!
//! **Kernels.** A slab's list build is in `list_build`, its pair pass in
//! `pair_pass` (filter, gather, batched forces, sums); both are compiled once per filter
//! version, scalar, AVX2, NEON and AVX-512 ([`crate::simd::Kernel`], chosen at run time,
//! bit-identical results).

use crate::cell_list::CellList;
use crate::force::{PairForce, PairNoise};
use crate::list_build::{build_slab, BuildInputs};
use crate::pair_pass::{slab_pairs, PassInputs};
use crate::rng::{pair_step_key, tag_key};
use crate::simbox::SimBox;
use crate::simd::{Frame, Kernel, Partners};
use crate::slab::Slab;
use crate::storage::Particles;
use rayon::prelude::*;

/// Default Verlet skin (reduced units), as LAMMPS' `neighbor 0.3 bin`.
pub const DEFAULT_SKIN: f64 = 0.3;

/// Smallest number of particles per task of the per-particle parallel passes.
const MIN_TASK: usize = 256;

/// Most particles that may jump between two builds; one more rebuilds the list.
pub const MAX_JUMPED: usize = 256;

/// Verlet list with skin and its cell list.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct VerletList {
    rc: f64,
    skin: f64,
    /// Cell list of edge ≥ r_c + skin; it orders the particles.
    pub cells: CellList,
    slabs: Vec<Slab>,
    /// Next slab of each slab (wrapping on a periodic x), None for the last of a wall-bounded x.
    next: Vec<Option<usize>>,
    /// The slab whose next slab each slab is (the inverse of `next`).
    prev: Vec<Option<usize>>,
    /// Positions at the last build.
    x0: [Vec<f64>; 3],
    built_for: Option<usize>,
    dirty: bool,
    builds: u64,
    half_len: [f64; 3],
    len: [f64; 3],
    /// Per-particle noise key of a force evaluation ...
    keys: Vec<u64>,
    /// ... keyed on this per-evaluation key (None: to be computed).
    keys_for: Option<u64>,
    /// The slab buffers hold forces not yet summed into `p.f*` (between the pair pass and
    /// `finish`).
    pending: bool,
    /// Version of the candidate filters (bit-identical results either way).
    #[serde(skip, default = "Kernel::detect")]
    kernel: Kernel,
    /// The box the cells cover.
    bx: SimBox,
    /// Particles moved to a new place since the build, in the order they moved.
    #[serde(default)]
    jumped: Vec<u32>,
    /// One bit per particle: in `jumped` (rebuilt from it when its length is off).
    #[serde(skip)]
    jumped_bits: Vec<u64>,
    /// Forces of the jumped particles' extra pairs (scratch of the pair pass).
    #[serde(skip)]
    jumped_f: Vec<(u32, [f64; 3])>,
    /// Sum of r_ij · F_ij over those pairs at the last evaluation.
    #[serde(default)]
    jumped_virial: f64,
}

/// What [`VerletList::finish`] does besides summing the slab buffers.
#[derive(Clone, Copy, Default)]
pub struct Finish<'a> {
    /// Force on a particle at a position, added to its pair force (walls, body force).
    pub external: Option<&'a (dyn Fn([f64; 3]) -> [f64; 3] + Sync)>,
    /// Bounds (lo, hi) per axis strictly inside which `external` is zero: it is not called for
    /// a particle there.
    pub external_zero_inside: Option<[[f64; 2]; 3]>,
    /// Apply v ← v + dt/2 f with this dt (the Groot–Warren second half kick).
    pub kick_dt: Option<f64>,
    /// Key the per-particle pair noise of the next evaluation with this per-evaluation key
    /// ([`pair_step_key`]), in the same sweep.
    pub next_step_key: Option<u64>,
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
        let next = (0..nsl)
            .map(|s| {
                if s + 1 < nsl {
                    Some(s + 1)
                } else if bx.periodic[0] && nsl > 1 {
                    Some(0)
                } else {
                    None
                }
            })
            .collect::<Vec<_>>();
        let mut prev = vec![None; nsl];
        for (s, t) in next.iter().enumerate() {
            if let Some(t) = *t {
                prev[t] = Some(s);
            }
        }
        Self {
            rc,
            skin,
            cells,
            slabs: vec![Slab::default(); nsl],
            next,
            prev,
            x0: [Vec::new(), Vec::new(), Vec::new()],
            built_for: None,
            dirty: true,
            builds: 0,
            half_len,
            len: bx.len,
            keys: Vec::new(),
            keys_for: None,
            pending: false,
            kernel: Kernel::detect(),
            bx: *bx,
            jumped: Vec::new(),
            jumped_bits: Vec::new(),
            jumped_f: Vec::new(),
            jumped_virial: 0.0,
        }
    }

    /// The version of the candidate filters in use ([`Kernel::detect`] at construction).
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Use the scalar filters (`false`) or the fastest this CPU runs (`true`); forces and
    /// trajectories are bit-identical either way.
    pub fn set_vector_kernel(&mut self, on: bool) {
        self.kernel = if on {
            Kernel::best_available()
        } else {
            Kernel::Scalar
        };
    }

    /// Use this version of the filters (the scalar one if this CPU does not run it); forces and
    /// trajectories are bit-identical whichever.
    pub fn set_kernel(&mut self, k: Kernel) {
        self.kernel = if k.is_available() { k } else { Kernel::Scalar };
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
        self.slabs.iter().map(|s| s.virial).sum::<f64>() + self.jumped_virial
    }

    /// Particle `i` was moved to `pos` (an insertion): instead of a rebuild, its pairs that the
    /// list does not hold are found from the cells until the next build; its displacement is
    /// measured from `pos`. Past [`MAX_JUMPED`] such particles the list is rebuilt.
    pub fn relocated(&mut self, i: usize, pos: [f64; 3]) {
        let n = self.x0[0].len();
        if self.dirty || self.built_for != Some(n) || i >= n {
            self.dirty = true;
            return;
        }
        self.sync_jumped_bits(n);
        if !self.is_jumped(i) {
            if self.jumped.len() >= MAX_JUMPED {
                self.dirty = true;
                return;
            }
            self.jumped.push(i as u32);
            self.jumped_bits[i / 64] |= 1 << (i % 64);
        }
        for (a, &x) in pos.iter().enumerate() {
            self.x0[a][i] = x;
        }
    }

    /// Particles moved since the last build (see [`VerletList::relocated`]).
    pub fn jumped(&self) -> usize {
        self.jumped.len()
    }

    fn sync_jumped_bits(&mut self, n: usize) {
        let words = n.div_ceil(64);
        if self.jumped_bits.len() != words {
            self.jumped_bits.clear();
            self.jumped_bits.resize(words, 0);
            for &j in &self.jumped {
                self.jumped_bits[j as usize / 64] |= 1 << (j % 64);
            }
        }
    }

    #[inline]
    fn is_jumped(&self, i: usize) -> bool {
        self.jumped_bits
            .get(i / 64)
            .is_some_and(|w| w & (1 << (i % 64)) != 0)
    }

    /// The list row of particle `q` (its neighbours stored with it).
    fn row(&self, q: usize) -> &[u32] {
        let s = self.slabs.partition_point(|sl| sl.hi <= q);
        match self.slabs.get(s) {
            Some(sl) if sl.lo <= q => {
                let k = q - sl.lo;
                &sl.js[sl.off[k] as usize..sl.off[k + 1] as usize]
            }
            _ => &[],
        }
    }

    /// Whether the list holds the pair (i, j).
    fn listed(&self, i: usize, j: usize) -> bool {
        self.row(i).contains(&(j as u32)) || self.row(j).contains(&(i as u32))
    }

    /// Visit once every pair closer than `cut` (≤ r_c + skin/2) with a jumped particle that
    /// the list does not hold, as (i, j, r_i − r_j minimum image, r²), in a fixed order: the
    /// jumped particles in the order they moved; for each, its partners that did not jump
    /// (cells of the last build around its position, in cell order), then the jumped ones
    /// after it.
    fn jumped_pairs(
        &self,
        p: &Particles,
        cut2: f64,
        mut f: impl FnMut(usize, usize, [f64; 3], f64),
    ) {
        let bits_ok = self.jumped_bits.len() == p.len().div_ceil(64);
        let jumped = |j: usize| {
            if bits_ok {
                self.is_jumped(j)
            } else {
                self.jumped.contains(&(j as u32))
            }
        };
        let mut cells = [0usize; 27];
        for (a, &i) in self.jumped.iter().enumerate() {
            let i = i as usize;
            let ri = [p.x[i], p.y[i], p.z[i]];
            let pair = |j: usize, f: &mut dyn FnMut(usize, usize, [f64; 3], f64)| {
                let dr = self.min_image([ri[0] - p.x[j], ri[1] - p.y[j], ri[2] - p.z[j]]);
                let r2 = dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2];
                if r2 < cut2 && !self.listed(i, j) {
                    f(i, j, dr, r2);
                }
            };
            let c = self.cells.coords_of(&self.bx, ri);
            let mut nc = 0;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some((cell, _)) = self.cells.offset_cell(&self.bx, c, [dx, dy, dz]) {
                            cells[nc] = cell;
                            nc += 1;
                        }
                    }
                }
            }
            let cells = &mut cells[..nc];
            cells.sort_unstable();
            let mut last = usize::MAX;
            for &cell in cells.iter() {
                if cell == last {
                    continue; // a small periodic axis: the same cell from both sides
                }
                last = cell;
                for j in self.cells.cell_start[cell]..self.cells.cell_start[cell + 1] {
                    if j != i && !jumped(j) {
                        pair(j, &mut f);
                    }
                }
            }
            for &j in &self.jumped[a + 1..] {
                pair(j as usize, &mut f);
            }
        }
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
            .map(|s| {
                4 * (s.off.capacity() + s.js.capacity())
                    + 8 * s.buf.iter().map(Vec::capacity).sum::<usize>()
            })
            .sum();
        lists
            + 8 * (self.x0.iter().map(|v| v.capacity()).sum::<usize>() + self.keys.capacity())
            + 4 * self.jumped.capacity()
            + 8 * self.jumped_bits.capacity()
            + 32 * self.jumped_f.capacity()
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
        self.update_moved(bx, p, extra, None)
    }

    /// As [`VerletList::update`], with the largest squared displacement since the last build
    /// already known (the drift measures it, see `VerletList::reference_positions`).
    pub fn update_moved(
        &mut self,
        bx: &SimBox,
        p: &mut Particles,
        extra: &mut [&mut Vec<f64>],
        moved2: Option<f64>,
    ) -> bool {
        let n = p.len();
        let stale = self.dirty
            || self.built_for != Some(n)
            || moved2.unwrap_or_else(|| self.max_disp2(p)) > 0.25 * self.skin * self.skin;
        if !stale {
            return false;
        }
        self.build(bx, p, extra);
        true
    }

    /// Positions at the last build and the minimum-image half lengths and lengths, when the
    /// list is current for `n` particles (for a drift that measures the displacement).
    pub(crate) fn reference_positions(&self, n: usize) -> Option<RefPositions<'_>> {
        self.is_current(n).then_some(RefPositions {
            x0: &self.x0,
            half_len: self.half_len,
            len: self.len,
        })
    }

    fn build(&mut self, bx: &SimBox, p: &mut Particles, extra: &mut [&mut Vec<f64>]) {
        self.cells.rebuild(bx, p, extra);
        let n = p.len();
        let inputs = BuildInputs {
            bx,
            cells: &self.cells,
            next: &self.next,
            stencil: half_stencil(),
            x: &p.x[..n],
            y: &p.y[..n],
            z: &p.z[..n],
            cut2: (self.rc + self.skin) * (self.rc + self.skin),
        };
        let kernel = self.kernel;
        self.slabs
            .par_iter_mut()
            .enumerate()
            .for_each(|(s, sl)| build_slab(kernel, &inputs, s, sl));
        for a in 0..3 {
            self.x0[a].clear();
            self.x0[a].extend_from_slice(p.coord(a));
        }
        self.built_for = Some(n);
        self.dirty = false;
        self.jumped.clear();
        self.jumped_bits.clear();
        self.jumped_bits.resize(n.div_ceil(64), 0);
        self.jumped_f.reserve(64);
        self.keys_for = None;
        self.pending = false;
        self.builds += 1;
    }

    /// Visit every pair within `cut` (≤ r_c) once, as (i, j, r_i − r_j minimum image, r²),
    /// serially in list order, then the jumped particles' pairs outside the list. The list must be current (as after a force evaluation).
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
        self.jumped_pairs(p, cut2, f);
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
        self.pair_pass(pf, p, vel, seed, step, dt);
        self.finish(p, Finish::default());
    }

    /// The parallel pair pass: each slab writes the forces of its pairs into its own buffer;
    /// [`VerletList::finish`] must follow to sum them into `p.f*`.
    pub fn pair_pass<F: PairForce>(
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
        if self.keys_for != Some(step_key) || self.keys.len() != n {
            self.keys.resize(n, 0);
            let tag = &p.tag;
            // about four tasks per thread (see the cell sort)
            let c = n
                .div_ceil(4 * rayon::current_num_threads().max(1))
                .max(MIN_TASK);
            self.keys
                .par_chunks_mut(c)
                .zip(tag.par_chunks(c))
                .for_each(|(k, t)| {
                    for (k, &t) in k.iter_mut().zip(t) {
                        *k = tag_key(step_key, t);
                    }
                });
            self.keys_for = Some(step_key);
        }
        let [vx, vy, vz] = vel;
        let inputs = PassInputs {
            pf,
            frame: Frame {
                x: &p.x[..n],
                y: &p.y[..n],
                z: &p.z[..n],
                h: self.half_len,
                l: self.len,
            },
            partners: Partners {
                v: [&vx[..n], &vy[..n], &vz[..n]],
                tag: &p.tag[..n],
                keys: &self.keys[..n],
            },
            rc2,
            sqrt_dt: dt.sqrt(),
        };
        // The unchecked indexing of the pass relies on two invariants of `build` for `n`
        // particles, checked here once per evaluation instead of at every access: every
        // neighbour index j < n (the list holds sorted particle indices), and a slab's buffers
        // hold its own particles then the next slab's, so the slot of j is below their length.
        // Every array indexed by j has been cut to length n above (a shorter one panics there).
        assert_eq!(self.built_for, Some(n), "pair pass on a stale Verlet list");
        let kernel = self.kernel;
        self.slabs.par_iter_mut().for_each(|sl| {
            // SAFETY: the invariants above
            unsafe { slab_pairs(kernel, &inputs, sl) }
        });
        self.jumped_forces(pf, p, vel, seed, step, dt);
        self.pending = true;
    }

    /// The pairs of the jumped particles that the list does not hold, evaluated one by one
    /// (the scalar [`PairForce::pair`], whose results the kernels reproduce bit for bit) and
    /// added to the owning slabs' buffers, in the fixed order of [`VerletList::jumped_pairs`].
    fn jumped_forces<F: PairForce>(
        &mut self,
        pf: &F,
        p: &Particles,
        vel: [&[f64]; 3],
        seed: u64,
        step: u64,
        dt: f64,
    ) {
        self.jumped_virial = 0.0;
        if self.jumped.is_empty() {
            return;
        }
        let rc2 = pf.cutoff() * pf.cutoff();
        let sqrt_dt = dt.sqrt();
        let mut add = std::mem::take(&mut self.jumped_f);
        add.clear();
        let mut virial = 0.0;
        self.jumped_pairs(p, rc2, |i, j, dr, r2| {
            if r2 == 0.0 {
                return;
            }
            let dv = [
                vel[0][i] - vel[0][j],
                vel[1][i] - vel[1][j],
                vel[2][i] - vel[2][j],
            ];
            let noise = PairNoise::new(seed, step, p.tag[i], p.tag[j]);
            let o = pf.pair(r2, dr, dv, noise, sqrt_dt);
            let fi = [o.f_over_r * dr[0], o.f_over_r * dr[1], o.f_over_r * dr[2]];
            add.push((i as u32, fi));
            add.push((j as u32, [-fi[0], -fi[1], -fi[2]]));
            virial += o.virial;
        });
        for &(q, fq) in &add {
            let q = q as usize;
            let s = self.slabs.partition_point(|sl| sl.hi <= q);
            if let Some(sl) = self.slabs.get_mut(s) {
                let k = q - sl.lo;
                for (b, f) in sl.buf.iter_mut().zip(fq) {
                    b[k] += f;
                }
            }
        }
        self.jumped_virial = virial;
        self.jumped_f = add;
    }

    /// Complete a force evaluation in one parallel sweep over the particles: sum each
    /// particle's pair force from its slab's buffer and the previous slab's into `p.f*`, then
    /// per particle the external force, the half kick v ← v + dt/2 f and the next evaluation's
    /// noise keys, as `what` asks.
    pub fn finish(&mut self, p: &mut Particles, what: Finish) {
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
            tag,
            ..
        } = p;
        let (x, y, z, tag) = (&x[..], &y[..], &z[..], &tag[..]);
        let pending = std::mem::take(&mut self.pending);
        let (slabs, prev) = (&self.slabs, &self.prev);
        let f = split_ranges([&mut fx[..], &mut fy[..], &mut fz[..]], slabs);
        let v = split_ranges([&mut vx[..], &mut vy[..], &mut vz[..]], slabs);
        let k = split_keys(&mut self.keys, slabs, what.next_step_key.is_some());
        f.into_par_iter()
            .zip(v.into_par_iter())
            .zip(k.into_par_iter())
            .enumerate()
            .for_each(|(s, (([fx, fy, fz], [vx, vy, vz]), keys))| {
                let lo = slabs[s].lo;
                if pending {
                    let [bx, by, bz] = &slabs[s].buf;
                    for (f, b) in [(&mut *fx, bx), (&mut *fy, by), (&mut *fz, bz)] {
                        f.copy_from_slice(&b[..f.len()]);
                    }
                    if let Some(q) = prev[s] {
                        let own = slabs[q].hi - slabs[q].lo;
                        let [hx, hy, hz] = &slabs[q].buf;
                        for (f, h) in [(&mut *fx, hx), (&mut *fy, hy), (&mut *fz, hz)] {
                            for (f, h) in f.iter_mut().zip(&h[own..]) {
                                *f += h;
                            }
                        }
                    }
                }
                if let Some(ext) = what.external {
                    let inside = |pos: [f64; 3]| match what.external_zero_inside {
                        Some(b) => (0..3).all(|a| pos[a] > b[a][0] && pos[a] < b[a][1]),
                        None => false,
                    };
                    for k in 0..fx.len() {
                        let i = lo + k;
                        let pos = [x[i], y[i], z[i]];
                        if inside(pos) {
                            // the force there is +0 and the sum is never −0: adding it is no-op
                            continue;
                        }
                        let e = ext(pos);
                        fx[k] += e[0];
                        fy[k] += e[1];
                        fz[k] += e[2];
                    }
                }
                if let Some(dt) = what.kick_dt {
                    for (v, f) in [(vx, &*fx), (vy, &*fy), (vz, &*fz)] {
                        for (v, f) in v.iter_mut().zip(f.iter()) {
                            *v += 0.5 * dt * f;
                        }
                    }
                }
                if let (Some(sk), Some(keys)) = (what.next_step_key, keys) {
                    for (k, key) in keys.iter_mut().enumerate() {
                        *key = tag_key(sk, tag[lo + k]);
                    }
                }
            });
        if let Some(sk) = what.next_step_key {
            self.keys_for = Some(sk);
        }
    }
}

/// Half stencil: the own cell (0, 0, 0) first, then (0, 0, 1), (0, 1, *), (1, *, *), z the
/// fastest: in this order cells adjacent in z follow each other, so that the build can scan
/// runs of them as one range of particles.
fn half_stencil() -> Vec<[i64; 3]> {
    let mut s = vec![[0, 0, 0], [0, 0, 1]];
    for dz in -1..=1 {
        s.push([0, 1, dz]);
    }
    for dy in -1..=1 {
        for dz in -1..=1 {
            s.push([1, dy, dz]);
        }
    }
    s
}

/// Split three per-particle arrays into the slabs' (contiguous, consecutive) ranges.
fn split_ranges<'a>(a: [&'a mut [f64]; 3], slabs: &[Slab]) -> Vec<[&'a mut [f64]; 3]> {
    let [mut rx, mut ry, mut rz] = a;
    let mut out = Vec::with_capacity(slabs.len());
    for sl in slabs {
        let m = sl.hi - sl.lo;
        let (wx, tx) = rx.split_at_mut(m);
        let (wy, ty) = ry.split_at_mut(m);
        let (wz, tz) = rz.split_at_mut(m);
        (rx, ry, rz) = (tx, ty, tz);
        out.push([wx, wy, wz]);
    }
    out
}

/// The slabs' ranges of the noise keys (sized to the particle count), or Nones.
fn split_keys<'a>(
    keys: &'a mut Vec<u64>,
    slabs: &[Slab],
    want: bool,
) -> Vec<Option<&'a mut [u64]>> {
    if !want {
        return slabs.iter().map(|_| None).collect();
    }
    let n = slabs.last().map_or(0, |s| s.hi);
    keys.resize(n, 0);
    let mut rest = &mut keys[..];
    let mut out = Vec::with_capacity(slabs.len());
    for sl in slabs {
        let (w, t) = rest.split_at_mut(sl.hi - sl.lo);
        rest = t;
        out.push(Some(w));
    }
    out
}

/// Reference positions of a current list, for measuring displacements during a drift.
pub(crate) struct RefPositions<'a> {
    pub x0: &'a [Vec<f64>; 3],
    pub half_len: [f64; 3],
    pub len: [f64; 3],
}
