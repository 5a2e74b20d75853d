//! The time stepper: BDF2 / second-order extrapolation with incremental pressure correction.
//!
//! One step from `tⁿ` to `tⁿ⁺¹ = tⁿ + dt` (BDF1 / first-order extrapolation on the first step):
//!
//! ```text
//! (3ũ − 4uⁿ + uⁿ⁻¹)/(2dt) + 2N(uⁿ) − N(uⁿ⁻¹) = −∇pⁿ + ν∇²ũ + f,   ũ = u_B on Dirichlet sides
//! −∇²φ = −(3/(2dt)) ∇·ũ,    uⁿ⁺¹ = ũ − (2dt/3) ∇φ,    pⁿ⁺¹ = pⁿ + φ − ν ∇·ũ
//! ```
//!
//! (rotational form, Guermond, Minev & Shen 2006). Boundary data set before a step are the
//! values at the end of that step. A steady state of the scheme satisfies the steady discrete
//! equations exactly, independent of dt. Explicit advection limits dt by the CFL condition
//! dt (|u|/hx + |v|/hy) ≲ 0.5; diffusion is implicit and sets no limit.

use crate::advection::{advect_u, advect_v};
use crate::boundary::{Boundary, Side, SideKind};
use crate::error::NsError;
use crate::grid::{Array2, Grid};
use crate::helmholtz::{self, Component};
use crate::inner::Inner;
use crate::multigrid::{Multigrid, SolveStats};
use crate::poisson;

#[path = "checkpoint.rs"]
mod checkpoint;

/// Relative tolerance of the velocity Helmholtz solves.
const HELMHOLTZ_RTOL: f64 = 1e-6;
/// Relative tolerance of the pressure Poisson solve.
const POISSON_RTOL: f64 = 1e-10;
/// Iteration cap of the CG solves.
const MAX_ITER: usize = 200;

/// Configuration of an NS region (units of the case: length, time, length²/time, …).
#[derive(Clone, Debug)]
pub struct NsConfig {
    /// Cells in x (≥ 2).
    pub nx: usize,
    /// Cells in y (≥ 2).
    pub ny: usize,
    /// Extent `[x0, x1]`, `x1 > x0`.
    pub x: [f64; 2],
    /// Extent `[y0, y1]`, `y1 > y0`.
    pub y: [f64; 2],
    /// Kinematic viscosity ν (length²/time), > 0.
    pub nu: f64,
    /// Time step (time), > 0.
    pub dt: f64,
    /// Body force per unit mass `[fx, fy]` (length/time²).
    pub body_force: [f64; 2],
    /// Kind of each side, indexed by [`Side`] as usize.
    pub sides: [SideKind; 4],
}

impl NsConfig {
    /// Checks every field; the error names the field and the reason.
    pub fn validate(&self) -> Result<(), NsError> {
        let bad = |field: &'static str, value: String, reason: &str| {
            Err(NsError::InvalidConfig {
                field,
                value,
                reason: reason.into(),
            })
        };
        if self.nx < 2 {
            return bad("nx", self.nx.to_string(), "need at least 2 cells in x");
        }
        if self.ny < 2 {
            return bad("ny", self.ny.to_string(), "need at least 2 cells in y");
        }
        if self.nx.checked_mul(self.ny).is_none_or(|n| n > 1 << 28) {
            return bad(
                "nx",
                format!("{} (with ny = {})", self.nx, self.ny),
                "nx * ny exceeds 2^28 cells",
            );
        }
        for (field, e) in [("x", self.x), ("y", self.y)] {
            if !e[0].is_finite() || !e[1].is_finite() {
                return bad(field, format!("{e:?}"), "extent must be finite");
            }
            if e[1] <= e[0] {
                return bad(
                    field,
                    format!("{e:?}"),
                    "extent must be increasing: [min, max] with max > min",
                );
            }
        }
        if !(self.nu.is_finite() && self.nu > 0.0) {
            return bad(
                "nu",
                self.nu.to_string(),
                "kinematic viscosity must be finite and > 0",
            );
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad(
                "dt",
                self.dt.to_string(),
                "time step must be finite and > 0",
            );
        }
        if self.body_force.iter().any(|f| !f.is_finite()) {
            return bad(
                "body_force",
                format!("{:?}", self.body_force),
                "components must be finite",
            );
        }
        for (a, b) in [(Side::Left, Side::Right), (Side::Bottom, Side::Top)] {
            let (ka, kb) = (self.sides[a.index()], self.sides[b.index()]);
            if (ka == SideKind::Periodic) != (kb == SideKind::Periodic) {
                return bad(
                    "sides",
                    format!("{:?}", self.sides),
                    &format!(
                        "{a:?} is {ka:?} but {b:?} is {kb:?}; periodic sides come in pairs \
                         (Left with Right, Bottom with Top): make both Periodic or neither"
                    ),
                );
            }
        }
        Ok(())
    }
}

