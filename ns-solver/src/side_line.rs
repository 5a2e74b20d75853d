//! The straight boundary lines Dirichlet samples are given on (sides and the edges of an
//! excluded rectangle).

use crate::grid::Grid;

/// A straight boundary line of the grid that Dirichlet samples are given on: vertical
/// (x = `at`) or horizontal (y = `at`).
pub(crate) struct SideLine {
    /// x = `at` (true) or y = `at`.
    pub vertical: bool,
    /// Its coordinate.
    pub at: f64,
    /// How far off the line a sample may lie.
    pub tol: f64,
}

impl SideLine {
    /// Interpolates samples `[x, y, u, v]` on the line linearly in the along-line coordinate
    /// (constant beyond the end samples) onto the tangential points (grid lines `first + k`)
    /// and the normal points (cell centres `first + k`) of the line.
    pub fn interpolate(
        &self,
        grid: &Grid,
        samples: &[[f64; 4]],
        first: usize,
        tan: &mut [f64],
        nrm: &mut [f64],
    ) -> Result<(), String> {
        if samples.is_empty() {
            return Err(
                "no samples given; pass at least one [x, y, u, v] point on the side".into(),
            );
        }
        let mut pts: Vec<(f64, f64, f64)> = Vec::with_capacity(samples.len());
        for (k, s) in samples.iter().enumerate() {
            if s.iter().any(|c| !c.is_finite()) {
                return Err(format!("sample {k} = {s:?} is not finite; drop or fix it"));
            }
            let (normal, along) = if self.vertical {
                (s[0], s[1])
            } else {
                (s[1], s[0])
            };
            if (normal - self.at).abs() > self.tol {
                let axis = if self.vertical { "x" } else { "y" };
                return Err(format!(
                    "sample {k} = {s:?} is not on the side: {axis} = {normal} but the side is at \
                     {axis} = {} (tolerance {:.1e}); pass samples on this side",
                    self.at, self.tol
                ));
            }
            let (t, n) = if self.vertical {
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
        // Along-line positions of the tangential (grid lines) and normal (cell centres) points.
        let at = |k: usize, tangential: bool| -> f64 {
            let k = (first + k) as isize;
            match (self.vertical, tangential) {
                (true, true) => grid.yf(k),
                (true, false) => grid.yc(k),
                (false, true) => grid.xf(k),
                (false, false) => grid.xc(k),
            }
        };
        for (k, t) in tan.iter_mut().enumerate() {
            *t = interp(at(k, true), |p| p.1);
        }
        for (k, n) in nrm.iter_mut().enumerate() {
            *n = interp(at(k, false), |p| p.2);
        }
        Ok(())
    }
}
