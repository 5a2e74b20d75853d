//! The case file: a TOML description of one coupled run (regions, boundaries, schedule,
//! phases, cuts and their references). Loaded and validated by [`Case::load`]; every solver
//! binary reads its own region from the same file.
//!
//! Coordinates and velocities in the file are in the case's common units (ARCHITECTURE.md §4); a
//! region may state its own units, in which case [`crate::units::UnitMap`] converts.

mod output_keys;
mod overrides;
mod schema;
pub mod sizes;
mod solver_name;
mod validate;

pub use schema::*;
pub use solver_name::{SolverKind, SolverName};

use crate::error::{ProtoError, Result};
use std::path::{Path, PathBuf};

/// The only case-file version this build understands.
pub const CASE_VERSION: u32 = 1;

impl Case {
    /// Read, parse and validate a case file. Errors name the file, the key and the reason.
    pub fn load(path: &Path) -> Result<Case> {
        let text = std::fs::read_to_string(path).map_err(|source| ProtoError::CaseRead {
            path: path.to_path_buf(),
            source,
        })?;
        Case::from_toml(&text, path)
    }

    /// Read a case file and apply `KEY=VALUE` overrides (see `--set`) before validating. An
    /// error that an override brings in names that `--set`, not a line of the file.
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<Case> {
        let text = std::fs::read_to_string(path).map_err(|source| ProtoError::CaseRead {
            path: path.to_path_buf(),
            source,
        })?;
        if overrides.is_empty() {
            return Case::from_toml(&text, path);
        }
        let parse_error = |message: String| ProtoError::CaseParse {
            path: path.to_path_buf(),
            message: message.trim_end().to_string(),
        };
        let original: toml::Value =
            toml::from_str(&text).map_err(|e| parse_error(format!("{e}")))?;
        let mut doc = original.clone();
        overrides::apply(&mut doc, overrides, path)?;
        let mut case: Case = match doc.try_into() {
            Ok(c) => c,
            Err(e) => {
                // the file alone (with its line numbers), then one override after the other
                toml::from_str::<Case>(&text).map_err(|e| parse_error(format!("{e}")))?;
                let mut doc = original;
                for o in overrides {
                    overrides::apply(&mut doc, std::slice::from_ref(o), path)?;
                    if let Err(e) = doc.clone().try_into::<Case>() {
                        return Err(parse_error(format!(
                            "--set {o}: {}",
                            e.to_string().trim_end().replace('\n', " ")
                        )));
                    }
                }
                return Err(parse_error(format!("with the --set overrides: {e}")));
            }
        };
        case.source_path = path.to_path_buf();
        case.overrides = overrides.to_vec();
        case.finish()?;
        Ok(case)
    }

    /// This case with the keys `sets` (all of its `--set` overrides, old and new): the file is
    /// read again with them, which validates them, and `take` copies from that reading into a
    /// copy of this case what the caller asks for; the rest stays as it is in memory.
    pub fn with_sets(
        &self,
        sets: Vec<String>,
        take: impl FnOnce(&mut Case, &Case),
    ) -> Result<Case> {
        let reloaded = Case::load_with(&self.source_path, &sets)?;
        let mut out = self.clone();
        take(&mut out, &reloaded);
        out.overrides = sets;
        Ok(out)
    }

    /// Parse and validate case text; `path` is used for messages and to resolve relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Case> {
        let mut case: Case = toml::from_str(text).map_err(|e| ProtoError::CaseParse {
            path: path.to_path_buf(),
            message: format!("{e}").trim_end().to_string(),
        })?;
        case.source_path = path.to_path_buf();
        case.finish()?;
        Ok(case)
    }

    /// What every load does after parsing: the geometry of format 1, then every rule.
    fn finish(&mut self) -> Result<()> {
        self.read_geometry()?;
        validate::validate(self)?;
        output_keys::validate(self)
    }

    /// Read the geometry that case format 1 wrote among the solver keys: an excluded
    /// rectangle as `ns.exclude` instead of the region's `exclude`.
    fn read_geometry(&mut self) -> Result<()> {
        for i in 0..self.regions.len() {
            let r = &self.regions[i];
            let Some(x) = r.solver_keys.get("ns").and_then(|ns| ns.get("exclude")) else {
                continue;
            };
            let key = format!("region[{i}] ({}).ns.exclude", r.name);
            if r.excluded.is_some() {
                return Err(self.invalid(
                    key,
                    "the region also has `exclude`: give the excluded rectangle once, as the \
                     region's `exclude` (ns.exclude is the older spelling)",
                ));
            }
            let x: Exclude = self.parse_key(key, x)?;
            self.regions[i].excluded = Some(x);
            self.regions[i].exclude_written_as = "ns.exclude";
        }
        Ok(())
    }

    /// The directory relative paths in the case are resolved against.
    pub fn base_dir(&self) -> PathBuf {
        self.source_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    }

    /// Resolve a path written in the case file (relative to the case file's directory).
    pub fn resolve(&self, p: &str) -> PathBuf {
        let path = Path::new(p);
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.base_dir().join(path)
        }
    }

    /// Region by name.
    pub fn region(&self, name: &str) -> Option<&Region> {
        self.regions.iter().find(|r| r.name == name)
    }

    /// Solver processes of a run: every region's replicas.
    pub fn process_count(&self) -> usize {
        self.regions
            .iter()
            .map(|r| r.replicas.max(1) as usize)
            .sum()
    }

    /// Index of a region by name.
    pub fn region_index(&self, name: &str) -> Option<usize> {
        self.regions.iter().position(|r| r.name == name)
    }

    /// The value `v` of key `key` as a solver's own type `T` (serde); a wrong type or an
    /// unknown field is an error naming the file and `key`.
    pub fn parse_key<T: serde::de::DeserializeOwned>(
        &self,
        key: impl Into<String>,
        v: &toml::Value,
    ) -> Result<T> {
        v.clone()
            .try_into()
            .map_err(|e| self.invalid(key, e.to_string().trim_end().replace('\n', " ")))
    }

    /// Region `index`'s solver-owned key `name` (e.g. `particles`, or a third-party solver's
    /// own table) as `T`, by [`Case::parse_key`]; None when the region has no such key.
    pub fn solver_key<T: serde::de::DeserializeOwned>(
        &self,
        index: usize,
        name: &str,
    ) -> Result<Option<T>> {
        let r = &self.regions[index];
        r.solver_keys
            .get(name)
            .map(|v| self.parse_key(format!("region[{index}] ({}).{name}", r.name), v))
            .transpose()
    }

    /// The error of key `key` of this case, for `reason` (file, key and reason in the message).
    pub fn invalid(&self, key: impl Into<String>, reason: impl Into<String>) -> ProtoError {
        ProtoError::CaseInvalid {
            path: self.source_path.clone(),
            key: key.into(),
            reason: reason.into(),
        }
    }
}