/// 2D incompressible Navier–Stokes solver on a MAC grid (see the module documentation).
pub struct NsSolver {
    cfg: NsConfig,
    grid: Grid,
    bnd: Boundary,
    u: Array2,
    v: Array2,
    u_prev: Array2,
    v_prev: Array2,
    nu_prev: Vec<f64>,
    nv_prev: Vec<f64>,
    have_prev: bool,
    /// The first step whose advective CFL number exceeded 1, and that number.
    cfl_exceeded: Option<(u64, f64)>,
    p: Vec<f64>,
    phi: Vec<f64>,
    mg_u: Multigrid,
    mg_v: Multigrid,
    mg_p: Multigrid,
    // work arrays on the nx × ny index grids
    nu_cur: Vec<f64>,
    nv_cur: Vec<f64>,
    bu: Vec<f64>,
    bv: Vec<f64>,
    ru: Vec<f64>,
    rv: Vec<f64>,
    du: Vec<f64>,
    dv: Vec<f64>,
    div: Vec<f64>,
    steps: u64,
    time: f64,
    stats: [SolveStats; 3],
    /// Cumulative wall time of [explicit part, Helmholtz solves, projection] in seconds.
    timing: [f64; 3],
}

impl NsSolver {
    /// Validates `cfg` and builds the grid, operators and multigrid hierarchies. The velocity is
    /// zero and all Dirichlet sides are at rest until set.
    pub fn new(cfg: NsConfig) -> Result<Self, NsError> {
        cfg.validate()?;
        let periodic = [
            cfg.sides[Side::Left as usize] == SideKind::Periodic,
            cfg.sides[Side::Bottom as usize] == SideKind::Periodic,
        ];
        let grid = Grid::new(cfg.nx, cfg.ny, cfg.x, cfg.y, periodic);
        let bnd = Boundary::new(&grid, cfg.sides);
        let (nx, ny) = (cfg.nx, cfg.ny);
        let u = Array2::zeros(nx + 3, ny + 2, 1, 1);
        let v = Array2::zeros(nx + 2, ny + 3, 1, 1);
        let n = nx * ny;
        let c = 1.0 / cfg.dt;
        let mg_u = Multigrid::new(helmholtz::stencil(&grid, cfg.nu, Component::U), c);
        let mg_v = Multigrid::new(helmholtz::stencil(&grid, cfg.nu, Component::V), c);
        let mg_p = Multigrid::new(poisson::stencil(&grid), 0.0);
        let zero = SolveStats {
            iterations: 0,
            rel_residual: 0.0,
            converged: true,
        };
        let mut s = Self {
            cfg,
            grid,
            bnd,
            u_prev: u.clone(),
            v_prev: v.clone(),
            u,
            v,
            nu_prev: vec![0.0; n],
            nv_prev: vec![0.0; n],
            have_prev: false,
            cfl_exceeded: None,
            p: vec![0.0; n],
            phi: vec![0.0; n],
            mg_u,
            mg_v,
            mg_p,
            nu_cur: vec![0.0; n],
            nv_cur: vec![0.0; n],
            bu: vec![0.0; n],
            bv: vec![0.0; n],
            ru: vec![0.0; n],
            rv: vec![0.0; n],
            du: vec![0.0; n],
            dv: vec![0.0; n],
            div: vec![0.0; n],
            steps: 0,
            time: 0.0,
            stats: [zero; 3],
            timing: [0.0; 3],
        };
        s.apply_boundary();
        Ok(s)
    }

