//! Explicit advection term `N(u) = ∇·(u ⊗ u)` on the MAC grid.
//!
//! Divergence (conservative) form with arithmetic averages of the staggered velocities, second
//! order on a uniform grid; with ∇·u = 0 it equals `(u·∇)u`. Units: length/time². Results are
//! written on the unknown index grids of [`crate::helmholtz`] (`nx × ny`, face `i` of row `j`
//! for u; face `j` of column `i` for v).

use crate::grid::{Array2, Grid};
use crate::par::for_rows;

/// `N_u` at every u face `(i, j)`, `i < nx` (faces that are not unknowns get 0).
pub fn advect_u(grid: &Grid, u: &Array2, v: &Array2, out: &mut [f64]) {
    let (nx, hx, hy) = (grid.nx, grid.hx, grid.hy);
    for_rows(out, nx, |j, row| {
        let j = j as isize;
        for (i, o) in row.iter_mut().enumerate() {
            if !grid.u_unknown(i, j as usize) {
                *o = 0.0;
                continue;
            }
            let i = i as isize;
            let ue = 0.5 * (u.at(i, j) + u.at(i + 1, j));
            let uw = 0.5 * (u.at(i - 1, j) + u.at(i, j));
            let un = 0.5 * (u.at(i, j) + u.at(i, j + 1));
            let us = 0.5 * (u.at(i, j - 1) + u.at(i, j));
            let vn = 0.5 * (v.at(i - 1, j + 1) + v.at(i, j + 1));
            let vs = 0.5 * (v.at(i - 1, j) + v.at(i, j));
            *o = (ue * ue - uw * uw) / hx + (un * vn - us * vs) / hy;
        }
    });
}

/// `N_v` at every v face `(i, j)`, `j < ny` (faces that are not unknowns get 0).
pub fn advect_v(grid: &Grid, u: &Array2, v: &Array2, out: &mut [f64]) {
    let (nx, hx, hy) = (grid.nx, grid.hx, grid.hy);
    for_rows(out, nx, |j, row| {
        for (i, o) in row.iter_mut().enumerate() {
            if !grid.v_unknown(i, j) {
                *o = 0.0;
                continue;
            }
            let (i, j) = (i as isize, j as isize);
            let vn = 0.5 * (v.at(i, j) + v.at(i, j + 1));
            let vs = 0.5 * (v.at(i, j - 1) + v.at(i, j));
            let ve = 0.5 * (v.at(i, j) + v.at(i + 1, j));
            let vw = 0.5 * (v.at(i - 1, j) + v.at(i, j));
            let ue = 0.5 * (u.at(i + 1, j - 1) + u.at(i + 1, j));
            let uw = 0.5 * (u.at(i, j - 1) + u.at(i, j));
            *o = (ue * ve - uw * vw) / hx + (vn * vn - vs * vs) / hy;
        }
    });
}
