//! Reference solutions along cuts: exact channel flows, published tables (Ghia 1982,
//! Botella & Peyret 1998) read from their CSV files, or another case's result.

use crate::error::{CouplerError, Result};
use proto::case::{Case, Cut, Reference};

/// Where a cut is sampled and what it is compared with.
#[derive(Debug, Clone)]
pub struct CutStations {
    /// Sample points (case coordinates).
    pub points: Vec<[f64; 2]>,
    /// Arclength from the cut's start.
    pub s: Vec<f64>,
    /// Reference [u, v] at each point where known (None entries are not compared).
    pub reference: Vec<[Option<f64>; 2]>,
    /// Points left out of pass/fail (disputed table entries).
    pub excluded: Vec<bool>,
    /// Label for the summary (`exact`, a file name, or a case path).
    pub label: String,
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Equally spaced points on the cut.
pub fn uniform_points(cut: &Cut) -> (Vec<[f64; 2]>, Vec<f64>) {
    let n = cut.points;
    let len = dist(cut.from, cut.to);
    let pts: Vec<[f64; 2]> = (0..n)
        .map(|i| lerp(cut.from, cut.to, i as f64 / (n - 1) as f64))
        .collect();
    let s = (0..n).map(|i| len * i as f64 / (n - 1) as f64).collect();
    (pts, s)
}

/// A small CSV table: `#` comment lines, a header row, numeric rows.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Read a CSV file.
    pub fn read(path: &std::path::Path) -> std::result::Result<Table, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'));
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("{}: no header row", path.display()))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            let row: std::result::Result<Vec<f64>, _> =
                l.split(',').map(|s| s.trim().parse::<f64>()).collect();
            let row = row.map_err(|e| format!("{}: data row {}: {e}", path.display(), i + 1))?;
            if let Some(k) = row.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "{}: data row {}: column `{}` is {}, not a finite number",
                    path.display(),
                    i + 1,
                    header.get(k).map_or("?", String::as_str),
                    row[k]
                ));
            }
            if row.len() != header.len() {
                return Err(format!(
                    "{}: data row {} has {} fields, header has {}",
                    path.display(),
                    i + 1,
                    row.len(),
                    header.len()
                ));
            }
            rows.push(row);
        }
        Ok(Table { header, rows })
    }
    /// Index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Steady exact solution [u, v] at a point, for the analytic references.
pub fn exact(reference: &Reference, p: [f64; 2]) -> Option<[f64; 2]> {
    match reference {
        Reference::Couette { y0, y1, u0, u1 } => {
            let eta = (p[1] - y0) / (y1 - y0);
            Some([u0 + (u1 - u0) * eta, 0.0])
        }
        Reference::Poiseuille { y0, y1, g, nu } => {
            Some([g * (p[1] - y0) * (y1 - p[1]) / (2.0 * nu), 0.0])
        }
        Reference::CouetteTwoLayer {
            y0,
            yi,
            y1,
            u0,
            u1,
            nu_lower,
            nu_upper,
        } => {
            // equal stress ρνu' in both layers (equal densities): s = τ/ρ = (u1 − u0)/(h1/ν1 + h2/ν2)
            let s = (u1 - u0) / ((yi - y0) / nu_lower + (y1 - yi) / nu_upper);
            let u = if p[1] <= *yi {
                u0 + s * (p[1] - y0) / nu_lower
            } else {
                u0 + s * (yi - y0) / nu_lower + s * (p[1] - yi) / nu_upper
            };
            Some([u, 0.0])
        }
        Reference::File { .. } | Reference::Case { .. } => None,
    }
}

