//! Aggregation multigrid preconditioned conjugate gradients for 5-point operators.
//!
//! The operator acts on an `nx × ny` index grid (row-major, `p = j * nx + i`) of unknowns, each
//! flagged active or inactive:
//!
//! ```text
//! (A x)_p = (c m_p + bx_p + by_p) x_p + Σ_links w (x_p − x_q)
//! ```
//!
//! with `c` a shift (`3/(2 dt)` for the velocity Helmholtz problem, 0 for the pressure Poisson
//! problem), `m_p` the mass (cell count, 1 on the fine grid), `w` the link conductances between
//! neighbouring active unknowns (`ν/h²` or `1/h²`, units 1/time or 1/length²; a zero link means
//! no coupling: a Neumann wall, an inactive neighbour or the end of a non-periodic row), and
//! `bx`, `by` the conductances of links to known (Dirichlet) values in x and y. Inactive unknowns
//! carry the identity and stay zero, so a masked domain (e.g. an L-shaped cavity) is expressed by
//! flags and zero links only. With `c = 0` and no Dirichlet links the operator is singular with
//! the constants as null space (one connected active region assumed); the solver then projects
//! the right-hand side and iterates onto zero-mean vectors.
//!
//! Coarse grids aggregate 2×2 (or 2×1 / 1×2 under anisotropy) blocks of unknowns, odd sizes and
//! masks included. The coarse operator is the Galerkin product with piecewise-constant transfer,
//! with the link conductances of a direction coarsened by a factor r divided by r, which equals
//! re-discretisation on a uniform grid and removes the factor-of-two over-stiffness of plain
//! piecewise-constant Galerkin coarsening. The cycle is a symmetric V(2,2) with red–black
//! Gauss–Seidel, exact dense Cholesky on the coarsest grid, used as a preconditioner for CG.

use crate::par::{for_rows, max_rows, sum_rows, PAR_MIN_CELLS};
use rayon::prelude::*;

/// Coarsening stops once a level has at most this many unknowns; it is solved densely.
const COARSE_MAX: usize = 256;
/// Pre- and post-smoothing sweeps per level.
const SWEEPS: usize = 2;
/// A level whose diagonal exceeds this multiple of its off-diagonal row sum everywhere is
/// smoothed, not coarsened further (Helmholtz problems with small ν dt / h²): Gauss–Seidel
/// reduces its error by at least this factor per sweep.
const DOMINANT: f64 = 8.0;
/// Symmetric Gauss–Seidel sweeps on a diagonally dominant coarsest level.
const DOMINANT_SWEEPS: usize = 2;

/// A 5-point operator on an index grid (see the module documentation for the formula).
#[derive(Clone, Debug)]
pub struct Stencil {
    /// Unknowns in x.
    pub nx: usize,
    /// Unknowns in y.
    pub ny: usize,
    /// Periodic wrap in x and in y.
    pub periodic: [bool; 2],
    /// Nominal spacing in x and y (only used to pick the coarsening directions).
    pub h: [f64; 2],
    /// Active flag per unknown.
    pub active: Vec<bool>,
    /// Link conductance between `(i, j)` and `(i+1, j)` (wrapping when periodic).
    pub wx: Vec<f64>,
    /// Link conductance between `(i, j)` and `(i, j+1)` (wrapping when periodic).
    pub wy: Vec<f64>,
    /// Mass multiplying the shift `c`.
    pub mass: Vec<f64>,
    /// Conductance of x-direction links to Dirichlet values.
    pub bx: Vec<f64>,
    /// Conductance of y-direction links to Dirichlet values.
    pub by: Vec<f64>,
}

impl Stencil {
    /// All unknowns active, unit mass, no links.
    pub fn empty(nx: usize, ny: usize, periodic: [bool; 2], h: [f64; 2]) -> Self {
        let n = nx * ny;
        Self {
            nx,
            ny,
            periodic,
            h,
            active: vec![true; n],
            wx: vec![0.0; n],
            wy: vec![0.0; n],
            mass: vec![1.0; n],
            bx: vec![0.0; n],
            by: vec![0.0; n],
        }
    }

