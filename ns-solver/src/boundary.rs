//! Boundary conditions: Dirichlet velocity data of the sides (and of an excluded rectangle,
//! [`crate::inner`]), the mass-flux compatibility correction and the ghost values of the MAC
//! arrays.
//!
//! A Dirichlet side stores the velocity component normal to it at the boundary faces (where
//! that component lives on the MAC grid) and the tangential component at the points where the
//! tangential velocity's grid lines meet the side. Tangential values enter through ghosts,
//! `u_ghost = 2 u_wall − u_inside`, which puts the wall value exactly on the side (second order).

use crate::error::NsError;
use crate::grid::{Array2, Grid};
use crate::inner::Inner;
pub use crate::side_kind::SideKind;
use crate::side_line::SideLine;
pub use proto::Side;

/// Dirichlet data of all sides plus the flux correction in force.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Boundary {
    kinds: [SideKind; 4],
    /// Tangential velocity at the side's tangential-component points (as given).
    tan: [Vec<f64>; 4],
    /// Normal velocity component (u on Left/Right, v on Bottom/Top; signed along +x / +y) at
    /// the boundary faces, as given.
    nrm: [Vec<f64>; 4],
    /// Normal component after the compatibility correction.
    nrm_corr: [Vec<f64>; 4],
    correction: f64,
    net_inflow: f64,
    /// Dirichlet edges of an excluded rectangle (inactive cells), see [`Inner`].
    inner: Option<Inner>,
}

impl Boundary {
    /// Zero velocity on every Dirichlet side.
    pub fn new(grid: &Grid, kinds: [SideKind; 4]) -> Self {
        let len = |s: Side| -> (usize, usize) {
            if s.normal_axis() == 0 {
                (grid.ny + 1, grid.ny)
            } else {
                (grid.nx + 1, grid.nx)
            }
        };
        let tan = Side::ALL.map(|s| vec![0.0; len(s).0]);
        let nrm = Side::ALL.map(|s| vec![0.0; len(s).1]);
        Self {
            kinds,
            tan,
            nrm_corr: nrm.clone(),
            nrm,
            correction: 0.0,
            net_inflow: 0.0,
            inner: None,
        }
    }

    /// Kind of each side.
    pub fn kinds(&self) -> [SideKind; 4] {
        self.kinds
    }

    /// Uniform normal velocity added (outward) on the corrected sides by the last
    /// [`Boundary::correct_flux`].
    pub fn correction(&self) -> f64 {
        self.correction
    }

    /// Net inflow (area per time per unit depth) of the data as given, before correction.
    pub fn net_inflow(&self) -> f64 {
        self.net_inflow
    }

    fn check_dirichlet(&self, side: Side) -> Result<(), NsError> {
        if self.kinds[side.index()] == SideKind::Periodic {
            return Err(NsError::InvalidBoundary {
                side: side.to_string(),
                reason: "the side is periodic and takes no velocity data; make it Wall or Coupled \
                         in NsConfig.sides to prescribe its velocity"
                    .into(),
            });
        }
        Ok(())
    }

    /// Uniform velocity `(u, v)` on a side.
    pub fn set_uniform(&mut self, side: Side, u: f64, v: f64) -> Result<(), NsError> {
        self.check_dirichlet(side)?;
        if !u.is_finite() || !v.is_finite() {
            return Err(NsError::InvalidBoundary {
                side: side.to_string(),
                reason: format!("velocity ({u}, {v}) is not finite; pass finite values"),
            });
        }
        let (t, n) = side.tangential_normal(u, v);
        self.tan[side.index()].fill(t);
        self.nrm[side.index()].fill(n);
        Ok(())
    }

    /// Dirichlet data from point samples `[x, y, u, v]` lying on the side (within 1e-6 of the
    /// domain size), interpolated linearly in the along-side coordinate, constant beyond the end
    /// samples.
    pub fn set_samples(
        &mut self,
        grid: &Grid,
        side: Side,
        samples: &[[f64; 4]],
    ) -> Result<(), NsError> {
        self.check_dirichlet(side)?;
        let (lx, ly) = (grid.hx * grid.nx as f64, grid.hy * grid.ny as f64);
        let side_coord = match side {
            Side::Left => grid.x0,
            Side::Right => grid.x0 + lx,
            Side::Bottom => grid.y0,
            Side::Top => grid.y0 + ly,
        };
        let si = side.index();
        let line = SideLine {
            vertical: side.normal_axis() == 0,
            at: side_coord,
            tol: 1e-6 * lx.max(ly),
        };
        line.interpolate(grid, samples, 0, &mut self.tan[si], &mut self.nrm[si])
            .map_err(|reason| NsError::InvalidBoundary {
                side: side.to_string(),
                reason,
            })
    }

