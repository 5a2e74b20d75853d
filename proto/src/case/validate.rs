//! Load-time validation: every rule names the key it checks and says how to fix it.

use super::{Boundary, Case, Reference, SolverKind, Until, CASE_VERSION};
use crate::error::Result;
use crate::side::Side;
use std::collections::HashSet;

/// Relative tolerance for "integer multiple" and geometric coincidence tests.
const REL_EPS: f64 = 1e-9;

pub(super) fn validate(case: &Case) -> Result<()> {
    if case.version != CASE_VERSION {
        return Err(case.invalid(
            "version",
            format!(
                "this build reads version {CASE_VERSION}, the file says {}",
                case.version
            ),
        ));
    }
    if case.name.trim().is_empty() || case.name.contains(['/', ' ']) {
        return Err(case.invalid("name", "must be a non-empty name without spaces or '/'"));
    }
    positive(case, "velocity_scale", case.velocity_scale)?;
    positive(case, "units.length", case.units.length)?;
    positive(case, "units.nu", case.units.nu)?;
    if case.regions.is_empty() {
        return Err(case.invalid("region", "at least one [[region]] is required"));
    }
    if case.phases.is_empty() {
        return Err(case.invalid("phase", "at least one [[phase]] is required"));
    }
    validate_health(case)?;
    // τ first: the integer-multiple test below divides by it
    for (pi, ph) in case.phases.iter().enumerate() {
        positive(case, &format!("phase[{pi}] ({}).tau", ph.name), ph.tau)?;
    }
    let mut names = HashSet::new();
    for (ri, r) in case.regions.iter().enumerate() {
        let key = |k: &str| format!("region[{ri}] ({}).{k}", r.name);
        if r.name.is_empty()
            || !r
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(case.invalid(key("name"), "use letters, digits, '_' or '-' only"));
        }
        if !names.insert(r.name.as_str()) {
            return Err(case.invalid(key("name"), "region names must be unique"));
        }
        positive(case, &key("dt"), r.dt)?;
        if let Some(f) = &r.initial {
            crate::initial_field::VelocityField::load(&case.resolve(&f.file))
                .map_err(|e| case.invalid(key("initial.file"), e.to_string()))?;
        }
        for (k, [a, b]) in [("x", r.x), ("y", r.y)] {
            if !(a.is_finite() && b.is_finite() && b > a) {
                return Err(case.invalid(
                    key(k),
                    format!("need [lower, upper] with upper > lower, got [{a}, {b}]"),
                ));
            }
        }
        for (k, f) in [("body_force", r.body_force)] {
            if !f.iter().all(|v| v.is_finite()) {
                return Err(case.invalid(key(k), "must be finite"));
            }
        }
        if let Some(u) = r.units {
            positive(case, &key("units.length"), u.length)?;
            positive(case, &key("units.nu"), u.nu)?;
        }
        // periodic sides come in pairs
        for (a, b) in [(Side::Left, Side::Right), (Side::Bottom, Side::Top)] {
            let pa = matches!(r.side(a), Boundary::Periodic);
            let pb = matches!(r.side(b), Boundary::Periodic);
            if pa != pb {
                let (p, q) = if pa { (a, b) } else { (b, a) };
                return Err(case.invalid(
                    key(q.name()),
                    format!("{p} is periodic, so {q} must be periodic too"),
                ));
            }
        }
        match r.solver {
            SolverKind::Ns => {
                let Some(ns) = &r.ns else {
                    return Err(
                        case.invalid(key("ns"), "an ns region needs [region.ns] with nx and ny")
                    );
                };
                if ns.nx < 2 || ns.ny < 2 {
                    return Err(case.invalid(key("ns"), "nx and ny must be at least 2"));
                }
                match r.nu {
                    Some(nu) => positive(case, &key("nu"), nu)?,
                    None => {
                        return Err(case
                            .invalid(key("nu"), "an ns region needs its kinematic viscosity nu"))
                    }
                }
                if r.particles.is_some() {
                    return Err(case.invalid(
                        key("particles"),
                        "only dpd and md regions take [region.particles]",
                    ));
                }
            }
            SolverKind::Dpd | SolverKind::Md => {
                let Some(p) = &r.particles else {
                    return Err(case.invalid(
                        key("particles"),
                        "a particle region needs [region.particles] with at least `fluid`",
                    ));
                };
                positive(case, &key("particles.depth"), p.depth)?;
                if !["table1", "table2"].contains(&p.fluid.as_str()) {
                    return Err(case.invalid(
                        key("particles.fluid"),
                        format!(
                            "unknown fluid `{}`: use table1 or table2 (the paper's Tables 1 and 2)",
                            p.fluid
                        ),
                    ));
                }
                positive(case, &key("particles.bin_width"), p.bin_width)?;
                positive(case, &key("particles.sample_cell[0]"), p.sample_cell[0])?;
                positive(case, &key("particles.sample_cell[1]"), p.sample_cell[1])?;
                if let Some(fp) = &p.params {
                    for (name, v) in [
                        ("gamma", fp.gamma),
                        ("epsilon", fp.epsilon),
                        ("sigma_lj", fp.sigma_lj),
                        ("a", fp.a),
                        ("k", fp.k),
                    ] {
                        if let Some(v) = v {
                            positive(case, &key(&format!("particles.params.{name}")), v)?;
                        }
                    }
                    let md_only = fp.epsilon.is_some() || fp.sigma_lj.is_some();
                    let dpd_only = fp.a.is_some() || fp.k.is_some();
                    if md_only && r.solver != SolverKind::Md {
                        return Err(case.invalid(
                            key("particles.params"),
                            "epsilon and sigma_lj are Lennard-Jones (md) parameters",
                        ));
                    }
                    if dpd_only && r.solver != SolverKind::Dpd {
                        return Err(
                            case.invalid(key("particles.params"), "a and k are DPD parameters")
                        );
                    }
                }
                if let Some(t) = p.autocorrelation_time {
                    positive(case, &key("particles.autocorrelation_time"), t)?;
                }
                if let Some(sh) = &p.shear {
                    positive(case, &key("particles.shear.alpha"), sh.alpha)?;
                    if sh.m == 0 {
                        return Err(case.invalid(key("particles.shear.m"), "must be at least 1"));
                    }
                    if let Some(k0) = sh.gain_decay {
                        positive(case, &key("particles.shear.gain_decay"), k0)?;
                    }
                    if !(1..=8).contains(&sh.weight_power) {
                        return Err(case.invalid(
                            key("particles.shear.weight_power"),
                            "must be an integer from 1 to 8 (paper: 4)",
                        ));
                    }
                }
                if r.ns.is_some() {
                    return Err(case.invalid(key("ns"), "only ns regions take [region.ns]"));
                }
            }
        }
        for (pi, ph) in case.phases.iter().enumerate() {
            let steps = ph.tau / r.dt;
            if (steps - steps.round()).abs() > REL_EPS * steps.max(1.0) || steps.round() < 1.0 {
                return Err(case.invalid(
                    format!("phase[{pi}] ({}).tau", ph.name),
                    format!("tau = {} is not an integer multiple of region {}'s dt = {} (tau/dt = {steps:.6})", ph.tau, r.name, r.dt),
                ));
            }
        }
    }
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
                    if !r.solver.is_particle() || !other.solver.is_particle() {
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
    super::exclude::validate(case)?;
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
    // schedule
    let s = &case.schedule;
    let mut seen = HashSet::new();
    for (i, n) in s.order.iter().enumerate() {
        if case.region(n).is_none() {
            return Err(case.invalid(
                format!("schedule.order[{i}]"),
                format!("no region named `{n}`"),
            ));
        }
        if !seen.insert(n.as_str()) {
            return Err(case.invalid(
                format!("schedule.order[{i}]"),
                format!("`{n}` is listed twice"),
            ));
        }
    }
    if let Some(missing) = case
        .regions
        .iter()
        .find(|r| !seen.contains(r.name.as_str()))
    {
        return Err(case.invalid(
            "schedule.order",
            format!(
                "region `{}` is missing: list every region once",
                missing.name
            ),
        ));
    }
    if !(s.relaxation > 0.0 && s.relaxation <= 1.0) {
        return Err(case.invalid(
            "schedule.relaxation",
            format!("must be in (0, 1], got {}", s.relaxation),
        ));
    }
    positive(case, "schedule.timeout_s", s.timeout_s)?;
    positive(case, "schedule.startup_timeout_s", s.startup_timeout_s)?;
    positive(case, "schedule.interface_gain", s.interface_gain)?;
    for (pi, ph) in case.phases.iter().enumerate() {
        let key = |k: &str| format!("phase[{pi}] ({}).{k}", ph.name);
        positive(case, &key("tau"), ph.tau)?;
        positive(case, &key("tolerance"), ph.tolerance)?;
        if ph.max_iterations == 0 {
            return Err(case.invalid(key("max_iterations"), "must be at least 1"));
        }
        if ph.window == 0 {
            return Err(case.invalid(key("window"), "must be at least 1"));
        }
        if ph.boundary_values_key.is_some() && !ph.average {
            return Err(case.invalid(
                key("boundary_values"),
                "only for an averaging phase (`average = true`): without it every window's \
                 values are sent anyway",
            ));
        }
        if ph.until == Until::Settled && !(2..=100).contains(&ph.window) {
            return Err(case.invalid(
                key("window"),
                "`until = \"settled\"` compares two blocks of `window` exchanges: use 2 to 100",
            ));
        }
        if ph.until == Until::Settled && ph.max_iterations < 2 * ph.window {
            return Err(case.invalid(
                key("max_iterations"),
                "`until = \"settled\"` needs at least 2 × window exchanges to judge",
            ));
        }
    }
    super::sizes::check(case)?;
    // cuts
    let mut cut_names = HashSet::new();
    for (ci, c) in case.cuts.iter().enumerate() {
        let key = |k: &str| format!("cut[{ci}] ({}).{k}", c.name);
        if c.name.is_empty()
            || !c
                .name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
        {
            return Err(case.invalid(key("name"), "use letters, digits, '_' or '-' only"));
        }
        if !cut_names.insert(c.name.as_str()) {
            return Err(case.invalid(key("name"), "cut names must be unique"));
        }
        points_in_range(case, &key("points"), c.points)?;
        if c.from == c.to {
            return Err(case.invalid(key("to"), "a cut needs two different end points"));
        }
        for (k, p) in [("from", c.from), ("to", c.to)] {
            if !case.regions.iter().any(|r| r.contains(p)) {
                return Err(case.invalid(key(k), format!("{p:?} lies in no region")));
            }
        }
        match &c.reference {
            Some(Reference::File {
                path,
                coordinate,
                component,
                length_scale,
                velocity_scale,
                ..
            }) => {
                let full = case.resolve(path);
                existing_file(case, &key("reference.path"), &full)?;
                if coordinate != "x" && coordinate != "y" {
                    return Err(case.invalid(key("reference.coordinate"), "must be \"x\" or \"y\""));
                }
                if component != "u" && component != "v" {
                    return Err(case.invalid(key("reference.component"), "must be \"u\" or \"v\""));
                }
                positive(case, &key("reference.length_scale"), *length_scale)?;
                positive(case, &key("reference.velocity_scale"), *velocity_scale)?;
            }
            Some(Reference::Case { path }) => {
                let full = case.resolve(path);
                existing_file(case, &key("reference.path"), &full)?;
                if full.canonicalize().ok() == case.source_path.canonicalize().ok() {
                    return Err(
                        case.invalid(key("reference.path"), "a case cannot be its own reference")
                    );
                }
            }
            Some(Reference::CouetteTwoLayer {
                y0,
                yi,
                y1,
                nu_lower,
                nu_upper,
                ..
            }) => {
                if !(y0 < yi && yi < y1) {
                    return Err(case.invalid(key("reference.yi"), "need y0 < yi < y1"));
                }
                positive(case, &key("reference.nu_lower"), *nu_lower)?;
                positive(case, &key("reference.nu_upper"), *nu_upper)?;
            }
            Some(Reference::Couette { y0, y1, .. })
            | Some(Reference::Poiseuille { y0, y1, .. }) => {
                if y1.partial_cmp(y0) != Some(std::cmp::Ordering::Greater) {
                    return Err(case.invalid(key("reference.y1"), "need y1 > y0"));
                }
                if let Some(Reference::Poiseuille { nu, .. }) = &c.reference {
                    positive(case, &key("reference.nu"), *nu)?;
                }
            }
            None => {}
        }
    }
    Ok(())
}