    /// The cell-centred Laplacian `−∇²` (links `1/h²`) with zero-flux (Neumann) non-periodic
    /// sides: the pressure operator of the MAC projection on a rectangle.
    pub fn neumann_laplacian(nx: usize, ny: usize, h: [f64; 2], periodic: [bool; 2]) -> Self {
        let mut s = Self::empty(nx, ny, periodic, h);
        s.wx.fill(1.0 / (h[0] * h[0]));
        s.wy.fill(1.0 / (h[1] * h[1]));
        s.sanitize();
        s
    }

    /// Removes links that do not exist: off the end of non-periodic rows/columns, self links
    /// (a single periodic row), links touching inactive unknowns; zeroes inactive coefficients.
    pub fn sanitize(&mut self) {
        let (nx, ny) = (self.nx, self.ny);
        for j in 0..ny {
            for i in 0..nx {
                let p = j * nx + i;
                let ie = if i + 1 == nx { 0 } else { i + 1 };
                let jn = if j + 1 == ny { 0 } else { j + 1 };
                let e = j * nx + ie;
                let n = jn * nx + i;
                if nx == 1
                    || (i + 1 == nx && !self.periodic[0])
                    || !self.active[p]
                    || !self.active[e]
                {
                    self.wx[p] = 0.0;
                }
                if ny == 1
                    || (j + 1 == ny && !self.periodic[1])
                    || !self.active[p]
                    || !self.active[n]
                {
                    self.wy[p] = 0.0;
                }
                if !self.active[p] {
                    self.mass[p] = 0.0;
                    self.bx[p] = 0.0;
                    self.by[p] = 0.0;
                }
            }
        }
    }

    /// min over active unknowns of diagonal / off-diagonal row sum (∞ without links).
    fn diag_dominance(&self, c: f64) -> f64 {
        let d = self.diagonal(c);
        let (nx, ny) = (self.nx, self.ny);
        let mut m = f64::INFINITY;
        for j in 0..ny {
            let js = if j == 0 { ny - 1 } else { j - 1 };
            for i in 0..nx {
                let p = j * nx + i;
                if !self.active[p] {
                    continue;
                }
                let iw = j * nx + if i == 0 { nx - 1 } else { i - 1 };
                let off = self.wx[p] + self.wx[iw] + self.wy[p] + self.wy[js * nx + i];
                if off > 0.0 {
                    m = m.min(d[p] / off);
                }
            }
        }
        m
    }

    fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// True if the operator without shift has the constants in its null space.
    fn pure_neumann(&self) -> bool {
        self.bx.iter().chain(self.by.iter()).all(|&b| b == 0.0)
    }

    /// Diagonal for shift `c`; 0 on inactive unknowns.
    fn diagonal(&self, c: f64) -> Vec<f64> {
        let (nx, ny) = (self.nx, self.ny);
        let mut d = vec![0.0; self.len()];
        for j in 0..ny {
            let js = if j == 0 { ny - 1 } else { j - 1 };
            for i in 0..nx {
                let iw = if i == 0 { nx - 1 } else { i - 1 };
                let p = j * nx + i;
                d[p] = if self.active[p] {
                    c * self.mass[p]
                        + self.bx[p]
                        + self.by[p]
                        + self.wx[p]
                        + self.wx[j * nx + iw]
                        + self.wy[p]
                        + self.wy[js * nx + i]
                } else {
                    0.0
                };
            }
        }
        d
    }

