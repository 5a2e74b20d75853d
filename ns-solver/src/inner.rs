//! The Dirichlet edges of a rectangle cut out of the domain (an L-shaped or notched cavity, an
//! obstacle): its cells are inactive, and its edges that lie inside the domain carry a given
//! velocity the way the sides do: the normal component at the edge's faces, the tangential one
//! through ghosts `u_ghost = 2 u_edge − u_inside` (second order, the edge value exactly on the
//! edge). Edges are named by the rectangle's own sides: `Left` is its edge x = x0, where the
//! fluid lies at x < x0 (outward normal of the fluid +x).

use crate::grid::{Array2, Grid};
use crate::side_kind::SideKind;
use crate::side_line::SideLine;
use proto::Side;

/// The excluded rectangle of cells `[i0, i1) × [j0, j1)` and the data of its edges.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Inner {
    cells: [usize; 4],
    kind: SideKind,
    present: [bool; 4],
    /// Tangential velocity at the edge's grid-line points (as given).
    tan: [Vec<f64>; 4],
    /// Normal velocity (u on Left/Right, v on Bottom/Top, signed along +x / +y) at the edge's
    /// faces, as given.
    nrm: [Vec<f64>; 4],
    /// Normal velocity after the flux compatibility correction.
    nrm_corr: [Vec<f64>; 4],
}

impl Inner {
    /// The rectangle of cells `[i0, i1) × [j0, j1)` (`cells = [i0, i1, j0, j1]`, inside the grid,
    /// at least two cells each way), its edges of `kind` (`Wall` or `Coupled`) at rest.
    pub fn new(grid: &Grid, cells: [usize; 4], kind: SideKind) -> Self {
        let [i0, i1, j0, j1] = cells;
        let present = [i0 > 0, i1 < grid.nx, j0 > 0, j1 < grid.ny];
        let along = |s: Side| {
            if s.normal_axis() == 0 {
                j1 - j0
            } else {
                i1 - i0
            }
        };
        let tan = Side::ALL.map(|s| vec![0.0; along(s) + 1]);
        let nrm = Side::ALL.map(|s| vec![0.0; along(s)]);
        Self {
            cells,
            kind,
            present,
            tan,
            nrm_corr: nrm.clone(),
            nrm,
        }
    }

    /// `[i0, i1, j0, j1]`: the inactive cells `[i0, i1) × [j0, j1)`.
    pub fn cells(&self) -> [usize; 4] {
        self.cells
    }

    /// Kind of the edges (`Wall` or `Coupled`).
    pub fn kind(&self) -> SideKind {
        self.kind
    }

    /// Whether the rectangle's edge `edge` lies inside the domain (and so carries data); an
    /// edge on a side of the domain is part of that side.
    pub fn has_edge(&self, edge: Side) -> bool {
        self.present[edge.index()]
    }

    /// The coordinate of edge `edge` (x for Left/Right, y for Bottom/Top).
    pub fn edge_coord(&self, grid: &Grid, edge: Side) -> f64 {
        let [i0, i1, j0, j1] = self.cells;
        match edge {
            Side::Left => grid.xf(i0 as isize),
            Side::Right => grid.xf(i1 as isize),
            Side::Bottom => grid.yf(j0 as isize),
            Side::Top => grid.yf(j1 as isize),
        }
    }