/// A file that exists and is not a directory.
fn existing_file(case: &Case, key: &str, full: &std::path::Path) -> Result<()> {
    if full.is_dir() {
        return Err(case.invalid(
            key,
            format!("{} is a directory, not a file", full.display()),
        ));
    }
    if !full.is_file() {
        return Err(case.invalid(
            key,
            format!(
                "{} does not exist (paths are relative to the case file)",
                full.display()
            ),
        ));
    }
    Ok(())
}

fn points_in_range(case: &Case, key: &str, n: usize) -> Result<()> {
    if !(2..=super::sizes::MAX_POINTS).contains(&n) {
        return Err(case.invalid(
            key,
            format!("need 2 to {} points, got {n}", super::sizes::MAX_POINTS),
        ));
    }
    Ok(())
}

/// The `[health]` bounds: each a finite number in its range.
fn validate_health(case: &Case) -> Result<()> {
    let h = &case.health;
    let t = h.temperature_tolerance;
    if !(t.is_finite() && t > 0.0 && t < 0.5) {
        return Err(case.invalid(
            "health.temperature_tolerance",
            format!("must be a relative tolerance with 0 < tolerance < 0.5 (a temperature off by 50% always stops the run), got {t}"),
        ));
    }
    let d = h.density_max;
    if !(d.is_finite() && d > 1.0) {
        return Err(case.invalid(
            "health.density_max",
            format!("must be a finite ratio > 1 to the region's mean density, got {d}"),
        ));
    }
    let n = h.particle_drift;
    if !(n.is_finite() && n > 0.0 && n <= 1.0) {
        return Err(case.invalid(
            "health.particle_drift",
            format!("must be a relative change with 0 < drift <= 1, got {n}"),
        ));
    }
    Ok(())
}

fn positive(case: &Case, key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(case.invalid(key, format!("must be a finite number > 0, got {v}")))
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= REL_EPS * a.abs().max(b.abs()).max(1.0)
}

/// Whether region `src`'s interior covers side `side` (segment p0–p1) of another region:
/// strictly inside in the side's normal direction, within the closed extent along it.
pub(crate) fn interior_covers(
    src: &super::Region,
    side: usize,
    p0: [f64; 2],
    p1: [f64; 2],
) -> bool {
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
