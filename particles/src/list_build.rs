//! The Verlet-list build of one x-slab (see [`crate::verlet`]): for each particle i of the
//! slab's cells, the particles j of its half stencil with |r_i − r_j| < r_c + skin (j > i in
//! its own cell), in stencil order. Cells adjacent in memory with the same periodic shift are
//! scanned as one range ([`crate::simd::scan_range`], two to eight candidates at a time in the
//! vector versions), which gives the same list as cell by cell.

use crate::cell_list::CellList;
use crate::simbox::SimBox;
use crate::simd::{with_filters, Filters, Kernel, BATCH, CHUNK};
use crate::slab::Slab;

/// What the build of a slab reads: positions cut to the particle count n.
pub(crate) struct BuildInputs<'a> {
    pub bx: &'a SimBox,
    pub cells: &'a CellList,
    /// Next slab of each slab (see `VerletList`).
    pub next: &'a [Option<usize>],
    /// Half stencil, the own cell first.
    pub stencil: Vec<[i64; 3]>,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
    /// (r_c + skin)².
    pub cut2: f64,
}

/// Build the list of slab `s` into `sl` with filter version `kernel` (the scalar one if this
/// CPU does not run it).
pub(crate) fn build_slab(kernel: Kernel, c: &BuildInputs, s: usize, sl: &mut Slab) {
    with_filters!(kernel, |k| build_slab_body(k, c, s, sl))
}

#[inline(always)]
fn build_slab_body<K: Filters>(kernel: K, c: &BuildInputs, s: usize, sl: &mut Slab) {
    let cells = c.cells;
    let nc = cells.nc;
    let per_slab = nc[1] * nc[2];
    let n = c.x.len();
    assert!(c.y.len() == n && c.z.len() == n && cells.cell_start[cells.num_cells()] <= n);
    sl.lo = cells.cell_start[s * per_slab];
    sl.hi = cells.cell_start[(s + 1) * per_slab];
    let (nlo, nhi) = match c.next[s] {
        Some(t) => (
            cells.cell_start[t * per_slab],
            cells.cell_start[(t + 1) * per_slab],
        ),
        None => (usize::MAX, usize::MAX),
    };
    sl.next_lo = nlo;
    for b in sl.buf.iter_mut() {
        b.clear();
        b.resize(sl.hi - sl.lo + nhi.wrapping_sub(nlo), 0.0);
    }
    sl.off.clear();
    sl.js.clear();
    sl.off.push(0);
    // particle ranges of the stencil's cells, runs of adjacent cells with one shift merged
    let mut ranges = [(0usize, 0usize, [0.0f64; 3]); 14];
    let mut buf = [0u32; BATCH];
    let pos = [c.x, c.y, c.z];
    for cy in 0..nc[1] {
        for cz in 0..nc[2] {
            let cell = cells.cell_index([s, cy, cz]);
            let mut nr = 0;
            for d in &c.stencil {
                let Some((nb, sh)) = cells.offset_cell(c.bx, [s, cy, cz], *d) else {
                    continue;
                };
                let (lo, hi) = (cells.cell_start[nb], cells.cell_start[nb + 1]);
                if nr > 0 && ranges[nr - 1].1 == lo && ranges[nr - 1].2 == sh {
                    ranges[nr - 1].1 = hi;
                } else {
                    ranges[nr] = (lo, hi, sh);
                    nr += 1;
                }
            }
            let (clo, chi) = (cells.cell_start[cell], cells.cell_start[cell + 1]);
            debug_assert!(nr > 0 && ranges[0].0 == clo);
            for i in clo..chi {
                let (xi, yi, zi) = (c.x[i], c.y[i], c.z[i]);
                let mut m = 0;
                for (q, &(lo, hi, sh)) in ranges[..nr].iter().enumerate() {
                    // the own cell (first in the stencil) holds each pair once: j > i
                    let lo = if q == 0 { i + 1 } else { lo };
                    let si = [xi - sh[0], yi - sh[1], zi - sh[2]];
                    let mut j0 = lo;
                    while j0 < hi {
                        let j1 = hi.min(j0 + CHUNK - m);
                        // SAFETY: j1 ≤ hi ≤ n, the arrays' length (asserted above);
                        // m + (j1 − j0) ≤ CHUNK
                        m = unsafe { kernel.scan_range(j0..j1, si, pos, c.cut2, &mut buf, m) };
                        if m + 8 > CHUNK {
                            sl.js.extend_from_slice(&buf[..m]);
                            m = 0;
                        }
                        j0 = j1;
                    }
                }
                sl.js.extend_from_slice(&buf[..m]);
                sl.off.push(sl.js.len() as u32);
            }
        }
    }
}