    fn check(&self, edge: Side) -> Result<(), String> {
        if self.present[edge.index()] {
            Ok(())
        } else {
            Err(format!(
                "the excluded rectangle's {edge} edge lies on a side of the domain and takes no \
                 data of its own; set that side instead (edges inside the domain: {})",
                Side::ALL
                    .iter()
                    .filter(|s| self.present[s.index()])
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        }
    }

    /// Uniform velocity `(u, v)` on edge `edge`.
    pub fn set_uniform(&mut self, edge: Side, u: f64, v: f64) -> Result<(), String> {
        self.check(edge)?;
        if !u.is_finite() || !v.is_finite() {
            return Err(format!(
                "velocity ({u}, {v}) is not finite; pass finite values"
            ));
        }
        let (t, n) = edge.tangential_normal(u, v);
        self.tan[edge.index()].fill(t);
        self.nrm[edge.index()].fill(n);
        Ok(())
    }

    /// Edge data from point samples `[x, y, u, v]` on the edge (see
    /// [`crate::NsSolver::set_side_samples`]).
    pub fn set_samples(
        &mut self,
        grid: &Grid,
        edge: Side,
        samples: &[[f64; 4]],
    ) -> Result<(), String> {
        self.check(edge)?;
        let (lx, ly) = (grid.hx * grid.nx as f64, grid.hy * grid.ny as f64);
        let line = SideLine {
            vertical: edge.normal_axis() == 0,
            at: self.edge_coord(grid, edge),
            tol: 1e-6 * lx.max(ly),
        };
        let first = if edge.normal_axis() == 0 {
            self.cells[2]
        } else {
            self.cells[0]
        };
        let e = edge.index();
        line.interpolate(grid, samples, first, &mut self.tan[e], &mut self.nrm[e])
    }

    /// Sign of the fluid's outward normal on edge `edge` along its normal axis: the fluid lies
    /// outside the rectangle.
    fn fluid_outward(edge: Side) -> f64 {
        -edge.outward_sign()
    }

    fn ds(grid: &Grid, edge: Side) -> f64 {
        if edge.normal_axis() == 0 {
            grid.hy
        } else {
            grid.hx
        }
    }

    /// Net inflow into the fluid (area per time per unit depth) through the edges of the data
    /// as given, and the gross flux |u_n| ds.
    pub fn net_inflow(&self, grid: &Grid) -> (f64, f64) {
        let (mut q, mut gross) = (0.0, 0.0);
        for e in Side::ALL.into_iter().filter(|e| self.present[e.index()]) {
            let ds = Self::ds(grid, e);
            for &n in &self.nrm[e.index()] {
                q -= Self::fluid_outward(e) * n * ds;
                gross += (n * ds).abs();
            }
        }
        (q, gross)
    }

    /// Total length of the edges inside the domain.
    pub fn normal_length(&self, grid: &Grid) -> f64 {
        Side::ALL
            .into_iter()
            .filter(|e| self.present[e.index()])
            .map(|e| Self::ds(grid, e) * self.nrm[e.index()].len() as f64)
            .sum()
    }

    /// Adds the uniform outward (out of the fluid) normal velocity `add` to the edges' data.
    pub fn correct(&mut self, add: f64) {
        for e in Side::ALL {
            let a = Self::fluid_outward(e) * add;
            let i = e.index();
            for (c, n) in self.nrm_corr[i].iter_mut().zip(&self.nrm[i]) {
                *c = n + a;
            }
        }
    }

    /// Writes the edges' normal values into their faces and the tangential ghosts inside the
    /// rectangle (after the mask's walls at rest were filled).
    pub fn fill(&self, u: &mut Array2, v: &mut Array2) {
        let [i0, i1, j0, j1] = self.cells.map(|c| c as isize);
        let [l, r, b, t] = [Side::Left, Side::Right, Side::Bottom, Side::Top].map(|s| s.index());
        if self.present[l] {
            for j in j0..j1 {
                u.set(i0, j, self.nrm_corr[l][(j - j0) as usize]);
            }
            for j in j0 + 1..j1 {
                v.set(
                    i0,
                    j,
                    2.0 * self.tan[l][(j - j0) as usize] - v.at(i0 - 1, j),
                );
            }
        }
        if self.present[r] {
            for j in j0..j1 {
                u.set(i1, j, self.nrm_corr[r][(j - j0) as usize]);
            }
            for j in j0 + 1..j1 {
                v.set(
                    i1 - 1,
                    j,
                    2.0 * self.tan[r][(j - j0) as usize] - v.at(i1, j),
                );
            }
        }
        if self.present[b] {
            for i in i0..i1 {
                v.set(i, j0, self.nrm_corr[b][(i - i0) as usize]);
            }
            for i in i0 + 1..i1 {
                u.set(
                    i,
                    j0,
                    2.0 * self.tan[b][(i - i0) as usize] - u.at(i, j0 - 1),
                );
            }
        }
        if self.present[t] {
            for i in i0..i1 {
                v.set(i, j1, self.nrm_corr[t][(i - i0) as usize]);
            }
            for i in i0 + 1..i1 {
                u.set(
                    i,
                    j1 - 1,
                    2.0 * self.tan[t][(i - i0) as usize] - u.at(i, j1),
                );
            }
        }
    }
}