/// Where to sample a cut and its reference values (for `case` references the values come
/// later, from the reference run: see [`attach_case_reference`]).
pub fn stations(case: &Case, cut: &Cut) -> Result<CutStations> {
    // what the reference holds is input of the case: reported under the cut's key (exit 2)
    let ci = case
        .cuts
        .iter()
        .position(|c| c.name == cut.name)
        .unwrap_or(0);
    let bad = |reason: String| {
        CouplerError::Proto(proto::ProtoError::CaseInvalid {
            path: case.source_path.clone(),
            key: format!("cut[{ci}] ({}).reference", cut.name),
            reason,
        })
    };
    match &cut.reference {
        None | Some(Reference::Case { .. }) => {
            let (points, s) = uniform_points(cut);
            let n = points.len();
            let label = match &cut.reference {
                Some(Reference::Case { path }) => path.clone(),
                _ => "none".into(),
            };
            Ok(CutStations {
                points,
                s,
                reference: vec![[None, None]; n],
                excluded: vec![false; n],
                label,
            })
        }
        Some(
            r @ (Reference::Couette { .. }
            | Reference::Poiseuille { .. }
            | Reference::CouetteTwoLayer { .. }),
        ) => {
            let (points, s) = uniform_points(cut);
            let reference = points
                .iter()
                .map(|&p| {
                    let e = exact(r, p).unwrap_or([0.0, 0.0]);
                    [Some(e[0]), Some(e[1])]
                })
                .collect();
            let n = points.len();
            Ok(CutStations {
                points,
                s,
                reference,
                excluded: vec![false; n],
                label: "exact".into(),
            })
        }
        Some(Reference::File {
            path,
            coordinate,
            station_column,
            column,
            component,
            length_scale,
            velocity_scale,
            exclude,
        }) => {
            let full = case.resolve(path);
            let table = Table::read(&full).map_err(bad)?;
            let sc = match station_column {
                Some(c) => c.clone(),
                None => {
                    let exact = format!("{coordinate}_exact");
                    if table.column(&exact).is_some() {
                        exact
                    } else {
                        coordinate.clone()
                    }
                }
            };
            let ci = table.column(&sc).ok_or_else(|| {
                bad(format!(
                    "{}: no column `{sc}` (columns: {})",
                    full.display(),
                    table.header.join(", ")
                ))
            })?;
            let vi = table.column(column).ok_or_else(|| {
                bad(format!(
                    "{}: no column `{column}` (columns: {})",
                    full.display(),
                    table.header.join(", ")
                ))
            })?;
            // the printed (4-digit) coordinate column, used to match `exclude`
            let printed = table.column(coordinate).unwrap_or(ci);
            let axis = if coordinate == "x" { 0 } else { 1 };
            let (a, b) = (cut.from[axis], cut.to[axis]);
            if (b - a).abs() < 1e-12 {
                return Err(bad(format!(
                    "the cut does not vary in {coordinate}, so stations given in {coordinate} cannot be placed on it"
                )));
            }
            let comp = if component == "u" { 0 } else { 1 };
            let len = dist(cut.from, cut.to);
            let mut st = CutStations {
                points: vec![],
                s: vec![],
                reference: vec![],
                excluded: vec![],
                label: path.clone(),
            };
            for row in &table.rows {
                let c = row[ci] * length_scale;
                let t = (c - a) / (b - a);
                if !(-1e-9..=1.0 + 1e-9).contains(&t) {
                    continue;
                }
                let t = t.clamp(0.0, 1.0);
                st.points.push(lerp(cut.from, cut.to, t));
                st.s.push(t * len);
                let mut r = [None, None];
                r[comp] = Some(row[vi] * velocity_scale);
                st.reference.push(r);
                st.excluded
                    .push(exclude.iter().any(|&x| (x - row[printed]).abs() < 1e-6));
            }
            if st.points.len() < 2 {
                return Err(bad(format!(
                    "fewer than 2 stations of {} lie on the cut",
                    full.display()
                )));
            }
            Ok(st)
        }
    }
}

/// Fill `st.reference` from another run's cut profile (`s`, `u`, `v`) by linear interpolation
/// in arclength.
pub fn attach_case_reference(st: &mut CutStations, s: &[f64], u: &[f64], v: &[f64]) {
    for (i, &si) in st.s.iter().enumerate() {
        let (ui, vi) = interp(s, u, si).zip(interp(s, v, si)).unzip();
        st.reference[i] = [ui, vi];
    }
}

fn interp(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    if xs.len() < 2 {
        return None;
    }
    let k = xs.partition_point(|&a| a < x).clamp(1, xs.len() - 1);
    let (x0, x1) = (xs[k - 1], xs[k]);
    if x < x0 - 1e-9 * x1.abs().max(1.0) || x > xs[xs.len() - 1] + 1e-9 * x1.abs().max(1.0) {
        return None;
    }
    let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
    Some(ys[k - 1] + t * (ys[k] - ys[k - 1]))
}
