//! Command-line overrides of case keys: `--set schedule.mode=concurrent`,
//! `--set region.middle.dt=0.01`, `--set phase.steady.max_iterations=100`. Arrays of tables
//! (`region`, `phase`, `cut`) are addressed by the element's `name`.

use crate::error::{ProtoError, Result};
use std::path::Path;
use toml::Value;

/// Apply `key=value` overrides to parsed case TOML.
pub fn apply(doc: &mut Value, overrides: &[String], path: &Path) -> Result<()> {
    for o in overrides {
        let bad = |reason: String| ProtoError::CaseInvalid {
            path: path.to_path_buf(),
            key: o.clone(),
            reason,
        };
        let (key, raw) = o
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=VALUE, e.g. schedule.mode=concurrent".into()))?;
        let value = parse_value(raw.trim());
        let parts: Vec<&str> = key.trim().split('.').collect();
        let mut cur = &mut *doc;
        let mut i = 0;
        while i < parts.len() - 1 {
            let p = parts[i];
            let next = cur
                .as_table_mut()
                .ok_or_else(|| bad(format!("`{}` is not a table", parts[..i].join("."))))?
                .get_mut(p)
                .ok_or_else(|| bad(format!("no key `{}` in the case", parts[..=i].join("."))))?;
            if let Value::Array(items) = next {
                let name = parts.get(i + 1).ok_or_else(|| {
                    bad(format!(
                        "`{p}` is a list: address an element by name, e.g. {p}.NAME.key"
                    ))
                })?;
                let names: Vec<String> = items
                    .iter()
                    .filter_map(|t| t.get("name").and_then(Value::as_str).map(str::to_string))
                    .collect();
                cur = items
                    .iter_mut()
                    .find(|t| t.get("name").and_then(Value::as_str) == Some(name))
                    .ok_or_else(|| {
                        bad(format!(
                            "no {p} named `{name}` (have: {})",
                            names.join(", ")
                        ))
                    })?;
                i += 2;
            } else {
                cur = next;
                i += 1;
            }
        }
        let last = parts[parts.len() - 1];
        cur.as_table_mut()
            .ok_or_else(|| {
                bad(format!(
                    "`{}` is not a table",
                    parts[..parts.len() - 1].join(".")
                ))
            })?
            .insert(last.to_string(), value);
    }
    Ok(())
}

/// A TOML value if it parses as one (number, bool, string, array, inline table), else a bare string.
fn parse_value(raw: &str) -> Value {
    let wrapped = format!("v = {raw}");
    match wrapped.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(raw.to_string())),
        Err(_) => Value::String(raw.to_string()),
    }
}
