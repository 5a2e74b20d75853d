//! The boundary models a coupled particle region will run, one line each with its reason, for
//! the answer of `SOLVER validate` ([`proto::solver::RegionInfo::models`]; docs/boundaries.md,
//! "What a region models"). The lines come from the models [`System::new`] builds for the
//! region's faces ([`planned_models`]), so they cannot disagree with the run.
//!
//! [`System::new`]: crate::system::System::new

use crate::coupled::box_and_faces;
use crate::face::Face;
use crate::simbox::SimBox;
use crate::system::planned_models;
use proto::case::Boundary;
use proto::{Side, SolverContext};

/// The region's models: what acts at which side and why, then the body force. `rc` is the
/// fluid's pair cutoff, `placer` how insertions are placed (None: uniformly in the layer).
pub fn describe(ctx: &SolverContext, rc: f64, placer: Option<&str>) -> Result<Vec<String>, String> {
    let r = ctx.region;
    let (box_len, faces) = box_and_faces(ctx).map_err(|e| e.to_string())?;
    let mut periodic = [true; 3];
    for f in &faces {
        periodic[f.face.axis()] = false;
    }
    let planned = planned_models(&SimBox::new(box_len, periodic), faces, rc)
        .map_err(|e| format!("its faces: {e}"))?;
    let side_of = |f: Face| Side::ALL.into_iter().find(|&s| Face::from(s) == f);
    let names = |at: &[Face]| -> String {
        at.iter()
            .map(|&f| side_of(f).map_or(f.name(), Side::name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // what the sides a model acts at are: walls, coupled sides (with their sources), interfaces
    let kinds = |at: &[Face]| -> (Vec<&str>, Vec<&str>, Vec<&str>) {
        let (mut walls, mut coupled, mut interfaces) = (Vec::new(), Vec::new(), Vec::new());
        for s in at.iter().filter_map(|&f| side_of(f)) {
            match r.side(s) {
                Boundary::Wall { .. } => walls.push(s.name()),
                Boundary::Coupled { source, .. } => coupled.push(source.as_str()),
                Boundary::Interface { .. } => interfaces.push(s.name()),
                Boundary::Periodic => {}
            }
        }
        (walls, coupled, interfaces)
    };
    let mut lines = Vec::new();
    let has = |name: &str| planned.iter().any(|m| m.name == name);
    let (reflection, shear, pressure, insertion) = (
        has("Reflection"),
        has("AdaptiveShear"),
        has("PressureForce"),
        has("Insertion"),
    );
    for m in &planned {
        let (label, at) = (m.label, &m.at[..]);
        let (walls, coupled, interfaces) = kinds(at);
        let line = match m.name {
            "Reflection" => format!(
                "{label} at {}: particles beyond a non-periodic side are reflected",
                names(at)
            ),
            "AdaptiveShear" => {
                let mut why = Vec::new();
                if !walls.is_empty() {
                    why.push("no slip at the wall velocity".to_string());
                }
                if !coupled.is_empty() {
                    why.push(format!(
                        "the tangential velocity from {}",
                        dedup(&coupled).join(", ")
                    ));
                }
                if !interfaces.is_empty() {
                    why.push(format!(
                        "at the interface {} the stress the coupler sets (no estimate of its own)",
                        interfaces.join(", ")
                    ));
                }
                format!("{label} at {}: {}", names(at), why.join("; "))
            }
            "PressureForce" => format!(
                "{label} at {}: keeps the density flat at the sides (particles.pressure_force)",
                names(at)
            ),
            "Insertion" => {
                let how = placer.map_or(String::new(), |p| format!(" ({p})"));
                let mut line = format!(
                    "{label}{how} at {}: coupled side with normal flux; its normal velocity comes from {} at run time",
                    names(at),
                    dedup(&coupled).join(", ")
                );
                // a coupled side along a periodic direction (a channel): no normal velocity in the
                // mean flow, but the sampled one the source sends is not zero
                if at.iter().all(|f| periodic[f.default_bin_axis()]) {
                    line.push_str(
                        " (along a periodic direction: zero in the mean flow, not in a sample)",
                    );
                }
                if ctx.case.schedule.mass_flux_correction {
                    line.push_str(", net flux zeroed (schedule.mass_flux_correction)");
                }
                line
            }
            _ => format!("{label} at {}", names(at)),
        };
        lines.push(line);
    }
    if !reflection {
        lines.push("no reflection: every side is periodic".into());
    }
    if !shear && reflection {
        lines.push("no adaptive shear force: no side asks for tangential forcing".into());
    }
    if !pressure && reflection {
        lines.push("no boundary pressure force: particles.pressure_force = false".into());
    }
    if !insertion {
        lines.push(
            "no insertion/deletion: no coupled side (walls, interfaces and periodic sides carry no normal flux)"
                .into(),
        );
    }
    lines.push(if r.body_force == [0.0, 0.0] {
        "no body force".into()
    } else {
        format!(
            "body force g = [{}, {}] (case units), uniform",
            r.body_force[0], r.body_force[1]
        )
    });
    Ok(lines)
}

/// `v` without repeats, in first-seen order.
fn dedup<'a>(v: &[&'a str]) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for s in v {
        if !out.contains(s) {
            out.push(s);
        }
    }
    out
}
