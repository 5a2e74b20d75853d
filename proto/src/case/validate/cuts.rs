//! The `[[cut]]` sections and their references.

use super::rules::{existing_file, points_in_range, positive};
use crate::case::{Case, Reference};
use crate::error::Result;
use std::collections::HashSet;

pub(super) fn check(case: &Case) -> Result<()> {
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