    /// Aggregates into a coarser stencil; returns it with the fine→coarse index maps in x and y
    /// and whether y was coarsened. `None` if the grid is a single unknown.
    fn coarsen(&self) -> Option<(Stencil, Vec<usize>, Vec<usize>, bool)> {
        let (nx, ny) = (self.nx, self.ny);
        let can = [nx > 1, ny > 1];
        if !can[0] && !can[1] {
            return None;
        }
        let cx = can[0] && (!can[1] || self.h[0] <= 1.5 * self.h[1]);
        let cy = can[1] && (!can[0] || self.h[1] <= 1.5 * self.h[0]);
        let ncx = if cx { nx.div_ceil(2) } else { nx };
        let ncy = if cy { ny.div_ceil(2) } else { ny };
        let ax: Vec<usize> = (0..nx).map(|i| if cx { i / 2 } else { i }).collect();
        let ay: Vec<usize> = (0..ny).map(|j| if cy { j / 2 } else { j }).collect();
        let rx = if cx { 2.0 } else { 1.0 };
        let ry = if cy { 2.0 } else { 1.0 };
        let mut c = Stencil::empty(ncx, ncy, self.periodic, [self.h[0] * rx, self.h[1] * ry]);
        c.active.fill(false);
        c.mass.fill(0.0);
        for j in 0..ny {
            let jn = if j + 1 == ny { 0 } else { j + 1 };
            for i in 0..nx {
                let p = j * nx + i;
                if !self.active[p] {
                    continue;
                }
                let ie = if i + 1 == nx { 0 } else { i + 1 };
                let q = ay[j] * ncx + ax[i];
                c.active[q] = true;
                c.mass[q] += self.mass[p];
                c.bx[q] += self.bx[p] / rx;
                c.by[q] += self.by[p] / ry;
                if self.wx[p] != 0.0 && ax[ie] != ax[i] {
                    c.wx[q] += self.wx[p] / rx;
                }
                if self.wy[p] != 0.0 && ay[jn] != ay[j] {
                    c.wy[q] += self.wy[p] / ry;
                }
            }
        }
        Some((c, ax, ay, cy))
    }
}

/// Outcome of a [`Multigrid::solve`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolveStats {
    /// CG iterations done.
    pub iterations: usize,
    /// Final ‖b − A x‖₂ / ‖b‖₂ (0 for a zero right-hand side).
    pub rel_residual: f64,
    /// Whether the requested tolerance was reached.
    pub converged: bool,
}

struct Level {
    st: Stencil,
    diag: Vec<f64>,
    inv_diag: Vec<f64>,
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
    /// Map of this level's x/y index to the next coarser level's (empty on the coarsest).
    ax: Vec<usize>,
    ay: Vec<usize>,
    cy: bool,
}

/// Dense Cholesky factor of the coarsest operator (over its active unknowns).
struct Dense {
    idx: Vec<usize>,
    l: Vec<f64>,
    n: usize,
}

impl Dense {
    fn new(st: &Stencil, diag: &[f64], regularise: bool) -> Self {
        let idx: Vec<usize> = (0..st.len()).filter(|&p| st.active[p]).collect();
        let n = idx.len();
        let mut pos = vec![usize::MAX; st.len()];
        for (k, &p) in idx.iter().enumerate() {
            pos[p] = k;
        }
        let mut a = vec![0.0; n * n];
        let (nx, ny) = (st.nx, st.ny);
        for (k, &p) in idx.iter().enumerate() {
            a[k * n + k] += diag[p];
            let (i, j) = (p % nx, p / nx);
            let e = j * nx + if i + 1 == nx { 0 } else { i + 1 };
            let nn = (if j + 1 == ny { 0 } else { j + 1 }) * nx + i;
            for (q, w) in [(e, st.wx[p]), (nn, st.wy[p])] {
                if w != 0.0 && pos[q] != usize::MAX {
                    let m = pos[q];
                    a[k * n + m] -= w;
                    a[m * n + k] -= w;
                }
            }
        }
        let dmax = (0..n)
            .map(|k| a[k * n + k])
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        if regularise && n > 0 {
            // A + ε 1 1ᵀ: for a consistent b (Σ b = 0) the solution is the zero-mean one.
            let eps = dmax / n as f64;
            a.iter_mut().for_each(|v| *v += eps);
        }
        // In-place Cholesky (lower triangle).
        for k in 0..n {
            let mut d = a[k * n + k];
            for m in 0..k {
                d -= a[k * n + m] * a[k * n + m];
            }
            let d = if d > 1e-14 * dmax {
                d.sqrt()
            } else {
                (1e-14 * dmax).sqrt()
            };
            a[k * n + k] = d;
            for r in (k + 1)..n {
                let mut s = a[r * n + k];
                for m in 0..k {
                    s -= a[r * n + m] * a[k * n + m];
                }
                a[r * n + k] = s / d;
            }
        }
        Self { idx, l: a, n }
    }

