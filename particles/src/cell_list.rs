//! Cell list with cells no smaller than a given edge. Particles are sorted by cell at every
//! rebuild (stable counting sort, x the slowest index), so each cell is a contiguous index range
//! and the Verlet list built from it visits neighbours in an order fixed by the state alone
//! (not by threads).

use crate::simbox::SimBox;
use crate::storage::Particles;
use rayon::prelude::*;

/// Smallest number of particles per parallel task of the cell sort.
const MIN_TASK: usize = 256;

/// Cell list over a [`SimBox`]; owns its scratch buffers so rebuilding does not allocate once
/// it has seen the largest particle count.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct CellList {
    pub nc: [usize; 3],
    pub cell_len: [f64; 3],
    /// `cell_start[c]..cell_start[c + 1]` are the (sorted) particles in cell c.
    pub cell_start: Vec<usize>,
    /// Cell index of each particle during the sort (unsorted order; scratch).
    #[serde(skip)]
    cell_of: Vec<u32>,
    #[serde(skip)]
    perm: Vec<usize>,
    #[serde(skip)]
    scratch_f: Vec<f64>,
    #[serde(skip)]
    scratch_u: Vec<u64>,
    counts: Vec<usize>,
}

impl CellList {
    /// Cells of edge >= `rc` (at least one per axis).
    pub fn new(bx: &SimBox, rc: f64) -> Self {
        let mut nc = [1usize; 3];
        let mut cell_len = [0.0; 3];
        for a in 0..3 {
            nc[a] = ((bx.len[a] / rc).floor() as usize).max(1);
            cell_len[a] = bx.len[a] / nc[a] as f64;
        }
        let ncell = nc[0] * nc[1] * nc[2];
        Self {
            nc,
            cell_len,
            cell_start: vec![0; ncell + 1],
            cell_of: Vec::new(),
            perm: Vec::new(),
            scratch_f: Vec::new(),
            scratch_u: Vec::new(),
            counts: vec![0; ncell],
        }
    }

    pub fn num_cells(&self) -> usize {
        self.nc[0] * self.nc[1] * self.nc[2]
    }

    #[inline]
    fn cell_coord(&self, bx: &SimBox, axis: usize, x: f64) -> usize {
        crate::simbox::bin_index((x - bx.lo[axis]) / self.cell_len[axis], self.nc[axis])
    }

    /// Cell coordinates of a position (clamped to the box's cells).
    #[inline]
    pub fn coords_of(&self, bx: &SimBox, pos: [f64; 3]) -> [usize; 3] {
        [
            self.cell_coord(bx, 0, pos[0]),
            self.cell_coord(bx, 1, pos[1]),
            self.cell_coord(bx, 2, pos[2]),
        ]
    }

    #[inline]
    pub fn cell_index(&self, c: [usize; 3]) -> usize {
        (c[0] * self.nc[1] + c[1]) * self.nc[2] + c[2]
    }

    /// The cell at offset `d` from cell coordinates `c` with the image shift to add to its
    /// particles' coordinates, or None past a non-periodic edge.
    #[inline]
    pub fn offset_cell(
        &self,
        bx: &SimBox,
        c: [usize; 3],
        d: [i64; 3],
    ) -> Option<(usize, [f64; 3])> {
        let (nx, sx) = self.shifted(bx, 0, c[0], d[0])?;
        let (ny, sy) = self.shifted(bx, 1, c[1], d[1])?;
        let (nz, sz) = self.shifted(bx, 2, c[2], d[2])?;
        Some((self.cell_index([nx, ny, nz]), [sx, sy, sz]))
    }

    /// Heap bytes held (cell ranges and sort buffers).
    pub fn heap_bytes(&self) -> usize {
        8 * (self.cell_start.capacity()
            + self.perm.capacity()
            + self.scratch_f.capacity()
            + self.scratch_u.capacity()
            + self.counts.capacity())
            + 4 * self.cell_of.capacity()
    }