    /// The excluded rectangle's Dirichlet edges, if any.
    pub fn inner(&self) -> Option<&Inner> {
        self.inner.as_ref()
    }

    /// Mutable access to the excluded rectangle's edges.
    pub fn inner_mut(&mut self) -> Option<&mut Inner> {
        self.inner.as_mut()
    }

    /// Sets (or with `None` removes) the excluded rectangle with Dirichlet edges.
    pub fn set_inner(&mut self, inner: Option<Inner>) {
        self.inner = inner;
    }

    /// Computes the net inflow of the given normal data and removes it by a uniform outward
    /// normal velocity on the Coupled sides (all Dirichlet sides if none is Coupled). The
    /// correction is skipped when the net inflow is at round-off level of the gross flux.
    pub fn correct_flux(&mut self, grid: &Grid) {
        let ds = |s: Side| {
            if s.normal_axis() == 0 {
                grid.hy
            } else {
                grid.hx
            }
        };
        // Boundary faces next to an inactive (masked) cell carry no flux.
        let open = |s: Side, k: usize| -> bool {
            let (nx, ny) = (grid.nx as isize, grid.ny as isize);
            let k = k as isize;
            match s {
                Side::Left => grid.cell_active(0, k),
                Side::Right => grid.cell_active(nx - 1, k),
                Side::Bottom => grid.cell_active(k, 0),
                Side::Top => grid.cell_active(k, ny - 1),
            }
        };
        let (mut q, mut gross) = (0.0, 0.0);
        for s in Side::ALL {
            if self.kinds[s.index()] == SideKind::Periodic {
                continue;
            }
            for (k, &n) in self.nrm[s.index()].iter().enumerate() {
                if open(s, k) {
                    q -= s.outward_sign() * n * ds(s);
                    gross += (n * ds(s)).abs();
                }
            }
        }
        if let Some(inner) = &self.inner {
            let (qi, gi) = inner.net_inflow(grid);
            q += qi;
            gross += gi;
        }
        self.net_inflow = q;
        let any_coupled = self.kinds.contains(&SideKind::Coupled)
            || self
                .inner
                .as_ref()
                .is_some_and(|i| i.kind() == SideKind::Coupled);
        let corrected = |k: SideKind| {
            if any_coupled {
                k == SideKind::Coupled
            } else {
                k != SideKind::Periodic
            }
        };
        let length: f64 = Side::ALL
            .iter()
            .filter(|s| corrected(self.kinds[s.index()]))
            .map(|&s| {
                ds(s)
                    * (0..self.nrm[s.index()].len())
                        .filter(|&k| open(s, k))
                        .count() as f64
            })
            .sum::<f64>()
            + self
                .inner
                .as_ref()
                .filter(|i| corrected(i.kind()))
                .map_or(0.0, |i| i.normal_length(grid));
        let delta = if q.abs() <= 64.0 * f64::EPSILON * gross || length == 0.0 {
            0.0
        } else {
            q / length
        };
        self.correction = delta;
        for s in Side::ALL {
            let si = s.index();
            let add = if corrected(self.kinds[si]) {
                s.outward_sign() * delta
            } else {
                0.0
            };
            for (k, (c, n)) in self.nrm_corr[si].iter_mut().zip(&self.nrm[si]).enumerate() {
                *c = if open(s, k) { n + add } else { 0.0 };
            }
        }
        if let Some(inner) = &mut self.inner {
            let add = if corrected(inner.kind()) { delta } else { 0.0 };
            inner.correct(add);
        }
    }

