//! The staggered (MAC) grid and the padded arrays that hold the fields on it.
//!
//! `nx × ny` cells of size `hx × hy` cover `[x0, x1] × [y0, y1]`. Pressure lives at cell centres
//! `(x0 + (i+½) hx, y0 + (j+½) hy)`, the x-velocity `u` at vertical faces `(x0 + i hx, y-centre j)`
//! (`i = 0..=nx`), the y-velocity `v` at horizontal faces `(x-centre i, y0 + j hy)`
//! (`j = 0..=ny`). Each velocity array carries one layer of ghost values around the faces so the
//! stencils need no special cases; ghosts are filled from the boundary data or periodic images.
//! Each cell has an active flag (all active on a rectangle, masks set by
//! [`crate::NsSolver::set_inactive`]); operators are written over active cells and faces so a
//! masked domain only changes flags.

/// Geometry of the MAC grid.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    /// Lower-left corner.
    pub x0: f64,
    /// Lower-left corner.
    pub y0: f64,
    /// Cell width.
    pub hx: f64,
    /// Cell height.
    pub hy: f64,
    /// Periodic in x (Left/Right) and in y (Bottom/Top).
    pub periodic: [bool; 2],
    /// Active flag per cell, `j * nx + i`.
    pub active: Vec<bool>,
    /// u face `(i, j)`, `i < nx`, is an unknown (`j * nx + i`); see [`Grid::refresh_masks`].
    um: Vec<bool>,
    /// v face `(i, j)`, `j < ny`, is an unknown.
    vm: Vec<bool>,
}

impl Grid {
    /// A rectangle of all-active cells.
    pub fn new(nx: usize, ny: usize, x: [f64; 2], y: [f64; 2], periodic: [bool; 2]) -> Self {
        let mut g = Self {
            nx,
            ny,
            x0: x[0],
            y0: y[0],
            hx: (x[1] - x[0]) / nx as f64,
            hy: (y[1] - y[0]) / ny as f64,
            periodic,
            active: vec![true; nx * ny],
            um: Vec::new(),
            vm: Vec::new(),
        };
        g.refresh_masks();
        g
    }

    /// Recomputes which faces are unknowns after `active` changed.
    pub fn refresh_masks(&mut self) {
        let (nx, ny) = (self.nx, self.ny);
        let mut um = vec![false; nx * ny];
        let mut vm = vec![false; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let (ii, jj) = (i as isize, j as isize);
                um[j * nx + i] = (self.periodic[0] || i > 0)
                    && self.cell_active(ii - 1, jj)
                    && self.cell_active(ii, jj);
                vm[j * nx + i] = (self.periodic[1] || j > 0)
                    && self.cell_active(ii, jj - 1)
                    && self.cell_active(ii, jj);
            }
        }
        self.um = um;
        self.vm = vm;
    }

    /// Whether cell `(i, j)` exists and is active; indices wrap in periodic directions.
    pub fn cell_active(&self, i: isize, j: isize) -> bool {
        match (self.wrap_x(i), self.wrap_y(j)) {
            (Some(i), Some(j)) => self.active[j * self.nx + i],
            _ => false,
        }
    }

    fn wrap_x(&self, i: isize) -> Option<usize> {
        wrap(i, self.nx, self.periodic[0])
    }

    fn wrap_y(&self, j: isize) -> Option<usize> {
        wrap(j, self.ny, self.periodic[1])
    }

    /// x of vertical face `i`.
    pub fn xf(&self, i: isize) -> f64 {
        self.x0 + i as f64 * self.hx
    }

    /// x of cell centre `i`.
    pub fn xc(&self, i: isize) -> f64 {
        self.x0 + (i as f64 + 0.5) * self.hx
    }

    /// y of horizontal face `j`.
    pub fn yf(&self, j: isize) -> f64 {
        self.y0 + j as f64 * self.hy
    }

    /// y of cell centre `j`.
    pub fn yc(&self, j: isize) -> f64 {
        self.y0 + (j as f64 + 0.5) * self.hy
    }

    /// Number of cells `nx * ny`.
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// u face `(i, j)` is an unknown: both adjacent cells active and not a boundary face.
    #[inline]
    pub fn u_unknown(&self, i: usize, j: usize) -> bool {
        i < self.nx && j < self.ny && self.um[j * self.nx + i]
    }

    /// v face `(i, j)` is an unknown.
    #[inline]
    pub fn v_unknown(&self, i: usize, j: usize) -> bool {
        i < self.nx && j < self.ny && self.vm[j * self.nx + i]
    }
}

fn wrap(i: isize, n: usize, periodic: bool) -> Option<usize> {
    let n = n as isize;
    if (0..n).contains(&i) {
        Some(i as usize)
    } else if periodic {
        Some(i.rem_euclid(n) as usize)
    } else {
        None
    }
}

/// A 2D array with index offsets (ghost layers), `at(i, j)` for `i ∈ [-ox, w-ox)`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Array2 {
    /// Width (entries per row, ghosts included).
    pub w: usize,
    /// Height (rows, ghosts included).
    pub h: usize,
    /// Offset of index 0 in x.
    pub ox: usize,
    /// Offset of index 0 in y.
    pub oy: usize,
    /// Row-major data.
    pub d: Vec<f64>,
}

impl Array2 {
    /// Zero array covering `i ∈ [-ox, w-ox)`, `j ∈ [-oy, h-oy)`.
    pub fn zeros(w: usize, h: usize, ox: usize, oy: usize) -> Self {
        Self {
            w,
            h,
            ox,
            oy,
            d: vec![0.0; w * h],
        }
    }

    /// Flat index of `(i, j)`.
    #[inline]
    pub fn idx(&self, i: isize, j: isize) -> usize {
        (j + self.oy as isize) as usize * self.w + (i + self.ox as isize) as usize
    }

    /// Value at `(i, j)`.
    #[inline]
    pub fn at(&self, i: isize, j: isize) -> f64 {
        self.d[self.idx(i, j)]
    }

    /// Sets `(i, j)`.
    #[inline]
    pub fn set(&mut self, i: isize, j: isize, v: f64) {
        let k = self.idx(i, j);
        self.d[k] = v;
    }
}
