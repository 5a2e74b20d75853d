//! Boundary conditions: side kinds, Dirichlet velocity data, the mass-flux compatibility
//! correction and the ghost values of the MAC arrays.
//!
//! A Dirichlet side stores the velocity component normal to it at the boundary faces (where
//! that component lives on the MAC grid) and the tangential component at the points where the
//! tangential velocity's grid lines meet the side. Tangential values enter through ghosts,
//! `u_ghost = 2 u_wall − u_inside`, which puts the wall value exactly on the side (second order).

use crate::error::NsError;
use crate::grid::{Array2, Grid};

/// A side of the rectangle: `Left` is x = x0, `Right` x = x1, `Bottom` y = y0, `Top` y = y1.
/// `Side as usize` indexes per-side arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// x = x0.
    Left,
    /// x = x1.
    Right,
    /// y = y0.
    Bottom,
    /// y = y1.
    Top,
}

impl Side {
    /// All sides in index order.
    pub const ALL: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];

    /// True for Left and Right (sides normal to x).
    pub fn is_x(self) -> bool {
        matches!(self, Side::Left | Side::Right)
    }

    /// Sign of the outward normal along the side's normal axis.
    pub fn outward(self) -> f64 {
        match self {
            Side::Left | Side::Bottom => -1.0,
            Side::Right | Side::Top => 1.0,
        }
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// What a side is. `Wall` and `Coupled` both impose Dirichlet velocity; the flux compatibility
/// correction acts on `Coupled` sides (or on all Dirichlet sides if none is coupled).
/// `Periodic` must be paired: Left with Right, Bottom with Top.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SideKind {
    /// Periodic image of the opposite side.
    Periodic,
    /// Solid wall with a prescribed (possibly moving) velocity.
    Wall,
    /// Dirichlet velocity from a coupled (particle) region.
    Coupled,
}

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
}

impl Boundary {
    /// Zero velocity on every Dirichlet side.
    pub fn new(grid: &Grid, kinds: [SideKind; 4]) -> Self {
        let len = |s: Side| -> (usize, usize) {
            if s.is_x() {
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
        if self.kinds[side as usize] == SideKind::Periodic {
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
        let (t, n) = if side.is_x() { (v, u) } else { (u, v) };
        self.tan[side as usize].fill(t);
        self.nrm[side as usize].fill(n);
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
        let bad = |reason: String| NsError::InvalidBoundary {
            side: side.to_string(),
            reason,
        };
        if samples.is_empty() {
            return Err(bad(
                "no samples given; pass at least one [x, y, u, v] point on the side".into(),
            ));
        }
        let (lx, ly) = (grid.hx * grid.nx as f64, grid.hy * grid.ny as f64);
        let tol = 1e-6 * lx.max(ly);
        let side_coord = match side {
            Side::Left => grid.x0,
            Side::Right => grid.x0 + lx,
            Side::Bottom => grid.y0,
            Side::Top => grid.y0 + ly,
        };
        let mut pts: Vec<(f64, f64, f64)> = Vec::with_capacity(samples.len());
        for (k, s) in samples.iter().enumerate() {
            if s.iter().any(|c| !c.is_finite()) {
                return Err(bad(format!(
                    "sample {k} = {s:?} is not finite; drop or fix it"
                )));
            }
            let (normal, along) = if side.is_x() {
                (s[0], s[1])
            } else {
                (s[1], s[0])
            };
            if (normal - side_coord).abs() > tol {
                let axis = if side.is_x() { "x" } else { "y" };
                return Err(bad(format!(
                    "sample {k} = {s:?} is not on the side: {axis} = {normal} but the side is at \
                     {axis} = {side_coord} (tolerance {tol:.1e}); pass samples on this side"
                )));
            }
            let (t, n) = if side.is_x() {
                (s[3], s[2])
            } else {
                (s[2], s[3])
            };
            pts.push((along, t, n));
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let interp = |a: f64, pick: fn(&(f64, f64, f64)) -> f64| -> f64 {
            let k = pts.partition_point(|p| p.0 <= a);
            if k == 0 {
                pick(&pts[0])
            } else if k == pts.len() {
                pick(&pts[pts.len() - 1])
            } else {
                let (p0, p1) = (&pts[k - 1], &pts[k]);
                let d = p1.0 - p0.0;
                if d <= 0.0 {
                    pick(p1)
                } else {
                    let s = (a - p0.0) / d;
                    pick(p0) * (1.0 - s) + pick(p1) * s
                }
            }
        };
        let si = side as usize;
        // Along-side positions of the tangential (grid lines) and normal (cell centres) points.
        let at = |k: usize, tangential: bool| -> f64 {
            match (side.is_x(), tangential) {
                (true, true) => grid.yf(k as isize),
                (true, false) => grid.yc(k as isize),
                (false, true) => grid.xf(k as isize),
                (false, false) => grid.xc(k as isize),
            }
        };
        for k in 0..self.tan[si].len() {
            self.tan[si][k] = interp(at(k, true), |p| p.1);
        }
        for k in 0..self.nrm[si].len() {
            self.nrm[si][k] = interp(at(k, false), |p| p.2);
        }
        Ok(())
    }

    /// Computes the net inflow of the given normal data and removes it by a uniform outward
    /// normal velocity on the Coupled sides (all Dirichlet sides if none is Coupled). The
    /// correction is skipped when the net inflow is at round-off level of the gross flux.
    pub fn correct_flux(&mut self, grid: &Grid) {
        let ds = |s: Side| if s.is_x() { grid.hy } else { grid.hx };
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
            if self.kinds[s as usize] == SideKind::Periodic {
                continue;
            }
            for (k, &n) in self.nrm[s as usize].iter().enumerate() {
                if open(s, k) {
                    q -= s.outward() * n * ds(s);
                    gross += (n * ds(s)).abs();
                }
            }
        }
        self.net_inflow = q;
        let any_coupled = self.kinds.contains(&SideKind::Coupled);
        let corrected = |k: SideKind| {
            if any_coupled {
                k == SideKind::Coupled
            } else {
                k != SideKind::Periodic
            }
        };
        let length: f64 = Side::ALL
            .iter()
            .filter(|s| corrected(self.kinds[**s as usize]))
            .map(|&s| {
                ds(s)
                    * (0..self.nrm[s as usize].len())
                        .filter(|&k| open(s, k))
                        .count() as f64
            })
            .sum();
        let delta = if q.abs() <= 64.0 * f64::EPSILON * gross || length == 0.0 {
            0.0
        } else {
            q / length
        };
        self.correction = delta;
        for s in Side::ALL {
            let si = s as usize;
            let add = if corrected(self.kinds[si]) {
                s.outward() * delta
            } else {
                0.0
            };
            for (k, (c, n)) in self.nrm_corr[si].iter_mut().zip(&self.nrm[si]).enumerate() {
                *c = if open(s, k) { n + add } else { 0.0 };
            }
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
    /// ghosts of `u` and `v` (periodic images or `2 u_wall − u_inside`).
    pub fn fill(&self, grid: &Grid, u: &mut Array2, v: &mut Array2) {
        self.fill_outer(grid, u, v);
        if grid.active.iter().any(|a| !a) {
            Self::fill_mask(grid, u, v);
            // Periodic images and wall ghosts again, now from the masked values.
            self.fill_outer(grid, u, v);
        }
    }

    fn fill_outer(&self, grid: &Grid, u: &mut Array2, v: &mut Array2) {
        let (nx, ny) = (grid.nx as isize, grid.ny as isize);
        let [l, r, b, t] = [Side::Left, Side::Right, Side::Bottom, Side::Top].map(|s| s as usize);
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