    fn apply_boundary(&mut self) {
        self.bnd.correct_flux(&self.grid);
        self.bnd.fill(&self.grid, &mut self.u, &mut self.v);
    }

    /// Uniform Dirichlet velocity `(u, v)` on a Wall or Coupled side.
    pub fn set_side_uniform(&mut self, side: Side, u: f64, v: f64) -> Result<(), NsError> {
        self.bnd.set_uniform(side, u, v)?;
        self.apply_boundary();
        Ok(())
    }

    /// Dirichlet values on a side from point samples `[x, y, u, v]` (any order, at least one
    /// point) lying on that side; linear interpolation in the along-side coordinate onto the
    /// grid's boundary faces/ghosts, constant beyond the end points. The values apply from the
    /// next step on (they are the values at the end of that step).
    pub fn set_side_samples(&mut self, side: Side, samples: &[[f64; 4]]) -> Result<(), NsError> {
        self.bnd.set_samples(&self.grid, side, samples)?;
        self.apply_boundary();
        Ok(())
    }

    /// Sets the velocity at every interior face from `f(x, y) = [u, v]` (initial condition) and
    /// restarts the BDF2 history.
    pub fn set_velocity(&mut self, f: impl Fn(f64, f64) -> [f64; 2]) {
        let g = &self.grid;
        for j in 0..g.ny {
            for i in 0..g.nx {
                if g.u_unknown(i, j) {
                    self.u.set(
                        i as isize,
                        j as isize,
                        f(g.xf(i as isize), g.yc(j as isize))[0],
                    );
                }
                if g.v_unknown(i, j) {
                    self.v.set(
                        i as isize,
                        j as isize,
                        f(g.xc(i as isize), g.yf(j as isize))[1],
                    );
                }
            }
        }
        self.have_prev = false;
        self.apply_boundary();
    }