    fn solve(&self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        let mut y: Vec<f64> = self.idx.iter().map(|&p| b[p]).collect();
        for k in 0..n {
            let row = &self.l[k * n..k * n + k];
            let s: f64 = row.iter().zip(&y[..k]).map(|(l, y)| l * y).sum();
            y[k] = (y[k] - s) / self.l[k * n + k];
        }
        for k in (0..n).rev() {
            let s: f64 = ((k + 1)..n).map(|m| self.l[m * n + k] * y[m]).sum();
            y[k] = (y[k] - s) / self.l[k * n + k];
        }
        x.fill(0.0);
        for (k, &p) in self.idx.iter().enumerate() {
            x[p] = y[k];
        }
    }
}

/// `y = A x` on one level (inactive unknowns have zero diagonal and links, so give 0).
fn apply(st: &Stencil, diag: &[f64], x: &[f64], y: &mut [f64]) {
    let (nx, ny) = (st.nx, st.ny);
    for_rows(y, nx, |j, row| {
        let js = if j == 0 { ny - 1 } else { j - 1 };
        let jn = if j + 1 == ny { 0 } else { j + 1 };
        let (r0, rs, rn) = (j * nx, js * nx, jn * nx);
        let cell = |i: usize, iw: usize, ie: usize| -> f64 {
            let p = r0 + i;
            diag[p] * x[p]
                - st.wx[p] * x[r0 + ie]
                - st.wx[r0 + iw] * x[r0 + iw]
                - st.wy[p] * x[rn + i]
                - st.wy[rs + i] * x[rs + i]
        };
        if nx == 1 {
            row[0] = cell(0, 0, 0);
            return;
        }
        row[0] = cell(0, nx - 1, 1);
        for (i, out) in row.iter_mut().enumerate().take(nx - 1).skip(1) {
            *out = cell(i, i - 1, i + 1);
        }
        row[nx - 1] = cell(nx - 1, nx - 2, 0);
    });
}

/// Raw pointer to the unknowns shared by the rows of one red–black half-sweep.
#[derive(Clone, Copy)]
struct SharedUnknowns(*mut f64);
// SAFETY: see `smooth_color`: concurrent rows write disjoint cells and never read a cell that
// another row writes in the same half-sweep.
unsafe impl Send for SharedUnknowns {}
unsafe impl Sync for SharedUnknowns {}

/// One red (`color = 0`) or black half-sweep of Gauss–Seidel, in place. Inactive unknowns have
/// `inv_diag = 0` and stay 0.
fn smooth_color(st: &Stencil, inv_diag: &[f64], x: &mut [f64], b: &[f64], color: usize) {
    let (nx, ny) = (st.nx, st.ny);
    let n = nx * ny;
    assert!(
        x.len() == n && b.len() == n && inv_diag.len() == n && st.wx.len() == n && st.wy.len() == n
    );
    let ptr = SharedUnknowns(x.as_mut_ptr());
    let row = move |j: usize| {
        let ptr = ptr;
        let js = if j == 0 { ny - 1 } else { j - 1 };
        let jn = if j + 1 == ny { 0 } else { j + 1 };
        let (r0, rs, rn) = (j * nx, js * nx, jn * nx);
        // SAFETY: all indices are < n (asserted lengths, wrapped neighbours). Row j writes only
        // its cells of `color`; it reads cells of the other colour in rows j, j±1 (a 5-point
        // neighbour has the other colour except across an odd periodic wrap, which is handled
        // below: across x the wrap stays within the row; across y the sweep is sequential).
        let get = |k: usize| unsafe { *ptr.0.add(k) };
        let mut i = (j + color) & 1;
        while i < nx {
            let p = r0 + i;
            let iw = if i == 0 { nx - 1 } else { i - 1 };
            let ie = if i + 1 == nx { 0 } else { i + 1 };
            let v = (b[p]
                + st.wx[p] * get(r0 + ie)
                + st.wx[r0 + iw] * get(r0 + iw)
                + st.wy[p] * get(rn + i)
                + st.wy[rs + i] * get(rs + i))
                * inv_diag[p];
            unsafe { *ptr.0.add(p) = v };
            i += 2;
        }
    };
    let race_free = !(st.periodic[1] && ny % 2 == 1 && ny > 1);
    if n >= PAR_MIN_CELLS && race_free {
        (0..ny).into_par_iter().for_each(row);
    } else {
        (0..ny).for_each(row);
    }
}

