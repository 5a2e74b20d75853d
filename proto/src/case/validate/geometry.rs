//! Geometric tests shared by the side and excluded-rectangle checks.

use super::rules::REL_EPS;
use crate::case::Region;

/// Whether region `src`'s interior covers side `side` (segment p0–p1) of another region:
/// strictly inside in the side's normal direction, within the closed extent along it.
pub(super) fn interior_covers(src: &Region, side: usize, p0: [f64; 2], p1: [f64; 2]) -> bool {
    let eps = REL_EPS * (src.x[1] - src.x[0]).max(src.y[1] - src.y[0]).max(1.0);
    let (normal_axis, along_axis) = if side < 2 { (0, 1) } else { (1, 0) };
    let ext = [src.x, src.y];
    let n = p0[normal_axis];
    let inside_normal = n > ext[normal_axis][0] + eps && n < ext[normal_axis][1] - eps;
    let (a, b) = (
        p0[along_axis].min(p1[along_axis]),
        p0[along_axis].max(p1[along_axis]),
    );
    let inside_along = a >= ext[along_axis][0] - eps && b <= ext[along_axis][1] + eps;
    inside_normal && inside_along
}
