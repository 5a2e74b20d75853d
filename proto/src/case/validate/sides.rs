//! The sides of every region: coupled sources, walls, zero-overlap interfaces, and the
//! extents of regions periodic in the same direction.

use super::geometry::interior_covers;
use super::rules::{close, points_in_range};
use crate::case::{Boundary, Case, SolverName};
use crate::error::Result;
use crate::side::Side;

pub(super) fn check(case: &Case) -> Result<()> {
    // coupled boundaries: the source exists, is another region, and its interior covers the side
    for (ri, r) in case.regions.iter().enumerate() {
        for s in Side::ALL {
            let key = format!("region[{ri}] ({}).{s}", r.name);
            let (p0, p1) = r.side_segment(s.index());
            match r.side(s) {
                Boundary::Coupled { source, points } => {
                    let Some(src) = case.region(source) else {
                        return Err(case.invalid(
                            format!("{key}.source"),
                            format!("no region named `{source}`"),
                        ));
                    };
                    if src.name == r.name {
                        return Err(case.invalid(
                            format!("{key}.source"),
                            "a region cannot be its own source",
                        ));
                    }
                    if let Some(n) = points {
                        points_in_range(case, &format!("{key}.points"), *n)?;
                    }
                    if !interior_covers(src, s.index(), p0, p1) {
                        return Err(case.invalid(
                            format!("{key}.source"),
                            format!(
                                "region `{}` ([{}, {}]×[{}, {}]) does not cover this side ({:?}–{:?}) in its interior: move the side inside `{}` or pick another source",
                                src.name, src.x[0], src.x[1], src.y[0], src.y[1], p0, p1, src.name
                            ),
                        ));
                    }
                }
                Boundary::Wall { velocity } => {
                    if !velocity.iter().all(|v| v.is_finite()) {
                        return Err(case.invalid(format!("{key}.velocity"), "must be finite"));
                    }
                    // overlaps consistent: a wall may not stand inside another region's fluid
                    for other in case.regions.iter().filter(|o| o.name != r.name) {
                        if interior_covers(other, s.index(), p0, p1) {
                            return Err(case.invalid(
                                key.clone(),
                                format!("this wall lies inside region `{}`'s fluid: make it `coupled` with source `{}`, or move it", other.name, other.name),
                            ));
                        }
                    }
                }
                Boundary::Interface { partner, points } => {
                    let k = format!("{key}.partner");
                    let Some(other) = case.region(partner) else {
                        return Err(case.invalid(k, format!("no region named `{partner}`")));
                    };
                    if other.name == r.name {
                        return Err(case.invalid(k, "a region cannot be its own partner"));
                    }
                    // a known continuum is refused here; a third-party solver's own answer
                    // (`validate`) is checked by the coupler's plan
                    let continuum = |n: &SolverName| n.known().is_some_and(|k| !k.is_particle());
                    if continuum(&r.solver) || continuum(&other.solver) {
                        return Err(case.invalid(
                            k,
                            "zero-overlap interfaces join two particle regions (dpd or md)",
                        ));
                    }
                    if let Some(n) = points {
                        points_in_range(case, &format!("{key}.points"), *n)?;
                    }
                    let facing = s.opposite();
                    let back = matches!(other.side(facing), Boundary::Interface { partner: p, .. } if p == &r.name);
                    if !back {
                        return Err(case.invalid(
                            k,
                            format!(
                                "region `{}`'s {facing} must be an interface with partner `{}`",
                                other.name, r.name
                            ),
                        ));
                    }
                    let (q0, q1) = other.side_segment(facing.index());
                    if !(close(p0[0], q0[0])
                        && close(p0[1], q0[1])
                        && close(p1[0], q1[0])
                        && close(p1[1], q1[1]))
                    {
                        return Err(case.invalid(k, format!("the interface must be the same segment on both sides: {p0:?}–{p1:?} here, {q0:?}–{q1:?} in `{}`", other.name)));
                    }
                    if r.units.is_some() || other.units.is_some() {
                        return Err(case.invalid(
                            k,
                            "regions joined by an interface must use the case's units",
                        ));
                    }
                }
                Boundary::Periodic => {}
            }
        }
    }
    Ok(())
}

pub(super) fn periodic_extents(case: &Case) -> Result<()> {
    // regions sharing a periodic direction must have the same extent in it
    for a in &case.regions {
        for b in &case.regions {
            if a.name < b.name {
                for (dir, s, ea, eb) in [("x", Side::Left, a.x, b.x), ("y", Side::Bottom, a.y, b.y)]
                {
                    let pa = matches!(a.side(s), Boundary::Periodic);
                    let pb = matches!(b.side(s), Boundary::Periodic);
                    if pa && pb && !(close(ea[0], eb[0]) && close(ea[1], eb[1])) {
                        return Err(case.invalid(
                            format!("region ({}).{dir}", b.name),
                            format!("periodic in {dir} like region `{}`, so the extents must match ({:?} vs {:?})", a.name, ea, eb),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}
