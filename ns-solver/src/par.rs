//! Row-parallel loops that give bit-identical results with any number of threads.
//!
//! Arrays are stored row-major (`index = j * nx + i`). Loops over rows run on rayon when the
//! array has at least [`PAR_MIN_CELLS`] entries; below that the thread hand-off costs more than
//! it saves. Reductions first form one partial sum per row and then add the rows in order, so
//! the result does not depend on scheduling.

use rayon::prelude::*;

/// Arrays with at least this many entries are processed row-parallel.
pub const PAR_MIN_CELLS: usize = 1 << 15;

/// Calls `f(j, row_j)` for every row of `out` (row length `w`), in parallel for large arrays.
pub fn for_rows<F>(out: &mut [f64], w: usize, f: F)
where
    F: Fn(usize, &mut [f64]) + Sync + Send,
{
    if w == 0 {
        return;
    }
    if out.len() >= PAR_MIN_CELLS {
        out.par_chunks_mut(w)
            .enumerate()
            .for_each(|(j, row)| f(j, row));
    } else {
        out.chunks_mut(w).enumerate().for_each(|(j, row)| f(j, row));
    }
}

/// Sum over rows `0..rows` of `f(j)`, deterministic (partial sums added in row order).
pub fn sum_rows<F>(rows: usize, cells: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync + Send,
{
    if cells >= PAR_MIN_CELLS {
        let parts: Vec<f64> = (0..rows).into_par_iter().map(&f).collect();
        parts.iter().sum()
    } else {
        (0..rows).map(f).sum()
    }
}

/// Maximum over rows `0..rows` of `f(j)` (deterministic; NaN propagates as NaN).
pub fn max_rows<F>(rows: usize, cells: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync + Send,
{
    let fold = |a: f64, b: f64| {
        if a.is_nan() || b.is_nan() {
            f64::NAN
        } else {
            a.max(b)
        }
    };
    if cells >= PAR_MIN_CELLS {
        let parts: Vec<f64> = (0..rows).into_par_iter().map(&f).collect();
        parts.iter().copied().fold(0.0, fold)
    } else {
        (0..rows).map(f).fold(0.0, fold)
    }
}