    /// Makes the cells whose centre `(x, y)` satisfies `inactive(x, y)` solid (e.g. an L-shaped
    /// cavity: a rectangle minus a corner square). Their edges become no-slip walls at rest;
    /// boundary faces next to them carry no flux. Masks must be at least two cells thick in
    /// each direction; at least one cell must stay active. Replaces any excluded rectangle
    /// ([`NsSolver::set_excluded`]); restarts the BDF2 history.
    pub fn set_inactive(&mut self, inactive: impl Fn(f64, f64) -> bool) -> Result<(), NsError> {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let mut active = vec![true; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                active[j * nx + i] = !inactive(self.grid.xc(i as isize), self.grid.yc(j as isize));
            }
        }
        if !active.iter().any(|&a| a) {
            return Err(NsError::InvalidMask {
                reason: "every cell is inactive; keep at least one cell active".into(),
            });
        }
        let old = std::mem::replace(&mut self.grid.active, active);
        for j in 0..ny as isize {
            for i in 0..nx as isize {
                if self.grid.cell_active(i, j) {
                    continue;
                }
                let thin_x = self.grid.cell_active(i - 1, j) && self.grid.cell_active(i + 1, j);
                let thin_y = self.grid.cell_active(i, j - 1) && self.grid.cell_active(i, j + 1);
                if thin_x || thin_y {
                    self.grid.active = old;
                    let (x, y) = (self.grid.xc(i), self.grid.yc(j));
                    return Err(NsError::InvalidMask {
                        reason: format!(
                            "the mask is one cell thick at cell ({i}, {j}) centred at ({x}, {y}); make \
                             masks at least two cells thick in x and y (refine the grid)"
                        ),
                    });
                }
            }
        }
        self.grid.refresh_masks();
        self.bnd.set_inner(None);
        let c = 1.0 / self.cfg.dt;
        self.mg_u = Multigrid::new(helmholtz::stencil(&self.grid, self.cfg.nu, Component::U), c);
        self.mg_v = Multigrid::new(helmholtz::stencil(&self.grid, self.cfg.nu, Component::V), c);
        self.mg_p = Multigrid::new(poisson::stencil(&self.grid), 0.0);
        for (k, &a) in self.grid.active.iter().enumerate() {
            if !a {
                self.p[k] = 0.0;
                self.phi[k] = 0.0;
            }
        }
        let g = &self.grid;
        for j in 0..ny {
            for i in 0..nx {
                let (ii, jj) = (i as isize, j as isize);
                if !g.u_unknown(i, j) && (g.periodic[0] || i > 0) {
                    self.u.set(ii, jj, 0.0);
                }
                if !g.v_unknown(i, j) && (g.periodic[1] || j > 0) {
                    self.v.set(ii, jj, 0.0);
                }
            }
        }
        self.have_prev = false;
        self.apply_boundary();
        Ok(())
    }

    /// Cuts the rectangle `x × y` out of the domain: its cells become inactive and its edges
    /// inside the domain Dirichlet boundaries of `kind` (`Wall` or `Coupled`; the flux
    /// correction treats them like sides of that kind), at rest until set by
    /// [`NsSolver::set_inner_uniform`] or [`NsSolver::set_inner_samples`]. The rectangle's
    /// corners must lie on grid lines (within 1e-6 of a cell) inside the domain, at least two
    /// cells each way, and it may not touch a periodic side. Replaces any mask; restarts the
    /// BDF2 history.
    pub fn set_excluded(
        &mut self,
        x: [f64; 2],
        y: [f64; 2],
        kind: SideKind,
    ) -> Result<(), NsError> {
        let bad = |reason: String| Err(NsError::InvalidMask { reason });
        if kind == SideKind::Periodic {
            return bad(
                "the edges of an excluded rectangle are Wall or Coupled, not Periodic".into(),
            );
        }
        let g = &self.grid;
        let snap = |c: f64, c0: f64, h: f64, n: usize, axis: &str| -> Result<usize, NsError> {
            let t = (c - c0) / h;
            let k = t.round();
            if !t.is_finite() || (t - k).abs() > 1e-6 || k < 0.0 || k > n as f64 {
                return Err(NsError::InvalidMask {
                    reason: format!(
                        "the excluded rectangle's {axis} = {c} is not on a grid line inside the \
                         domain ({axis} = {c0} + k·{h}, k = 0..={n}); move it onto one or change \
                         the grid"
                    ),
                });
            }
            Ok(k as usize)
        };
        let i0 = snap(x[0], g.x0, g.hx, g.nx, "x")?;
        let i1 = snap(x[1], g.x0, g.hx, g.nx, "x")?;
        let j0 = snap(y[0], g.y0, g.hy, g.ny, "y")?;
        let j1 = snap(y[1], g.y0, g.hy, g.ny, "y")?;
        if i1 < i0 + 2 || j1 < j0 + 2 {
            return bad(format!(
                "the excluded rectangle {x:?} × {y:?} spans {} × {} cells; it needs at least two \
                 cells each way (refine the grid)",
                i1.saturating_sub(i0),
                j1.saturating_sub(j0)
            ));
        }
        if (g.periodic[0] && (i0 == 0 || i1 == g.nx)) || (g.periodic[1] && (j0 == 0 || j1 == g.ny))
        {
            return bad(format!(
                "the excluded rectangle {x:?} × {y:?} touches a periodic side; keep it inside \
                 the periodic direction"
            ));
        }
        let (x0, y0, hx, hy) = (g.x0, g.y0, g.hx, g.hy);
        let inside = |c: f64, c0: f64, h: f64, a: usize, b: usize| {
            let k = ((c - c0) / h).floor();
            k >= a as f64 && k < b as f64
        };
        self.set_inactive(|px, py| inside(px, x0, hx, i0, i1) && inside(py, y0, hy, j0, j1))?;
        self.bnd
            .set_inner(Some(Inner::new(&self.grid, [i0, i1, j0, j1], kind)));
        self.apply_boundary();
        Ok(())
    }

    /// The excluded rectangle set by [`NsSolver::set_excluded`], if any.
    pub fn excluded(&self) -> Option<&Inner> {
        self.bnd.inner()
    }

    fn inner_mut(&mut self, edge: Side) -> Result<&mut Inner, NsError> {
        self.bnd
            .inner_mut()
            .ok_or_else(|| NsError::InvalidBoundary {
                side: format!("excluded {edge}"),
                reason: "the domain has no excluded rectangle; call set_excluded first".into(),
            })
    }

    /// Uniform Dirichlet velocity `(u, v)` on edge `edge` of the excluded rectangle (an edge
    /// inside the domain).
    pub fn set_inner_uniform(&mut self, edge: Side, u: f64, v: f64) -> Result<(), NsError> {
        self.inner_mut(edge)?
            .set_uniform(edge, u, v)
            .map_err(|reason| NsError::InvalidBoundary {
                side: format!("excluded {edge}"),
                reason,
            })?;
        self.apply_boundary();
        Ok(())
    }

    /// Dirichlet values on edge `edge` of the excluded rectangle from point samples
    /// `[x, y, u, v]` on that edge, as [`NsSolver::set_side_samples`] does for a side.
    pub fn set_inner_samples(&mut self, edge: Side, samples: &[[f64; 4]]) -> Result<(), NsError> {
        let grid = self.grid.clone();
        self.inner_mut(edge)?
            .set_samples(&grid, edge, samples)
            .map_err(|reason| NsError::InvalidBoundary {
                side: format!("excluded {edge}"),
                reason,
            })?;
        self.apply_boundary();
        Ok(())
    }

    /// Number of active cells.
    pub fn active_cells(&self) -> usize {
        self.grid.active.iter().filter(|&&a| a).count()
    }

    /// Advective CFL number `dt · (max|u|/hx + max|v|/hy)` of the current field.
    pub fn cfl(&self) -> f64 {
        let mu = self.u.d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mv = self.v.d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        self.cfg.dt * (mu / self.grid.hx + mv / self.grid.hy)
    }

    /// Advances one time step. Errors: [`NsError::NonFinite`] if the field blew up (the message
    /// gives step, time, CFL and a smaller dt), [`NsError::NotConverged`] if a linear solve
    /// failed; after an error the field is not usable (build a new solver).
    pub fn step(&mut self) -> Result<(), NsError> {
        let clock = std::time::Instant::now();
        let cfl_before = self.cfl();
        if cfl_before > 1.0 && self.cfl_exceeded.is_none() {
            self.cfl_exceeded = Some((self.steps + 1, cfl_before));
        }
        self.apply_boundary();
        let (dt, nu) = (self.cfg.dt, self.cfg.nu);
        let bdf2 = self.have_prev;
        let c = if bdf2 { 1.5 / dt } else { 1.0 / dt };
        self.mg_u.set_shift(c);
        self.mg_v.set_shift(c);
        let g = &self.grid;
        advect_u(g, &self.u, &self.v, &mut self.nu_cur);
        advect_v(g, &self.u, &self.v, &mut self.nv_cur);
        // Explicit right-hand sides.
        let (nx, ny) = (g.nx, g.ny);
        let [fx, fy] = self.cfg.body_force;
        for j in 0..ny {
            for i in 0..nx {
                let k = j * nx + i;
                let (ii, jj) = (i as isize, j as isize);
                self.bu[k] = if g.u_unknown(i, j) {
                    let (un, up) = (self.u.at(ii, jj), self.u_prev.at(ii, jj));
                    let (time, adv) = if bdf2 {
                        (
                            (4.0 * un - up) / (2.0 * dt),
                            2.0 * self.nu_cur[k] - self.nu_prev[k],
                        )
                    } else {
                        (un / dt, self.nu_cur[k])
                    };
                    time - adv - poisson::grad_x(g, &self.p, i, j) + fx
                } else {
                    0.0
                };
                self.bv[k] = if g.v_unknown(i, j) {
                    let (vn, vp) = (self.v.at(ii, jj), self.v_prev.at(ii, jj));
                    let (time, adv) = if bdf2 {
                        (
                            (4.0 * vn - vp) / (2.0 * dt),
                            2.0 * self.nv_cur[k] - self.nv_prev[k],
                        )
                    } else {
                        (vn / dt, self.nv_cur[k])
                    };
                    time - adv - poisson::grad_y(g, &self.p, i, j) + fy
                } else {
                    0.0
                };
            }
        }
        self.u_prev.d.copy_from_slice(&self.u.d);
        self.v_prev.d.copy_from_slice(&self.v.d);
        std::mem::swap(&mut self.nu_prev, &mut self.nu_cur);
        std::mem::swap(&mut self.nv_prev, &mut self.nv_cur);
        self.have_prev = true;
        let t_explicit = clock.elapsed().as_secs_f64();
        // Implicit viscous step for the correction from uⁿ (with the new boundary values).
        helmholtz::residual(g, nu, c, Component::U, &self.u, &self.bu, &mut self.ru);
        helmholtz::residual(g, nu, c, Component::V, &self.v, &self.bv, &mut self.rv);
        let bnorm = |b: &[f64]| b.iter().map(|x| x * x).sum::<f64>().sqrt();
        // Initial guess for the corrections: those of the previous step (du, dv keep them),
        // a good predictor of ũ − uⁿ ≈ dt ∂u/∂t; zero after a restart.
        if !bdf2 {
            self.du.fill(0.0);
            self.dv.fill(0.0);
        }
        // Converged when the correction's residual dropped by HELMHOLTZ_RTOL or the residual is
        // 1e-12 of the full right-hand side (velocity error 1e-12 relative).
        let atol_u = 1e-12 * bnorm(&self.bu);
        let atol_v = 1e-12 * bnorm(&self.bv);
        self.stats[0] = self
            .mg_u
            .solve(&mut self.du, &self.ru, HELMHOLTZ_RTOL, atol_u, MAX_ITER);
        self.stats[1] = self
            .mg_v
            .solve(&mut self.dv, &self.rv, HELMHOLTZ_RTOL, atol_v, MAX_ITER);
        for (s, what) in [(0, "u Helmholtz"), (1, "v Helmholtz")] {
            if !self.stats[s].converged {
                return Err(self.not_converged(what, s, HELMHOLTZ_RTOL, cfl_before));
            }
        }
        for j in 0..ny {
            for i in 0..nx {
                let k = j * nx + i;
                let (ii, jj) = (i as isize, j as isize);
                if g.u_unknown(i, j) {
                    let x = self.u.at(ii, jj) + self.du[k];
                    self.u.set(ii, jj, x);
                }
                if g.v_unknown(i, j) {
                    let x = self.v.at(ii, jj) + self.dv[k];
                    self.v.set(ii, jj, x);
                }
            }
        }
        self.bnd.fill(g, &mut self.u, &mut self.v);
        let t_helmholtz = clock.elapsed().as_secs_f64();
        // Projection.
        poisson::divergence(g, &self.u, &self.v, &mut self.div);
        let rhs: Vec<f64> = self.div.iter().map(|d| -c * d).collect();
        let umax = self
            .u
            .d
            .iter()
            .chain(self.v.d.iter())
            .fold(0.0f64, |m, x| m.max(x.abs()));
        // Floor: a divergence of 1e-13 of the velocity scale over a cell is round-off.
        let atol_p =
            c * 1e-13 * umax.max(f64::MIN_POSITIVE) / g.hx.min(g.hy) * (g.cells() as f64).sqrt();
        self.stats[2] = self
            .mg_p
            .solve(&mut self.phi, &rhs, POISSON_RTOL, atol_p, MAX_ITER);
        if !self.stats[2].converged {
            return Err(self.not_converged("pressure Poisson", 2, POISSON_RTOL, cfl_before));
        }
        poisson::subtract_gradient(g, &self.phi, 1.0 / c, &mut self.u, &mut self.v);
        for ((p, phi), d) in self.p.iter_mut().zip(&self.phi).zip(&self.div) {
            *p += phi - nu * d;
        }
        self.bnd.fill(&self.grid, &mut self.u, &mut self.v);
        let t_all = clock.elapsed().as_secs_f64();
        self.timing[0] += t_explicit;
        self.timing[1] += t_helmholtz - t_explicit;
        self.timing[2] += t_all - t_helmholtz;
        self.steps += 1;
        self.time = self.steps as f64 * dt;
        let finite_u = self
            .u
            .d
            .iter()
            .chain(self.v.d.iter())
            .all(|x| x.is_finite());
        let finite_p = self.p.iter().all(|x| x.is_finite());
        if !finite_u || !finite_p {
            let what = if finite_u { "pressure" } else { "velocity" };
            return Err(self.blow_up(self.steps, what, cfl_before));
        }
        Ok(())
    }

    /// [`NsError::NonFinite`] for a blow-up found in `step`: the CFL number is the one of the
    /// first step above 1 if there was one, else `cfl_before` (this step's), and the suggested
    /// dt gives 0.4 for it.
    fn blow_up(&self, step: u64, what: &'static str, cfl_before: f64) -> NsError {
        let dt = self.cfg.dt;
        let (cfl_step, cfl) = self.cfl_exceeded.unwrap_or((step, cfl_before));
        NsError::NonFinite {
            step,
            time: step as f64 * dt,
            what,
            dt,
            cfl,
            cfl_step,
            suggested_dt: if cfl > 0.0 { 0.4 * dt / cfl } else { 0.5 * dt },
        }
    }

    /// The error of a linear solve that failed; a non-finite residual means the field blew up
    /// in this step, reported as [`NsError::NonFinite`] with the CFL number `cfl_before`.
    fn not_converged(
        &self,
        what: &'static str,
        s: usize,
        tolerance: f64,
        cfl_before: f64,
    ) -> NsError {
        let residual = self.stats[s].rel_residual;
        if !residual.is_finite() {
            return self.blow_up(
                self.steps + 1,
                match what {
                    "pressure Poisson" => "the pressure Poisson right-hand side",
                    "u Helmholtz" => "the u Helmholtz right-hand side",
                    _ => "the v Helmholtz right-hand side",
                },
                cfl_before,
            );
        }
        NsError::NotConverged {
            what,
            step: self.steps + 1,
            iterations: self.stats[s].iterations,
            residual,
            tolerance,
        }
    }

    /// Advances `n` steps (stops at the first error).
    pub fn advance(&mut self, n: u64) -> Result<(), NsError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Simulation time (steps × dt).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.grid.cells()
    }

    /// The configuration.
    pub fn config(&self) -> &NsConfig {
        &self.cfg
    }

    /// Solver statistics of the last step: `[u Helmholtz, v Helmholtz, pressure Poisson]`.
    pub fn last_solve_stats(&self) -> [SolveStats; 3] {
        self.stats
    }

    /// Cumulative wall time in seconds spent in the explicit part (advection, right-hand
    /// sides), the two velocity Helmholtz solves, and the projection (pressure Poisson solve
    /// and correction), over all steps so far.
    pub fn timings(&self) -> [f64; 3] {
        self.timing
    }

    /// Largest dt for an advective CFL number of 0.5 with the current field (∞ at rest); the
    /// scheme was found stable up to CFL ≈ 0.8 in the cavity.
    pub fn cfl_dt(&self) -> f64 {
        let c = self.cfl() / self.cfg.dt;
        if c > 0.0 {
            0.5 / c
        } else {
            f64::INFINITY
        }
    }

    /// Number of multigrid levels of the pressure solver.
    pub fn pressure_levels(&self) -> usize {
        self.mg_p.levels()
    }

    /// Velocity at `(x, y)`: bilinear interpolation of each staggered component (ghosts included,
    /// so on a wall it returns the wall velocity). Points outside are clamped to the domain
    /// (wrapped in periodic directions).
    pub fn velocity_at(&self, x: f64, y: f64) -> [f64; 2] {
        let g = &self.grid;
        let (lx, ly) = (g.hx * g.nx as f64, g.hy * g.ny as f64);
        let norm = |s: f64, s0: f64, l: f64, periodic: bool| -> f64 {
            let t = (s - s0) / l;
            if !t.is_finite() {
                0.0
            } else if periodic {
                t.rem_euclid(1.0)
            } else {
                t.clamp(0.0, 1.0)
            }
        };
        let tx = norm(x, g.x0, lx, g.periodic[0]) * g.nx as f64;
        let ty = norm(y, g.y0, ly, g.periodic[1]) * g.ny as f64;
        let cell = |t: f64, n: usize| (t.floor() as isize).clamp(0, n as isize - 1);
        let (ci, cj) = (cell(tx, g.nx), cell(ty, g.ny));
        // A point on the edge of an inactive cell belongs to an active neighbour sharing it.
        let on_line = |t: f64| (t - t.round()).abs() <= 1e-9 * t.abs().max(1.0);
        let (ox, oy) = (on_line(tx), on_line(ty));
        let candidates = [
            (ci, cj, true),
            (ci - 1, cj, ox),
            (ci, cj - 1, oy),
            (ci - 1, cj - 1, ox && oy),
        ];
        if !candidates
            .into_iter()
            .any(|(i, j, c)| c && g.cell_active(i, j))
        {
            return [0.0, 0.0];
        }
        // (X, Y) in index units of the array; lo/hi the admissible base index range.
        let interp =
            |a: &Array2, xi: f64, yi: f64, xr: (isize, isize), yr: (isize, isize)| -> f64 {
                let fi = (xi.floor() as isize).clamp(xr.0, xr.1);
                let fj = (yi.floor() as isize).clamp(yr.0, yr.1);
                let s = (xi - fi as f64).clamp(0.0, 1.0);
                let t = (yi - fj as f64).clamp(0.0, 1.0);
                (1.0 - s) * (1.0 - t) * a.at(fi, fj)
                    + s * (1.0 - t) * a.at(fi + 1, fj)
                    + (1.0 - s) * t * a.at(fi, fj + 1)
                    + s * t * a.at(fi + 1, fj + 1)
            };
        let (nx, ny) = (g.nx as isize, g.ny as isize);
        let u = interp(&self.u, tx, ty - 0.5, (0, nx - 1), (-1, ny - 1));
        let v = interp(&self.v, tx - 0.5, ty, (-1, nx - 1), (0, ny - 1));
        [u, v]
    }

    /// The uniform outward normal velocity added on the Coupled sides (all Dirichlet sides if
    /// none is Coupled) by the last boundary update so that the net boundary inflow is zero;
    /// equals net inflow / corrected length. 0 if none was needed.
    pub fn last_flux_correction(&self) -> f64 {
        self.bnd.correction()
    }

    /// Net inflow (area per time, per unit depth) of the boundary data as given, before the
    /// compatibility correction.
    pub fn last_net_inflow(&self) -> f64 {
        self.bnd.net_inflow()
    }

    /// Max |∇·u| over the cells (1/time).
    pub fn max_divergence(&self) -> f64 {
        poisson::max_divergence(&self.grid, &self.u, &self.v)
    }

    /// Cell-centred fields `(u, v, p, ω)`, each `j * nx + i`; ω = ∂v/∂x − ∂u/∂y averaged from the
    /// four cell corners, p the kinematic pressure with zero mean; all 0 on inactive cells.
    pub fn cell_fields(&self) -> [Vec<f64>; 4] {
        let g = &self.grid;
        let (nx, ny) = (g.nx, g.ny);
        let n = nx * ny;
        let (mut uc, mut vc, mut pc, mut wc) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let n_active = g.active.iter().filter(|&&a| a).count().max(1);
        let mean = self.p.iter().sum::<f64>() / n_active as f64;
        let corner = |i: isize, j: isize| -> f64 {
            (self.v.at(i, j) - self.v.at(i - 1, j)) / g.hx
                - (self.u.at(i, j) - self.u.at(i, j - 1)) / g.hy
        };
        for j in 0..ny {
            for i in 0..nx {
                let k = j * nx + i;
                if !g.active[k] {
                    continue;
                }
                let (ii, jj) = (i as isize, j as isize);
                uc[k] = 0.5 * (self.u.at(ii, jj) + self.u.at(ii + 1, jj));
                vc[k] = 0.5 * (self.v.at(ii, jj) + self.v.at(ii, jj + 1));
                pc[k] = self.p[k] - mean;
                wc[k] = 0.25
                    * (corner(ii, jj)
                        + corner(ii + 1, jj)
                        + corner(ii, jj + 1)
                        + corner(ii + 1, jj + 1));
            }
        }
        [uc, vc, pc, wc]
    }

    /// Writes cell-centred u, v, p and vorticity as legacy VTK structured points (ParaView).
    pub fn write_vtk(&self, path: &std::path::Path) -> std::io::Result<()> {
        let [u, v, p, w] = self.cell_fields();
        let g = &self.grid;
        crate::vtk::write_cell_fields(
            path,
            &format!("ns-solver t={} steps={}", self.time, self.steps),
            g.nx,
            g.ny,
            [g.x0, g.y0],
            [g.hx, g.hy],
            &[("u", &u), ("v", &v), ("p", &p), ("vorticity", &w)],
        )
    }
}
