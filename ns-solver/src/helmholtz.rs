//! The implicit viscous step: `(c − ν∇²) u = b` for each velocity component.
//!
//! `c = 3/(2 dt)` (BDF2) or `1/dt` (first step), units 1/time; ν the kinematic viscosity. The
//! unknowns of u are its interior faces on an `nx × ny` index grid (face `i` of row `j`; on a
//! non-periodic x the boundary face `i = 0` is an inactive slot and face `nx` is not stored), of
//! v likewise with the roles of x and y exchanged. A neighbour that is not an unknown is known
//! Dirichlet data: a boundary or mask face (link `ν/h²`) or a ghost beyond a wall
//! (`u_ghost = 2 u_wall − u`, link `2ν/h²`). The solve is written for the correction δ from the
//! current field, whose residual is computed with the ghost-filled arrays, so the boundary data
//! never enter the operator.

use crate::grid::{Array2, Grid};
use crate::multigrid::Stencil;
use crate::par::for_rows;

/// Which velocity component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// x-velocity on vertical faces.
    U,
    /// y-velocity on horizontal faces.
    V,
}

/// The homogeneous Helmholtz stencil (without the shift, which the multigrid adds) of one
/// velocity component.
pub fn stencil(grid: &Grid, nu: f64, comp: Component) -> Stencil {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut st = Stencil::empty(nx, ny, grid.periodic, [grid.hx, grid.hy]);
    let unknown = |i: isize, j: isize| -> bool {
        let wi = if grid.periodic[0] {
            i.rem_euclid(nx as isize)
        } else {
            i
        };
        let wj = if grid.periodic[1] {
            j.rem_euclid(ny as isize)
        } else {
            j
        };
        if wi < 0 || wj < 0 || wi >= nx as isize || wj >= ny as isize {
            return false;
        }
        match comp {
            Component::U => grid.u_unknown(wi as usize, wj as usize),
            Component::V => grid.v_unknown(wi as usize, wj as usize),
        }
    };
    let (ax, ay) = (nu / (grid.hx * grid.hx), nu / (grid.hy * grid.hy));
    for j in 0..ny {
        for i in 0..nx {
            let p = j * nx + i;
            let (ii, jj) = (i as isize, j as isize);
            st.active[p] = unknown(ii, jj);
            if !st.active[p] {
                continue;
            }
            st.wx[p] = ax;
            st.wy[p] = ay;
            // Neighbours along the component's own direction are faces (known values at one
            // spacing); across it they are face rows beyond a wall: ghosts (twice the link),
            // unless the neighbouring face exists with one active cell (a mask edge).
            for (di, dj) in [(-1isize, 0isize), (1, 0), (0, -1), (0, 1)] {
                if unknown(ii + di, jj + dj) {
                    continue;
                }
                let along = match comp {
                    Component::U => dj == 0,
                    Component::V => di == 0,
                };
                let cell_side_active = {
                    // The cells adjacent to the neighbouring face.
                    let (qi, qj) = (ii + di, jj + dj);
                    match comp {
                        Component::U => grid.cell_active(qi - 1, qj) || grid.cell_active(qi, qj),
                        Component::V => grid.cell_active(qi, qj - 1) || grid.cell_active(qi, qj),
                    }
                };
                let weight = if along || cell_side_active { 1.0 } else { 2.0 };
                if di != 0 {
                    st.bx[p] += weight * ax;
                } else {
                    st.by[p] += weight * ay;
                }
            }
        }
    }
    st.sanitize();
    st
}

/// Residual `r = b − (c a − ν ∇²a)` at the unknowns of component array `a` (ghosts filled).
pub fn residual(
    grid: &Grid,
    nu: f64,
    c: f64,
    comp: Component,
    a: &Array2,
    b: &[f64],
    r: &mut [f64],
) {
    let (nx, hx, hy) = (grid.nx, grid.hx, grid.hy);
    let (ax, ay) = (nu / (hx * hx), nu / (hy * hy));
    for_rows(r, nx, |j, row| {
        for (i, o) in row.iter_mut().enumerate() {
            let known = match comp {
                Component::U => !grid.u_unknown(i, j),
                Component::V => !grid.v_unknown(i, j),
            };
            if known {
                *o = 0.0;
                continue;
            }
            let (ii, jj) = (i as isize, j as isize);
            let a0 = a.at(ii, jj);
            let lap = ax * (a.at(ii + 1, jj) - 2.0 * a0 + a.at(ii - 1, jj))
                + ay * (a.at(ii, jj + 1) - 2.0 * a0 + a.at(ii, jj - 1));
            *o = b[j * nx + i] - (c * a0 - lap);
        }
    });
}
