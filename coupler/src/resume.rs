//! `coupler resume RUN_DIR [--set KEY=VALUE]...`: the checks that a checkpoint fits before a
//! run continues from it. Refused, with what differs: another checkpoint format, another
//! coupler build, a solver executable that changed, a case file whose text changed, a `--set`
//! that changes anything but when the phase in progress or a later one ends.

use crate::checkpoint::{build_id, check_changes, file_hash, Manifest};
use crate::error::{CouplerError, Result};
use crate::plan::Plan;
use crate::run_options::RunOptions;
use proto::Case;
use std::path::Path;

/// The case to continue (with the run's overrides and the new `set`) and the run options of
/// the resume (into `run_dir`, its binaries, its checkpoint interval).
pub fn prepare(run_dir: &Path, set: &[String]) -> Result<(Case, RunOptions)> {
    let m = Manifest::load(run_dir)?;
    let manifest_path = proto::checkpoint::dir(run_dir).join(crate::checkpoint::MANIFEST);
    let refuse = |reason: String| CouplerError::ResumeRefused {
        path: manifest_path.clone(),
        reason,
    };
    clean_dead_run(run_dir).map_err(refuse)?;
    let build = build_id()?;
    if build != m.build {
        return Err(refuse(format!(
            "written by {}, this is {build}: resume with the build that wrote the checkpoint",
            m.build
        )));
    }
    let text = std::fs::read(&m.case_path).map_err(|e| {
        refuse(format!(
            "cannot read the case file {}: {e} (the checkpointed text is in {})",
            m.case_path.display(),
            proto::checkpoint::dir(run_dir)
                .join(crate::checkpoint::CASE_COPY)
                .display()
        ))
    })?;
    let hash = format!("{:016x}", proto::checkpoint::content_hash(&text));
    if hash != m.case_hash {
        return Err(refuse(format!(
            "the case file {} changed since the checkpoint (the checkpointed text is in {}); change phase ends with --set instead",
            m.case_path.display(),
            proto::checkpoint::dir(run_dir)
                .join(crate::checkpoint::CASE_COPY)
                .display()
        )));
    }
    let old = Case::load_with(&m.case_path, &m.overrides)?;
    let mut all = m.overrides.clone();
    all.extend(set.iter().cloned());
    let new = Case::load_with(&m.case_path, &all)?;
    check_changes(&old, &new, m.phase_index)?;
    let overrides: Vec<(String, std::path::PathBuf)> = m
        .binaries
        .iter()
        .map(|b| (b.region.clone(), b.path.clone()))
        .collect();
    let plan = Plan::new(&new, &crate::solvers::Solvers::fetch(&new, &overrides)?)?;
    for (b, p) in m.binaries.iter().zip(&plan.regions) {
        let now = file_hash(&p.binary).map_err(|e| refuse(e.to_string()))?;
        if now != b.hash {
            return Err(refuse(format!(
                "region `{}`: the solver executable {} changed since the checkpoint (hash {} then, {now} now); resume with the build that wrote it",
                b.region,
                p.binary.display(),
                b.hash
            )));
        }
    }
    // every file of the checkpoint complete and undamaged before anything is started
    for f in std::iter::once(&m.coupler_file).chain(&m.region_files) {
        let path = proto::checkpoint::dir(run_dir).join(f);
        proto::checkpoint::read_verified(&path).map_err(|e| refuse(e.to_string()))?;
    }
    let opts = RunOptions {
        out: Some(run_dir.to_path_buf()),
        overrides,
        checkpoint: Some(m.every),
        resume: Some(m),
        // the folder holds the run being continued
        existing: crate::run_folder::Existing::Keep,
        ..Default::default()
    };
    Ok((new, opts))
}

/// The run that wrote the checkpoint (`processes.json`) must be gone: refuse while its coupler
/// still runs, else remove what it left in shared memory (a SIGKILLed run cannot clean up).
fn clean_dead_run(run_dir: &Path) -> std::result::Result<(), String> {
    let Ok(text) = std::fs::read_to_string(run_dir.join("processes.json")) else {
        return Ok(());
    };
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    if let Some(pid) = v["coupler"].as_u64() {
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let cmdline = String::from_utf8_lossy(&cmdline);
        let name = run_dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        if pid != u64::from(std::process::id())
            && cmdline.contains("coupler")
            && name.is_some_and(|n| cmdline.contains(&n))
        {
            return Err(format!(
                "the run is still in progress (coupler pid {pid}); stop it before resuming"
            ));
        }
    }
    if let Some(id) = v["run_id"].as_str() {
        let _ = proto::cleanup::remove_dead_nodes(id);
        proto::cleanup::remove_leftovers(id);
    }
    Ok(())
}
