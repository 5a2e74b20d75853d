//! Launching the solver processes of a run and keeping track of them. Dropping a [`Fleet`]
//! kills whatever is still running, so a failing run never leaves solvers behind.

use crate::error::{CouplerError, Result};
use crate::plan::Plan;
use proto::case::Case;
use std::fs::File;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The running solver processes of one run.
pub struct Fleet {
    children: Vec<Option<Child>>,
    names: Vec<String>,
    logs: Vec<PathBuf>,
}

impl Fleet {
    /// Start one process per region and replica: `<binary> --case CASE --region NAME --run-id
    /// ID --out DIR` (and `--replica K` for every copy of a region with `replicas` > 1), with
    /// stdout and stderr in `DIR/<instance>.log`. Processes are in case order, a region's
    /// replicas together ([`Case::process_count`]).
    pub fn spawn(case: &Case, plan: &Plan, run_id: &str, out: &Path) -> Result<Fleet> {
        let mut fleet = Fleet {
            children: Vec::new(),
            names: Vec::new(),
            logs: Vec::new(),
        };
        let case_path = case
            .source_path
            .canonicalize()
            .unwrap_or_else(|_| case.source_path.clone());
        for (i, r) in case.regions.iter().enumerate() {
            let bin = &plan.regions[i].binary;
            for k in 0..r.replicas.max(1) {
                let name = r.instance_name(k);
                let log = out.join(format!("{name}.log"));
                let output_err = |e: std::io::Error| CouplerError::Output {
                    path: log.clone(),
                    reason: e.to_string(),
                };
                let f = File::create(&log).map_err(output_err)?;
                let f2 = f.try_clone().map_err(output_err)?;
                let mut cmd = Command::new(bin);
                cmd.arg("--case")
                    .arg(&case_path)
                    .arg("--region")
                    .arg(&r.name)
                    .arg("--run-id")
                    .arg(run_id)
                    .arg("--out")
                    .arg(out);
                if r.replicas > 1 {
                    cmd.arg("--replica").arg(k.to_string());
                }
                let child = cmd
                    .args(
                        case.overrides
                            .iter()
                            .flat_map(|o| ["--set".to_string(), o.clone()]),
                    )
                    .stdin(Stdio::null())
                    .stdout(f)
                    .stderr(f2)
                    .spawn()
                    .map_err(|e| CouplerError::Launch {
                        region: name.clone(),
                        binary: bin.display().to_string(),
                        reason: e.to_string(),
                    })?;
                fleet.children.push(Some(child));
                fleet.names.push(name);
                fleet.logs.push(log);
            }
        }
        Ok(fleet)
    }

    /// Name of process `i` (the region's, or `NAME.rK` for its replica K).
    pub fn name(&self, i: usize) -> &str {
        &self.names[i]
    }

    /// Process ids by process name (None once exited).
    pub fn pids(&self) -> Vec<(String, Option<u32>)> {
        self.names
            .iter()
            .zip(&self.children)
            .map(|(n, c)| (n.clone(), c.as_ref().map(|c| c.id())))
            .collect()
    }

    /// The first process that has exited (its index), with a description of how and the tail of
    /// its log.
    pub fn exited(&mut self) -> Option<(usize, String)> {
        for i in 0..self.children.len() {
            let Some(c) = self.children[i].as_mut() else {
                continue;
            };
            if let Ok(Some(status)) = c.try_wait() {
                self.children[i] = None;
                return Some((i, format!("{}{}", describe_exit(status), self.log_tail(i))));
            }
        }
        None
    }

    /// Last lines of process `i`'s log, formatted for an error message; a panic or error line
    /// above them (hidden by a backtrace) comes first.
    pub fn log_tail(&self, i: usize) -> String {
        let text = std::fs::read_to_string(&self.logs[i]).unwrap_or_default();
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        if lines.is_empty() {
            return String::new();
        }
        let start = lines.len().saturating_sub(6);
        let cause = lines[..start]
            .iter()
            .rposition(|l| l.contains("panicked at") || l.starts_with("error"))
            .map(|k| {
                // the panic message is the line after `panicked at`
                let end = (k + 2).min(start);
                format!("\n    {}\n    ...", lines[k..end].join("\n    "))
            })
            .unwrap_or_default();
        format!(
            "\n  last lines of {}:{cause}\n    {}",
            self.logs[i].display(),
            lines[start..].join("\n    ")
        )
    }

    /// Wait up to `grace` for every process to exit by itself, then kill the rest.
    pub fn wait_all(&mut self, grace: Duration) {
        let t0 = Instant::now();
        loop {
            let mut running = false;
            for c in self.children.iter_mut() {
                if let Some(ch) = c.as_mut() {
                    match ch.try_wait() {
                        Ok(Some(_)) | Err(_) => *c = None,
                        Ok(None) => running = true,
                    }
                }
            }
            if !running || t0.elapsed() >= grace {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.kill_all();
    }

    /// SIGKILL every process still running (a stopped one included) and reap it.
    pub fn kill_all(&mut self) {
        for c in self.children.iter_mut() {
            if let Some(mut ch) = c.take() {
                let _ = ch.kill();
                let _ = ch.wait();
            }
        }
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        self.kill_all();
    }
}

fn describe_exit(status: std::process::ExitStatus) -> String {
    if let Some(sig) = status.signal() {
        let name = match sig {
            9 => " (SIGKILL)",
            11 => " (SIGSEGV)",
            6 => " (SIGABRT)",
            15 => " (SIGTERM)",
            2 => " (SIGINT)",
            _ => "",
        };
        format!("process was killed by signal {sig}{name}")
    } else {
        match status.code() {
            Some(0) => "process exited (code 0) before the run was finished".into(),
            Some(c) => format!("process exited with code {c}"),
            None => "process exited".into(),
        }
    }
}
