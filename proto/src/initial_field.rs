//! Initial velocity field of a region (`[[region]] initial = { file = "field.csv" }`): a
//! velocity u(x, y) on a regular grid of points, case units, that a solver starts from instead
//! of rest. Written by `coupler run` for a warm start (`schedule.warm_start`), or by a user.
//!
//! File format: CSV with the header `x,y,u,v`, one row per grid point, the points of a regular
//! nx × ny grid (any order); between the points u is bilinear, outside their hull it takes the
//! value at the nearest point of the hull.

use crate::error::{ProtoError, Result};
use std::path::{Path, PathBuf};

/// A velocity field on a regular grid, case units.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityField {
    /// Grid x coordinates, increasing.
    xs: Vec<f64>,
    /// Grid y coordinates, increasing.
    ys: Vec<f64>,
    /// u at (xs[i], ys[j]), index j · nx + i.
    u: Vec<f64>,
    /// v, same layout.
    v: Vec<f64>,
}

impl VelocityField {
    /// Read a field file (format above).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| ProtoError::FieldFile {
            path: path.to_path_buf(),
            reason: format!("cannot read the field file: {e}"),
        })?;
        Self::parse(&text).map_err(|reason| ProtoError::FieldFile {
            path: path.to_path_buf(),
            reason,
        })
    }

    /// Parse the CSV text of a field file.
    pub fn parse(text: &str) -> std::result::Result<Self, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        match lines.next() {
            Some((_, h)) if h.replace(' ', "") == "x,y,u,v" => {}
            Some((_, h)) => return Err(format!("line 1 is `{h}`, expected the header `x,y,u,v`")),
            None => return Err("the file is empty".into()),
        }
        let mut rows = Vec::new();
        for (n, l) in lines {
            let vals: Vec<f64> = l
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| format!("line {}: {e} in `{l}`", n + 1))?;
            if vals.len() != 4 || vals.iter().any(|x| !x.is_finite()) {
                return Err(format!(
                    "line {}: expected four finite numbers x,y,u,v, got `{l}`",
                    n + 1
                ));
            }
            rows.push([vals[0], vals[1], vals[2], vals[3]]);
        }
        let axis = |k: usize| {
            let mut c: Vec<f64> = rows.iter().map(|r| r[k]).collect();
            c.sort_by(f64::total_cmp);
            c.dedup();
            c
        };
        let (xs, ys) = (axis(0), axis(1));
        let (nx, ny) = (xs.len(), ys.len());
        if nx < 2 || ny < 2 || rows.len() != nx * ny {
            return Err(format!(
                "{} rows on {nx} distinct x and {ny} distinct y: not a regular grid of at least 2 × 2 points with one row each",
                rows.len()
            ));
        }
        let mut u = vec![f64::NAN; nx * ny];
        let mut v = vec![f64::NAN; nx * ny];
        for r in &rows {
            let i = xs.partition_point(|&x| x < r[0]);
            let j = ys.partition_point(|&y| y < r[1]);
            let k = j * nx + i;
            if !u[k].is_nan() {
                return Err(format!("the point ({}, {}) is given twice", r[0], r[1]));
            }
            u[k] = r[2];
            v[k] = r[3];
        }
        Ok(VelocityField { xs, ys, u, v })
    }

    /// Bilinear u(x, y), clamped to the grid's hull; case units.
    pub fn at(&self, x: f64, y: f64) -> [f64; 2] {
        let (i, fx) = locate(&self.xs, x);
        let (j, fy) = locate(&self.ys, y);
        let nx = self.xs.len();
        let w = [
            (j * nx + i, (1.0 - fx) * (1.0 - fy)),
            (j * nx + i + 1, fx * (1.0 - fy)),
            ((j + 1) * nx + i, (1.0 - fx) * fy),
            ((j + 1) * nx + i + 1, fx * fy),
        ];
        let mut out = [0.0; 2];
        for (k, wk) in w {
            out[0] += wk * self.u[k];
            out[1] += wk * self.v[k];
        }
        out
    }

    /// Write the field in the file format (grid points row by row from the lowest y).
    pub fn to_csv(points: &[[f64; 2]], u: &[f64], v: &[f64]) -> String {
        let mut s = String::from("x,y,u,v\n");
        for ((p, a), b) in points.iter().zip(u).zip(v) {
            s.push_str(&format!("{:e},{:e},{:e},{:e}\n", p[0], p[1], a, b));
        }
        s
    }
}

/// Cell index i (xs[i] ≤ x ≤ xs[i+1]) and fraction within it, clamped to the grid.
fn locate(xs: &[f64], x: f64) -> (usize, f64) {
    let n = xs.len();
    let i = xs.partition_point(|&c| c <= x).clamp(1, n - 1) - 1;
    let f = ((x - xs[i]) / (xs[i + 1] - xs[i])).clamp(0.0, 1.0);
    (i, f)
}

/// The initial field of a region, read from its `initial.file` (resolved against the case
/// file), or `None` when the region has none.
pub fn for_region(
    case: &crate::Case,
    region: &crate::case::Region,
) -> Result<Option<VelocityField>> {
    match &region.initial {
        None => Ok(None),
        Some(f) => {
            let path: PathBuf = case.resolve(&f.file);
            VelocityField::load(&path).map(Some)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_fields_are_reproduced_exactly_and_clamped_outside() {
        // u = 1 + 2x + 3y + xy is bilinear: interpolation on any grid is exact
        let mut s = String::from("x,y,u,v\n");
        for j in 0..4 {
            for i in (0..3).rev() {
                let (x, y) = (i as f64 * 0.5, j as f64);
                s.push_str(&format!(
                    "{x},{y},{},{}\n",
                    1.0 + 2.0 * x + 3.0 * y + x * y,
                    -y
                ));
            }
        }
        let f = VelocityField::parse(&s).expect("parses");
        let [u, v] = f.at(0.7, 2.2);
        assert!((u - (1.0 + 1.4 + 6.6 + 0.7 * 2.2)).abs() < 1e-12);
        assert!((v + 2.2).abs() < 1e-12);
        // outside: the nearest hull value
        let [u, _] = f.at(-5.0, 10.0);
        assert!((u - (1.0 + 9.0)).abs() < 1e-12);
    }

    #[test]
    fn bad_files_say_what_is_wrong() {
        let e = VelocityField::parse("a,b\n").unwrap_err();
        assert!(e.contains("header"), "{e}");
        let e = VelocityField::parse("x,y,u,v\n0,0,1,1\n1,0,1,1\n0,1,1,1\n").unwrap_err();
        assert!(e.contains("regular grid"), "{e}");
        let e = VelocityField::parse("x,y,u,v\n0,0,1,nan\n").unwrap_err();
        assert!(e.contains("finite"), "{e}");
    }
}
