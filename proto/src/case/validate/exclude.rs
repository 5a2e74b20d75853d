//! Load-time validation of the excluded rectangle of a region (`exclude`) and of the
//! coupled boundaries that meet it (its edges on grid lines: `ns-solver validate`).

use super::geometry::interior_covers;
use crate::case::{Boundary, Case, INNER_BASE};
use crate::error::Result;
use crate::side::Side;

use super::rules::REL_EPS;

pub(super) fn validate(case: &Case) -> Result<()> {
    for (ri, r) in case.regions.iter().enumerate() {
        let Some(x) = r.exclude() else { continue };
        let key = |k: &str| r.exclude_key(ri, k);
        let eps = REL_EPS * (r.x[1] - r.x[0]).max(r.y[1] - r.y[0]).max(1.0);
        // on the grid lines of the region: the NS solver's check (`ns-solver validate`)
        for (k, e, ext) in [("x", x.x, r.x), ("y", x.y, r.y)] {
            if !(e[0].is_finite() && e[1].is_finite() && e[1] > e[0]) {
                return Err(case.invalid(
                    key(k),
                    format!("need [lower, upper] with upper > lower, got {e:?}"),
                ));
            }
            if e[0] < ext[0] - eps || e[1] > ext[1] + eps {
                return Err(case.invalid(
                    key(k),
                    format!("{e:?} reaches outside the region's {k} = {ext:?}"),
                ));
            }
        }
        let inner: Vec<usize> = r
            .boundary_indices()
            .into_iter()
            .filter(|&i| i >= INNER_BASE)
            .collect();
        if inner.is_empty() {
            return Err(case.invalid(
                key("x"),
                "the rectangle covers the whole region; exclude less of it",
            ));
        }
        if [Side::Left, Side::Bottom]
            .into_iter()
            .any(|s| matches!(r.side(s), Boundary::Periodic))
        {
            return Err(case.invalid(
                key("x"),
                "a region with an excluded rectangle cannot be periodic",
            ));
        }
        let bkey = key("boundary");
        match &x.boundary {
            Boundary::Periodic | Boundary::Interface { .. } => {
                return Err(case.invalid(
                    bkey,
                    "the inner boundary is a `wall` or `coupled` (with a source)",
                ))
            }
            Boundary::Wall { velocity } => {
                if !velocity.iter().all(|v| v.is_finite()) {
                    return Err(case.invalid(format!("{bkey}.velocity"), "must be finite"));
                }
            }
            Boundary::Coupled { source, points } => {
                let Some(src) = case.region(source) else {
                    return Err(case.invalid(
                        format!("{bkey}.source"),
                        format!("no region named `{source}`"),
                    ));
                };
                if src.name == r.name {
                    return Err(case.invalid(
                        format!("{bkey}.source"),
                        "a region cannot be its own source",
                    ));
                }
                if points.is_some_and(|n| n < 2) {
                    return Err(
                        case.invalid(format!("{bkey}.points"), "need at least 2 exchange points")
                    );
                }
                for &i in &inner {
                    let (p0, p1) = r.boundary_segment(i);
                    if !interior_covers(src, i - INNER_BASE, p0, p1) || cuts_exclusion(src, p0, p1)
                    {
                        return Err(case.invalid(
                            format!("{bkey}.source"),
                            format!(
                                "region `{}` does not cover the inner edge {p0:?}–{p1:?} in its \
                                 interior: grow `{}` over it or pick another source",
                                src.name, src.name
                            ),
                        ));
                    }
                }
            }
        }
    }
    // coupled sides and inner edges whose source has an excluded rectangle must not run through it
    for (ri, r) in case.regions.iter().enumerate() {
        for i in r.boundary_indices() {
            let Boundary::Coupled { source, .. } = r.boundary(i) else {
                continue;
            };
            let Some(src) = case.region(source) else {
                continue;
            };
            let (p0, p1) = r.boundary_segment(i);
            if cuts_exclusion(src, p0, p1) {
                return Err(case.invalid(
                    format!(
                        "region[{ri}] ({}).{}.source",
                        r.name,
                        crate::case::Region::boundary_name(i)
                    ),
                    format!(
                        "the boundary {p0:?}–{p1:?} runs through the rectangle excluded from \
                         `{}`, which has no fluid there: move it or pick another source",
                        src.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Whether segment p0–p1 (horizontal or vertical) passes through the open excluded rectangle of
/// region `src`.
fn cuts_exclusion(src: &crate::case::Region, p0: [f64; 2], p1: [f64; 2]) -> bool {
    let Some(x) = src.exclude() else {
        return false;
    };
    let eps = REL_EPS * (src.x[1] - src.x[0]).max(src.y[1] - src.y[0]).max(1.0);
    let overlap = |a: f64, b: f64, lo: f64, hi: f64| {
        let (a, b) = (a.min(b), a.max(b));
        if (b - a).abs() <= eps {
            a > lo + eps && a < hi - eps
        } else {
            b > lo + eps && a < hi - eps
        }
    };
    overlap(p0[0], p1[0], x.x[0], x.x[1]) && overlap(p0[1], p1[1], x.y[0], x.y[1])
}