    #[inline]
    fn shifted(&self, bx: &SimBox, axis: usize, c: usize, d: i64) -> Option<(usize, f64)> {
        let n = self.nc[axis] as i64;
        let t = c as i64 + d;
        if bx.periodic[axis] {
            if t < 0 {
                Some(((t + n) as usize, -bx.len[axis]))
            } else if t >= n {
                Some(((t - n) as usize, bx.len[axis]))
            } else {
                Some((t as usize, 0.0))
            }
        } else if t < 0 || t >= n {
            None
        } else {
            Some((t as usize, 0.0))
        }
    }

    /// Sort particles by cell (stable) and fill the cell ranges. `extra` arrays (e.g. integrator
    /// state) are permuted along with the particle arrays. The cell of each particle and the
    /// gathers run in parallel (in the caller's thread pool); the counting sort itself is serial.
    pub fn rebuild(&mut self, bx: &SimBox, p: &mut Particles, extra: &mut [&mut Vec<f64>]) {
        let n = p.len();
        // about four tasks per thread, so that a small box's sort is parallel too (one task
        // would run serially while the other workers go to sleep)
        let threads = rayon::current_num_threads().max(1);
        let c_len = n.div_ceil(4 * threads).max(MIN_TASK);
        let ncell = self.num_cells();
        self.cell_of.resize(n, 0);
        self.perm.resize(n, 0);
        self.counts.iter_mut().for_each(|c| *c = 0);
        {
            let mut cell_of = std::mem::take(&mut self.cell_of);
            let this = &*self;
            let (x, y, z) = (&p.x[..], &p.y[..], &p.z[..]);
            cell_of
                .par_chunks_mut(c_len)
                .enumerate()
                .for_each(|(k, out)| {
                    for (q, c) in out.iter_mut().enumerate() {
                        let i = k * c_len + q;
                        let cc = [
                            this.cell_coord(bx, 0, x[i]),
                            this.cell_coord(bx, 1, y[i]),
                            this.cell_coord(bx, 2, z[i]),
                        ];
                        *c = this.cell_index(cc) as u32;
                    }
                });
            self.cell_of = cell_of;
        }
        for &c in &self.cell_of {
            self.counts[c as usize] += 1;
        }
        let mut acc = 0;
        for c in 0..ncell {
            self.cell_start[c] = acc;
            acc += self.counts[c];
        }
        self.cell_start[ncell] = acc;
        // stable placement
        for c in 0..ncell {
            self.counts[c] = self.cell_start[c];
        }
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            self.perm[self.counts[c]] = i;
            self.counts[c] += 1;
        }
        // permute arrays: gather into the scratch buffer, which then becomes the array
        let perm = &self.perm;
        let sf = &mut self.scratch_f;
        let mut permute = |a: &mut Vec<f64>| {
            if a.len() != n {
                return;
            }
            sf.resize(n, 0.0);
            let src = &a[..];
            sf.par_chunks_mut(c_len).enumerate().for_each(|(k, out)| {
                for (q, o) in out.iter_mut().enumerate() {
                    *o = src[perm[k * c_len + q]];
                }
            });
            std::mem::swap(a, sf);
        };
        permute(&mut p.x);
        permute(&mut p.y);
        permute(&mut p.z);
        permute(&mut p.vx);
        permute(&mut p.vy);
        permute(&mut p.vz);
        permute(&mut p.fx);
        permute(&mut p.fy);
        permute(&mut p.fz);
        for e in extra.iter_mut() {
            permute(e);
        }
        self.scratch_u.resize(n, 0);
        let tag = &p.tag[..];
        self.scratch_u
            .par_chunks_mut(c_len)
            .enumerate()
            .for_each(|(k, out)| {
                for (q, o) in out.iter_mut().enumerate() {
                    *o = tag[perm[k * c_len + q]];
                }
            });
        std::mem::swap(&mut p.tag, &mut self.scratch_u);
    }
}