/// 1/d, with 0 for d = 0 (inactive unknowns).
fn inverse(d: &[f64]) -> Vec<f64> {
    d.iter()
        .map(|&d| if d == 0.0 { 0.0 } else { 1.0 / d })
        .collect()
}

fn dot(a: &[f64], b: &[f64], w: usize) -> f64 {
    let rows = a.len() / w.max(1);
    sum_rows(rows, a.len(), |j| {
        let r = j * w..(j + 1) * w;
        a[r.clone()].iter().zip(&b[r]).map(|(x, y)| x * y).sum()
    })
}

/// Multigrid hierarchy plus CG work vectors for one operator.
pub struct Multigrid {
    levels: Vec<Level>,
    /// Dense factor of the coarsest level; `None` when that level is diagonally dominant and
    /// is smoothed instead.
    coarse: Option<Dense>,
    shift: f64,
    singular: bool,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
}

impl Multigrid {
    /// Builds the hierarchy of `fine` with shift `c ≥ 0` (see the module documentation).
    pub fn new(mut fine: Stencil, shift: f64) -> Self {
        fine.sanitize();
        let singular = shift == 0.0 && fine.pure_neumann();
        let n0 = fine.len();
        let mut sts = vec![(fine, Vec::new(), Vec::new(), false)];
        loop {
            let last = &sts[sts.len() - 1].0;
            let n_active = last.active.iter().filter(|&&a| a).count();
            if n_active <= COARSE_MAX || last.diag_dominance(shift) >= DOMINANT {
                break;
            }
            match last.coarsen() {
                Some((c, ax, ay, cy)) => {
                    let k = sts.len() - 1;
                    sts[k].1 = ax;
                    sts[k].2 = ay;
                    sts[k].3 = cy;
                    sts.push((c, Vec::new(), Vec::new(), false));
                }
                None => break,
            }
        }
        let levels: Vec<Level> = sts
            .into_iter()
            .map(|(st, ax, ay, cy)| {
                let diag = st.diagonal(shift);
                let inv_diag = inverse(&diag);
                let n = st.len();
                Level {
                    st,
                    diag,
                    inv_diag,
                    x: vec![0.0; n],
                    b: vec![0.0; n],
                    r: vec![0.0; n],
                    ax,
                    ay,
                    cy,
                }
            })
            .collect();
        let coarse = Self::coarse_solver(&levels[levels.len() - 1], shift, singular);
        Self {
            levels,
            coarse,
            shift,
            singular,
            r: vec![0.0; n0],
            z: vec![0.0; n0],
            p: vec![0.0; n0],
            q: vec![0.0; n0],
        }
    }

    /// Changes the shift `c` (e.g. when the time step or the BDF order changes).
    pub fn set_shift(&mut self, shift: f64) {
        if shift == self.shift {
            return;
        }
        let last = &self.levels[self.levels.len() - 1];
        let n_active = last.st.active.iter().filter(|&&a| a).count();
        if n_active > COARSE_MAX && last.st.diag_dominance(shift) < DOMINANT {
            // The hierarchy was cut short for a larger shift: rebuild it.
            *self = Multigrid::new(self.levels[0].st.clone(), shift);
            return;
        }
        self.shift = shift;
        self.singular = shift == 0.0 && self.levels[0].st.pure_neumann();
        for l in &mut self.levels {
            l.diag = l.st.diagonal(shift);
            l.inv_diag = inverse(&l.diag);
        }
        self.coarse =
            Self::coarse_solver(&self.levels[self.levels.len() - 1], shift, self.singular);
    }

    fn coarse_solver(last: &Level, shift: f64, singular: bool) -> Option<Dense> {
        let n_active = last.st.active.iter().filter(|&&a| a).count();
        if n_active > COARSE_MAX && last.st.diag_dominance(shift) >= DOMINANT {
            None
        } else {
            Some(Dense::new(&last.st, &last.diag, singular))
        }
    }

    /// Number of grid levels (fine grid included).
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// Whether the operator is singular (constants in the null space).
    pub fn singular(&self) -> bool {
        self.singular
    }

