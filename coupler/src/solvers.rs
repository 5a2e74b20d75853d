//! The solvers of a case's regions: their executables, and what each says of its region
//! (`SOLVER validate`, docs/protocol.md §1), asked once per run or check and then passed to
//! whatever needs it (the plan, the τ from `target_ev`, the warm start).

use crate::error::{CouplerError, Result};
use proto::case::Case;
use proto::solver::RegionInfo;
use std::path::{Path, PathBuf};

/// Every region's executable and description, in the case's region order.
#[derive(Debug, Clone)]
pub struct Solvers {
    /// Executables.
    pub binaries: Vec<PathBuf>,
    /// What each solver said of its region.
    pub info: Vec<RegionInfo>,
}

impl Solvers {
    /// Resolve every region's executable (`overrides`: `--region NAME.binary=PATH`) and ask
    /// each to validate its region: before anything is created or spawned.
    pub fn fetch(case: &Case, overrides: &[(String, PathBuf)]) -> Result<Solvers> {
        for (name, _) in overrides {
            if case.region(name).is_none() {
                return Err(CouplerError::Usage(format!(
                    "--region {name}.binary=...: the case has no region `{name}` (regions: {})",
                    case.regions
                        .iter()
                        .map(|r| r.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
        let binaries = (0..case.regions.len())
            .map(|i| resolve_binary(case, i, overrides))
            .collect::<Result<Vec<_>>>()?;
        let info = binaries
            .iter()
            .enumerate()
            .map(|(i, b)| validate_region(case, i, b))
            .collect::<Result<Vec<_>>>()?;
        // the regions run at once: together within the machine's memory
        let total: f64 = info.iter().filter_map(|i| i.memory_bytes).sum();
        if let Some(mem) = proto::case::sizes::machine_memory() {
            if total > mem {
                use proto::case::sizes::gib;
                return Err(CouplerError::Proto(case.invalid(
                    "region",
                    format!(
                        "the regions together need about {} of memory, more than this machine's {}: make them smaller",
                        gib(total),
                        gib(mem)
                    ),
                )));
            }
        }
        Ok(Solvers { binaries, info })
    }
}

/// Find the executable for a region: an override, the case's `binary`, or the default name
/// next to the coupler executable, then on PATH.
pub fn resolve_binary(
    case: &Case,
    region: usize,
    overrides: &[(String, PathBuf)],
) -> Result<PathBuf> {
    let r = &case.regions[region];
    if let Some((_, p)) = overrides.iter().find(|(n, _)| *n == r.name) {
        return check_exe(&r.name, p.clone());
    }
    if let Some(b) = &r.binary {
        let p = Path::new(b);
        if p.components().count() > 1 {
            return check_exe(&r.name, case.resolve(b));
        }
        return which(&r.name, b);
    }
    match r.solver.default_binary() {
        Some(b) => which(&r.name, b),
        None => Err(CouplerError::Binary {
            region: r.name.clone(),
            binary: r.solver.to_string(),
            reason: "is a third-party solver: give its executable with `binary = \"PATH\"` in the region or --region NAME.binary=PATH".into(),
        }),
    }
}

/// Ask region `region`'s binary to check its own keys: `BINARY validate --case F --region R
/// [--set KEY=VALUE]...` (docs/protocol.md §1), exit 0 valid with the region's
/// [`RegionInfo`] on stdout (nothing: an empty one), 2 with the errors on stderr.
pub fn validate_region(case: &Case, region: usize, binary: &Path) -> Result<RegionInfo> {
    let name = &case.regions[region].name;
    let mut cmd = std::process::Command::new(binary);
    cmd.arg("validate")
        .arg("--case")
        .arg(&case.source_path)
        .arg("--region")
        .arg(name);
    for o in &case.overrides {
        cmd.arg("--set").arg(o);
    }
    let out = cmd.output().map_err(|e| CouplerError::Binary {
        region: name.clone(),
        binary: binary.display().to_string(),
        reason: format!("cannot run `validate`: {e}"),
    })?;
    if out.status.success() {
        let text = String::from_utf8_lossy(&out.stdout);
        if text.trim().is_empty() {
            return Ok(RegionInfo::default());
        }
        return serde_json::from_str(text.trim()).map_err(|e| CouplerError::Binary {
            region: name.clone(),
            binary: binary.display().to_string(),
            reason: format!(
                "`validate` printed no region description (one JSON object, docs/protocol.md \
                 §1): {e}"
            ),
        });
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let errors: Vec<&str> = stderr
        .lines()
        .map(|l| l.trim().trim_start_matches("error: "))
        .filter(|l| !l.is_empty())
        .collect();
    Err(CouplerError::RegionRejected {
        region: name.clone(),
        binary: binary.display().to_string(),
        status: out.status.to_string(),
        errors: errors.join("; "),
    })
}

fn check_exe(region: &str, p: PathBuf) -> Result<PathBuf> {
    if p.is_file() {
        Ok(p)
    } else {
        Err(CouplerError::Binary {
            region: region.into(),
            binary: p.display().to_string(),
            reason: if p.is_dir() {
                "is a directory, not an executable".into()
            } else {
                "no such file".into()
            },
        })
    }
}

fn which(region: &str, name: &str) -> Result<PathBuf> {
    if let Ok(me) = std::env::current_exe() {
        if let Some(dir) = me.parent() {
            for d in [Some(dir), dir.parent()].into_iter().flatten() {
                let p = d.join(name);
                if p.is_file() {
                    return Ok(p);
                }
            }
        }
    }
    if let Some(path) = std::env::var_os("PATH") {
        for d in std::env::split_paths(&path) {
            let p = d.join(name);
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(CouplerError::Binary {
        region: region.into(),
        binary: name.into(),
        reason: "not found next to the coupler or on PATH: build it (cargo build --release --workspace) or pass --region NAME.binary=PATH".into(),
    })
}
