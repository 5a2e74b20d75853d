//! Mass-flux correction of boundary values extracted from particles (paper §3.1, cavity):
//! the net volume flux through a region's boundary, ∮ v·n ds, is removed by a uniform normal
//! velocity on its coupled sides so that the region's total mass is conserved.

use crate::plan::Plan;
use proto::case::{Boundary, Region};

/// Correct `bc` (case units) of the exchanges `ex` into one region in place; returns the
/// uniform normal velocity that was subtracted.
pub fn correct(
    plan: &Plan,
    ex: &[usize],
    bc: &mut [Option<Vec<[f64; 2]>>],
    region: &Region,
) -> f64 {
    let mut flux = 0.0;
    let mut length = 0.0;
    for &e in ex {
        let x = &plan.exchanges[e];
        let Some(vals) = &bc[e] else { continue };
        let (q, l) = side_flux(&x.points, vals, x.normal);
        flux += q;
        length += l;
    }
    // walls with a normal velocity (rare) also move fluid across the boundary
    for side in 0..4 {
        if let Boundary::Wall { velocity } = region.side(proto::Side::ALL[side]) {
            let (p0, p1) = region.side_segment(side);
            let len = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
            let n = proto::Side::ALL[side].outward_normal();
            flux += len * (velocity[0] * n[0] + velocity[1] * n[1]);
        }
    }
    if length <= 0.0 {
        return 0.0;
    }
    let dv = flux / length;
    for &e in ex {
        let n = plan.exchanges[e].normal;
        if let Some(vals) = bc[e].as_mut() {
            for v in vals.iter_mut() {
                v[0] -= dv * n[0];
                v[1] -= dv * n[1];
            }
        }
    }
    dv
}

/// Outward flux ∫ v·n ds along a polyline by the trapezoidal rule, and its length.
fn side_flux(points: &[[f64; 2]], vals: &[[f64; 2]], n: [f64; 2]) -> (f64, f64) {
    let mut q = 0.0;
    let mut len = 0.0;
    for k in 1..points.len() {
        let ds = ((points[k][0] - points[k - 1][0]).powi(2)
            + (points[k][1] - points[k - 1][1]).powi(2))
        .sqrt();
        let a = vals[k - 1][0] * n[0] + vals[k - 1][1] * n[1];
        let b = vals[k][0] * n[0] + vals[k][1] * n[1];
        q += 0.5 * (a + b) * ds;
        len += ds;
    }
    (q, len)
}