    /// The fine-grid stencil.
    pub fn stencil(&self) -> &Stencil {
        &self.levels[0].st
    }

    /// `y = A x` on the fine grid.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        let l = &self.levels[0];
        apply(&l.st, &l.diag, x, y);
    }

    /// Subtracts the mean over active unknowns (no-op for a non-singular operator).
    fn project(&self, v: &mut [f64]) {
        if !self.singular {
            return;
        }
        let st = &self.levels[0].st;
        let (mut s, mut n) = (0.0, 0usize);
        for (x, &a) in v.iter().zip(&st.active) {
            if a {
                s += *x;
                n += 1;
            }
        }
        if n == 0 {
            return;
        }
        let m = s / n as f64;
        for (x, &a) in v.iter_mut().zip(&st.active) {
            if a {
                *x -= m;
            }
        }
    }

    /// One V-cycle on level `l` for `A x_l = b_l`, starting from `x_l = 0`.
    fn vcycle(&mut self, l: usize) {
        if l + 1 == self.levels.len() {
            let lv = &mut self.levels[l];
            match &self.coarse {
                Some(d) => d.solve(&lv.b, &mut lv.x),
                None => {
                    lv.x.fill(0.0);
                    for _ in 0..DOMINANT_SWEEPS {
                        for color in [0, 1, 1, 0] {
                            smooth_color(&lv.st, &lv.inv_diag, &mut lv.x, &lv.b, color);
                        }
                    }
                }
            }
            return;
        }
        {
            let lv = &mut self.levels[l];
            lv.x.fill(0.0);
            for _ in 0..SWEEPS {
                for color in [0, 1] {
                    smooth_color(&lv.st, &lv.inv_diag, &mut lv.x, &lv.b, color);
                }
            }
            apply(&lv.st, &lv.diag, &lv.x, &mut lv.r);
            for (r, b) in lv.r.iter_mut().zip(&lv.b) {
                *r = b - *r;
            }
        }
        {
            let (f, c) = self.levels.split_at_mut(l + 1);
            let (f, c) = (&f[l], &mut c[0]);
            let (nx, ny, ncx) = (f.st.nx, f.st.ny, c.st.nx);
            let cy = f.cy;
            let ax = &f.ax;
            let r = &f.r;
            for_rows(&mut c.b, ncx, |jc, row| {
                row.fill(0.0);
                let j0 = if cy { 2 * jc } else { jc };
                let j1 = if cy { (2 * jc + 1).min(ny - 1) } else { jc };
                for j in j0..=j1 {
                    for i in 0..nx {
                        row[ax[i]] += r[j * nx + i];
                    }
                }
            });
        }
        self.vcycle(l + 1);
        {
            let (f, c) = self.levels.split_at_mut(l + 1);
            let (f, c) = (&mut f[l], &c[0]);
            let (nx, ncx) = (f.st.nx, c.st.nx);
            let (ax, ay, xc) = (&f.ax, &f.ay, &c.x);
            let active = &f.st.active;
            for_rows(&mut f.x, nx, |j, row| {
                let rc = ay[j] * ncx;
                for (i, x) in row.iter_mut().enumerate() {
                    if active[j * nx + i] {
                        *x += xc[rc + ax[i]];
                    }
                }
            });
            for _ in 0..SWEEPS {
                for color in [1, 0] {
                    smooth_color(&f.st, &f.inv_diag, &mut f.x, &f.b, color);
                }
            }
        }
    }

    /// Applies the V-cycle preconditioner: `z ≈ A⁻¹ r`.
    pub fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
        self.levels[0].b.copy_from_slice(r);
        self.vcycle(0);
        z.copy_from_slice(&self.levels[0].x);
        self.project(z);
    }

    /// Solves `A x = b` by multigrid-preconditioned CG from the initial guess in `x`, to
    /// `‖b − A x‖₂ ≤ max(rtol ‖b‖₂, atol)` (b projected onto the range if the operator is
    /// singular). `x` and `b` have one entry per unknown (`nx * ny`, row-major); inactive
    /// entries of `x` are set to 0.
    pub fn solve(
        &mut self,
        x: &mut [f64],
        b: &[f64],
        rtol: f64,
        atol: f64,
        max_iter: usize,
    ) -> SolveStats {
        let w = self.levels[0].st.nx;
        let mut r = std::mem::take(&mut self.r);
        let mut z = std::mem::take(&mut self.z);
        let mut p = std::mem::take(&mut self.p);
        let mut q = std::mem::take(&mut self.q);
        r.copy_from_slice(b);
        self.project(&mut r);
        let bn = dot(&r, &r, w).sqrt();
        let mut stats = SolveStats {
            iterations: 0,
            rel_residual: 0.0,
            converged: true,
        };
        if bn == 0.0 || !bn.is_finite() {
            x.fill(0.0);
            stats.converged = bn == 0.0;
            stats.rel_residual = if bn == 0.0 { 0.0 } else { f64::NAN };
        } else {
            let active = &self.levels[0].st.active;
            for (xi, &a) in x.iter_mut().zip(active) {
                if !a {
                    *xi = 0.0;
                }
            }
            self.apply(x, &mut q);
            for (ri, qi) in r.iter_mut().zip(&q) {
                *ri -= qi;
            }
            self.project(&mut r);
            let tol = (rtol * bn).max(atol);
            let mut rn = dot(&r, &r, w).sqrt();
            if rn > tol {
                self.precondition(&r, &mut z);
                p.copy_from_slice(&z);
                let mut rz = dot(&r, &z, w);
                while stats.iterations < max_iter {
                    self.apply(&p, &mut q);
                    let pq = dot(&p, &q, w);
                    if pq <= 0.0 || !pq.is_finite() {
                        break;
                    }
                    let alpha = rz / pq;
                    for ((xi, pi), (ri, qi)) in x.iter_mut().zip(&p).zip(r.iter_mut().zip(&q)) {
                        *xi += alpha * pi;
                        *ri -= alpha * qi;
                    }
                    stats.iterations += 1;
                    rn = dot(&r, &r, w).sqrt();
                    if rn <= tol || !rn.is_finite() {
                        break;
                    }
                    self.precondition(&r, &mut z);
                    let rz_new = dot(&r, &z, w);
                    let beta = rz_new / rz;
                    rz = rz_new;
                    for (pi, zi) in p.iter_mut().zip(&z) {
                        *pi = zi + beta * *pi;
                    }
                }
            }
            self.project(x);
            stats.rel_residual = rn / bn;
            stats.converged = rn <= tol;
        }
        self.r = r;
        self.z = z;
        self.p = p;
        self.q = q;
        stats
    }

    /// Max-norm of `b − A x` (for diagnostics and tests).
    pub fn residual_max(&self, x: &[f64], b: &[f64]) -> f64 {
        let st = &self.levels[0].st;
        let mut y = vec![0.0; st.len()];
        self.apply(x, &mut y);
        let nx = st.nx;
        max_rows(st.ny, st.len(), |j| {
            (0..nx)
                .map(|i| (b[j * nx + i] - y[j * nx + i]).abs())
                .fold(0.0, f64::max)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    fn random_rhs(st: &Stencil, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..st.len())
            .map(|p| if st.active[p] { rng(&mut s) } else { 0.0 })
            .collect()
    }

    /// The V-cycle alone must reduce the error by a mesh-independent factor, and PCG must reach
    /// 1e-10 in a small, nearly mesh-independent number of iterations.
    #[test]
    fn poisson_residual_reduction_is_mesh_independent() {
        let mut iters = Vec::new();
        for n in [32usize, 64, 128] {
            let h = 1.0 / n as f64;
            let st = Stencil::neumann_laplacian(n, n, [h, h], [false, false]);
            let mut mg = Multigrid::new(st, 0.0);
            assert!(mg.singular());
            let b = random_rhs(mg.stencil(), 7);
            let mut x = vec![0.0; n * n];
            let s = mg.solve(&mut x, &b, 1e-10, 0.0, 100);
            assert!(s.converged, "{s:?}");
            println!("poisson {n}^2: {} levels, {s:?}", mg.levels());
            iters.push(s.iterations);
            // residual of the projected right-hand side
            let mut bp = b.clone();
            mg.project(&mut bp);
            let bmax = bp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(mg.residual_max(&x, &bp) < 1e-8 * bmax * (n as f64));
        }
        assert!(iters.iter().all(|&k| k <= 20), "iterations {iters:?}");
        assert!(
            iters[2] <= iters[0] + 6,
            "iterations grow with the mesh: {iters:?}"
        );
    }

    /// For a singular (pure Neumann / periodic) operator the constant is in the null space: the
    /// solution of a consistent system is returned with zero mean, an added constant in the
    /// right-hand side is ignored (projected out) and A·1 = 0.
    #[test]
    fn null_space_is_handled() {
        for periodic in [[false, false], [true, false], [true, true]] {
            let (nx, ny) = (24, 40);
            let st = Stencil::neumann_laplacian(nx, ny, [1.0 / 24.0, 1.0 / 40.0], periodic);
            let mut mg = Multigrid::new(st, 0.0);
            let ones = vec![1.0; nx * ny];
            let mut y = vec![0.0; nx * ny];
            mg.apply(&ones, &mut y);
            assert!(
                y.iter().all(|v| v.abs() < 1e-9),
                "A·1 != 0 for {periodic:?}"
            );
            let b = random_rhs(mg.stencil(), 3);
            let b2: Vec<f64> = b.iter().map(|v| v + 5.0).collect();
            let (mut x1, mut x2) = (vec![0.0; nx * ny], vec![0.0; nx * ny]);
            assert!(mg.solve(&mut x1, &b, 1e-11, 0.0, 100).converged);
            assert!(mg.solve(&mut x2, &b2, 1e-11, 0.0, 100).converged);
            let mean: f64 = x1.iter().sum::<f64>() / (nx * ny) as f64;
            assert!(mean.abs() < 1e-12);
            let d = x1
                .iter()
                .zip(&x2)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            let xm = x1.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(d < 1e-8 * xm, "shifted rhs changed the solution by {d}");
        }
    }

    /// A masked (L-shaped) domain: inactive cells stay zero and the solver converges as fast.
    #[test]
    fn l_shaped_mask_converges() {
        let n = 64;
        let h = 1.0 / n as f64;
        let mut st = Stencil::neumann_laplacian(n, n, [h, h], [false, false]);
        for j in 40..n {
            for i in 40..n {
                st.active[j * n + i] = false;
            }
        }
        st.wx.fill(1.0 / (h * h));
        st.wy.fill(1.0 / (h * h));
        st.sanitize();
        let mut mg = Multigrid::new(st, 0.0);
        let b = random_rhs(mg.stencil(), 11);
        let mut x = vec![0.0; n * n];
        let s = mg.solve(&mut x, &b, 1e-10, 0.0, 100);
        assert!(s.converged && s.iterations <= 25, "{s:?}");
        for j in 40..n {
            for i in 40..n {
                assert_eq!(x[j * n + i], 0.0);
            }
        }
    }

    /// Helmholtz operator (shift and Dirichlet links, anisotropic cells, odd sizes) against a
    /// manufactured solution: A x_exact = b must be recovered.
    #[test]
    fn helmholtz_recovers_manufactured_solution() {
        let (nx, ny) = (37, 150);
        let h = [1.0 / nx as f64, 0.3 / ny as f64];
        let mut st = Stencil::empty(nx, ny, [true, false], h);
        st.wx.fill(1.0 / (h[0] * h[0]));
        st.wy.fill(1.0 / (h[1] * h[1]));
        for i in 0..nx {
            st.by[i] = 2.0 / (h[1] * h[1]);
            st.by[(ny - 1) * nx + i] = 2.0 / (h[1] * h[1]);
        }
        for shift in [1e-3, 10.0, 1e5] {
            let mut mg = Multigrid::new(st.clone(), shift);
            let xe = random_rhs(mg.stencil(), 5);
            let mut b = vec![0.0; nx * ny];
            mg.apply(&xe, &mut b);
            let mut x = vec![0.0; nx * ny];
            let s = mg.solve(&mut x, &b, 1e-12, 0.0, 200);
            println!("helmholtz shift {shift}: {} levels, {s:?}", mg.levels());
            assert!(s.converged && s.iterations <= 30, "shift {shift}: {s:?}");
            let e = x
                .iter()
                .zip(&xe)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(e < 1e-8, "shift {shift}: error {e}");
        }
    }
}
