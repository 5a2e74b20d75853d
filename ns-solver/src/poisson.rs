//! The pressure projection: `−∇·∇φ = −c ∇·ũ` on the cells, then `u = ũ − ∇φ / c`.
//!
//! φ is the pressure increment (kinematic, length²/time²), c = 3/(2 dt) or 1/dt (1/time). The
//! operator `−D G` is the exact product of the MAC divergence and gradient over active cells,
//! with no flux through non-periodic sides or mask edges (the normal velocity there is
//! Dirichlet data), so the projected field is discretely divergence-free to the solver
//! tolerance. The operator is singular (constants); the right-hand side has zero sum once the
//! boundary data carry no net flux (see [`crate::boundary::Boundary::correct_flux`]).

use crate::grid::{Array2, Grid};
use crate::multigrid::Stencil;
use crate::par::{for_rows, max_rows};

/// The pressure stencil `−D G` over the active cells.
pub fn stencil(grid: &Grid) -> Stencil {
    let mut st = Stencil::neumann_laplacian(grid.nx, grid.ny, [grid.hx, grid.hy], grid.periodic);
    st.active.copy_from_slice(&grid.active);
    st.wx.fill(1.0 / (grid.hx * grid.hx));
    st.wy.fill(1.0 / (grid.hy * grid.hy));
    st.mass.fill(0.0);
    st.sanitize();
    st
}

/// Divergence `(∂u/∂x + ∂v/∂y)` at the cells (1/time), 0 on inactive cells.
pub fn divergence(grid: &Grid, u: &Array2, v: &Array2, out: &mut [f64]) {
    let (nx, hx, hy) = (grid.nx, grid.hx, grid.hy);
    for_rows(out, nx, |j, row| {
        for (i, o) in row.iter_mut().enumerate() {
            if !grid.active[j * nx + i] {
                *o = 0.0;
                continue;
            }
            let (ii, jj) = (i as isize, j as isize);
            *o = (u.at(ii + 1, jj) - u.at(ii, jj)) / hx + (v.at(ii, jj + 1) - v.at(ii, jj)) / hy;
        }
    });
}

/// Max |∇·u| over the active cells.
pub fn max_divergence(grid: &Grid, u: &Array2, v: &Array2) -> f64 {
    let (nx, hx, hy) = (grid.nx, grid.hx, grid.hy);
    max_rows(grid.ny, grid.cells(), |j| {
        let jj = j as isize;
        (0..nx)
            .filter(|&i| grid.active[j * nx + i])
            .map(|i| {
                let ii = i as isize;
                ((u.at(ii + 1, jj) - u.at(ii, jj)) / hx + (v.at(ii, jj + 1) - v.at(ii, jj)) / hy)
                    .abs()
            })
            .fold(0.0, f64::max)
    })
}

/// Pressure-gradient component at u face `(i, j)`: `(p_i − p_{i−1}) / hx` (periodic wrap).
#[inline]
pub fn grad_x(grid: &Grid, p: &[f64], i: usize, j: usize) -> f64 {
    let nx = grid.nx;
    let iw = if i == 0 { nx - 1 } else { i - 1 };
    (p[j * nx + i] - p[j * nx + iw]) / grid.hx
}

/// Pressure-gradient component at v face `(i, j)`: `(p_j − p_{j−1}) / hy` (periodic wrap).
#[inline]
pub fn grad_y(grid: &Grid, p: &[f64], i: usize, j: usize) -> f64 {
    let (nx, ny) = (grid.nx, grid.ny);
    let js = if j == 0 { ny - 1 } else { j - 1 };
    (p[j * nx + i] - p[js * nx + i]) / grid.hy
}

/// `a −= s ∇_x φ` at the u unknowns and `b −= s ∇_y φ` at the v unknowns.
pub fn subtract_gradient(grid: &Grid, phi: &[f64], s: f64, u: &mut Array2, v: &mut Array2) {
    let (nx, ny) = (grid.nx, grid.ny);
    let (uw, uox, uoy) = (u.w, u.ox, u.oy);
    for_rows(&mut u.d, uw, |jr, row| {
        let j = jr as isize - uoy as isize;
        if j < 0 || j >= ny as isize {
            return;
        }
        for i in 0..nx {
            if grid.u_unknown(i, j as usize) {
                row[i + uox] -= s * grad_x(grid, phi, i, j as usize);
            }
        }
    });
    let (vw, vox, voy) = (v.w, v.ox, v.oy);
    for_rows(&mut v.d, vw, |jr, row| {
        let j = jr as isize - voy as isize;
        if j < 0 || j >= ny as isize {
            return;
        }
        for i in 0..nx {
            if grid.v_unknown(i, j as usize) {
                row[i + vox] -= s * grad_y(grid, phi, i, j as usize);
            }
        }
    });
}