    /// Mask walls (velocity 0): faces with one inactive neighbour cell are 0; faces inside the
    /// mask next to an unknown face across the wall hold the ghost `−u_inside` (masks must be
    /// at least two cells thick so each such face has one unknown neighbour).
    fn fill_mask(grid: &Grid, u: &mut Array2, v: &mut Array2) {
        let (nx, ny) = (grid.nx as isize, grid.ny as isize);
        let unknown_u = |i: isize, j: isize| {
            let i = if grid.periodic[0] {
                i.rem_euclid(nx)
            } else {
                i
            };
            let j = if grid.periodic[1] {
                j.rem_euclid(ny)
            } else {
                j
            };
            (0..nx).contains(&i) && (0..ny).contains(&j) && grid.u_unknown(i as usize, j as usize)
        };
        let unknown_v = |i: isize, j: isize| {
            let i = if grid.periodic[0] {
                i.rem_euclid(nx)
            } else {
                i
            };
            let j = if grid.periodic[1] {
                j.rem_euclid(ny)
            } else {
                j
            };
            (0..nx).contains(&i) && (0..ny).contains(&j) && grid.v_unknown(i as usize, j as usize)
        };
        for j in 0..ny {
            for i in 0..nx {
                if grid.cell_active(i, j)
                    && (grid.periodic[0] || i > 0)
                    && !grid.cell_active(i - 1, j)
                {
                    u.set(i, j, 0.0);
                }
                if !grid.cell_active(i, j)
                    && (grid.periodic[0] || i > 0)
                    && grid.cell_active(i - 1, j)
                {
                    u.set(i, j, 0.0);
                }
                if grid.cell_active(i, j) != grid.cell_active(i, j - 1)
                    && (grid.periodic[1] || j > 0)
                {
                    v.set(i, j, 0.0);
                }
                // Inside the mask: ghosts.
                if !grid.cell_active(i, j)
                    && !grid.cell_active(i - 1, j)
                    && (grid.periodic[0] || i > 0)
                {
                    let g = if unknown_u(i, j - 1) {
                        -u.at(i, j - 1)
                    } else if unknown_u(i, j + 1) {
                        -u.at(i, j + 1)
                    } else {
                        0.0
                    };
                    u.set(i, j, g);
                }
                if !grid.cell_active(i, j)
                    && !grid.cell_active(i, j - 1)
                    && (grid.periodic[1] || j > 0)
                {
                    let g = if unknown_v(i - 1, j) {
                        -v.at(i - 1, j)
                    } else if unknown_v(i + 1, j) {
                        -v.at(i + 1, j)
                    } else {
                        0.0
                    };
                    v.set(i, j, g);
                }
            }
        }
        // Periodic images of the faces just set.
        if grid.periodic[0] {
            for j in 0..ny {
                u.set(nx, j, u.at(0, j));
            }
        }
        if grid.periodic[1] {
            for i in 0..nx {
                v.set(i, ny, v.at(i, 0));
            }
        }
    }

    /// Writes the (corrected) normal boundary values into the boundary faces and fills all
    /// ghosts of `u` and `v` (periodic images or `2 u_wall − u_inside`), on the sides, the mask
    /// edges (at rest) and the excluded rectangle's edges (their data).
    pub fn fill(&self, grid: &Grid, u: &mut Array2, v: &mut Array2) {
        self.fill_outer(grid, u, v);
        if grid.active.iter().any(|a| !a) {
            Self::fill_mask(grid, u, v);
            if let Some(inner) = &self.inner {
                inner.fill(u, v);
            }
            // Periodic images and wall ghosts again, now from the masked values.
            self.fill_outer(grid, u, v);
        }
    }

    fn fill_outer(&self, grid: &Grid, u: &mut Array2, v: &mut Array2) {
        let (nx, ny) = (grid.nx as isize, grid.ny as isize);
        let [l, r, b, t] = [Side::Left, Side::Right, Side::Bottom, Side::Top].map(|s| s.index());
        // u along x.
        for j in 0..ny {
            if grid.periodic[0] {
                u.set(nx, j, u.at(0, j));
                u.set(-1, j, u.at(nx - 1, j));
                u.set(nx + 1, j, u.at(1, j));
            } else {
                u.set(0, j, self.nrm_corr[l][j as usize]);
                u.set(nx, j, self.nrm_corr[r][j as usize]);
                u.set(-1, j, 2.0 * u.at(0, j) - u.at(1, j));
                u.set(nx + 1, j, 2.0 * u.at(nx, j) - u.at(nx - 1, j));
            }
        }
        // u along y (tangential on Bottom/Top).
        for i in -1..=nx + 1 {
            if grid.periodic[1] {
                u.set(i, -1, u.at(i, ny - 1));
                u.set(i, ny, u.at(i, 0));
            } else {
                let k = i.clamp(0, nx) as usize;
                u.set(i, -1, 2.0 * self.tan[b][k] - u.at(i, 0));
                u.set(i, ny, 2.0 * self.tan[t][k] - u.at(i, ny - 1));
            }
        }
        // v along y.
        for i in 0..nx {
            if grid.periodic[1] {
                v.set(i, ny, v.at(i, 0));
                v.set(i, -1, v.at(i, ny - 1));
                v.set(i, ny + 1, v.at(i, 1));
            } else {
                v.set(i, 0, self.nrm_corr[b][i as usize]);
                v.set(i, ny, self.nrm_corr[t][i as usize]);
                v.set(i, -1, 2.0 * v.at(i, 0) - v.at(i, 1));
                v.set(i, ny + 1, 2.0 * v.at(i, ny) - v.at(i, ny - 1));
            }
        }
        // v along x (tangential on Left/Right).
        for j in -1..=ny + 1 {
            if grid.periodic[0] {
                v.set(-1, j, v.at(nx - 1, j));
                v.set(nx, j, v.at(0, j));
            } else {
                let k = j.clamp(0, ny) as usize;
                v.set(-1, j, 2.0 * self.tan[l][k] - v.at(0, j));
                v.set(nx, j, 2.0 * self.tan[r][k] - v.at(nx - 1, j));
            }
        }
    }
}
