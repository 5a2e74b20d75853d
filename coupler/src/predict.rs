//! `coupler check --predict`: the wall time of a case on this machine, from a short probe run
//! of the case itself (its first phase for a few iterations after two of warm-up), or from the
//! probe cached
//! for the same case, binaries, CPU and core count.
//!
//! One iteration of a phase costs t_it = o + Σ_r n_r c_r (sequential schedule; max_r n_r c_r
//! when the regions advance concurrently), with n_r the region's steps per exchange in that
//! phase, c_r its measured compute time per step, and o the measured exchange overhead per
//! iteration; a run costs the probe's start-up plus Σ_phases N_phase t_it.

use crate::error::{CouplerError, Result};
use crate::plan::Plan;
use crate::run::run_case;
use crate::run_options::RunOptions;
use proto::case::{Case, Mode, Reference, Until};
use std::path::{Path, PathBuf};

/// What the probe measured.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Probe {
    /// Iterations the probe ran.
    pub iterations: u64,
    /// The warm start (if the case has one), launch to the first exchange and the final output,
    /// seconds.
    pub startup_s: f64,
    /// Compute seconds per time step, per region (case order).
    pub step_s: Vec<f64>,
    /// Exchange overhead per iteration, seconds.
    pub overhead_s: f64,
    /// When it was measured (Unix seconds).
    pub measured_at_unix: f64,
}

/// The prediction for one phase.
#[derive(Debug, Clone)]
pub struct PhaseCost {
    /// Phase name.
    pub name: String,
    /// Fewest and most iterations the phase may run.
    pub iterations: (u64, u64),
    /// Seconds per iteration.
    pub iteration_s: f64,
    /// Per region: compute seconds per iteration.
    pub region_s: Vec<f64>,
}

/// The prediction for a case.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// The probe it rests on.
    pub probe: Probe,
    /// Whether the probe came from the cache.
    pub cached: bool,
    /// Per phase.
    pub phases: Vec<PhaseCost>,
}

impl Prediction {
    /// Predicted total wall time, seconds: (fewest iterations, most iterations).
    pub fn total_s(&self) -> (f64, f64) {
        let (mut lo, mut hi) = (self.probe.startup_s, self.probe.startup_s);
        for p in &self.phases {
            lo += p.iterations.0 as f64 * p.iteration_s;
            hi += p.iterations.1 as f64 * p.iteration_s;
        }
        (lo, hi)
    }

    /// The lines `coupler check --predict` prints.
    pub fn describe(&self, case: &Case) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "predicted wall time on this machine ({} probe of {} iterations): start-up {:.1} s, exchange overhead {:.3} s per iteration",
            if self.cached { "cached" } else { "measured" },
            self.probe.iterations,
            self.probe.startup_s,
            self.probe.overhead_s
        );
        for p in &self.phases {
            let regions: Vec<String> = case
                .regions
                .iter()
                .zip(&p.region_s)
                .map(|(r, t)| format!("{} {:.3}", r.name, t))
                .collect();
            let (lo, hi) = p.iterations;
            let count = if lo == hi {
                format!("{lo} iterations: {:.0} s", lo as f64 * p.iteration_s)
            } else {
                format!(
                    "{lo}–{hi} iterations: {:.0}–{:.0} s",
                    lo as f64 * p.iteration_s,
                    hi as f64 * p.iteration_s
                )
            };
            let _ = writeln!(
                s,
                "    phase {:<12} {:.3} s per iteration ({}), {}",
                p.name,
                p.iteration_s,
                regions.join(", "),
                count
            );
        }
        let (lo, hi) = self.total_s();
        if (hi - lo).abs() < 0.5 {
            let _ = writeln!(s, "    total {:.0} s ({:.1} min)", lo, lo / 60.0);
        } else {
            let _ = writeln!(
                s,
                "    total {:.0}–{:.0} s ({:.1}–{:.1} min; the transient ends when it settles)",
                lo,
                hi,
                lo / 60.0,
                hi / 60.0
            );
        }
        s
    }
}

/// Fewest and most iterations of phase `p`.
fn iteration_range(case: &Case, p: usize) -> (u64, u64) {
    let ph = &case.phases[p];
    match ph.until {
        Until::Iterations => (ph.max_iterations, ph.max_iterations),
        _ => (
            ph.min_iterations.clamp(1, ph.max_iterations),
            ph.max_iterations,
        ),
    }
}

/// The cost of every phase of `case` from `probe`.
pub fn predict(case: &Case, plan: &Plan, probe: Probe, cached: bool) -> Prediction {
    let concurrent = case.schedule.mode == Mode::Concurrent;
    let phases = (0..case.phases.len())
        .map(|p| {
            let region_s: Vec<f64> = plan
                .regions
                .iter()
                .zip(&probe.step_s)
                .map(|(r, c)| r.steps[p] as f64 * c)
                .collect();
            let compute = if concurrent {
                region_s.iter().cloned().fold(0.0, f64::max)
            } else {
                region_s.iter().sum()
            };
            PhaseCost {
                name: case.phases[p].name.clone(),
                iterations: iteration_range(case, p),
                iteration_s: probe.overhead_s + compute,
                region_s,
            }
        })
        .collect();
    Prediction {
        probe,
        cached,
        phases,
    }
}

/// Iterations of the probe's warm-up phase: the first exchanges after the random fill run
/// slower (list rebuilds while the fill relaxes) and are counted with the start-up.
const WARMUP: u64 = 2;

/// The probe case: the first phase for [`WARMUP`] and then `iterations` iterations; its cuts
/// and maps (their output is part of the start-up cost) except those whose reference is
/// another case's run.
fn probe_case(case: &Case, iterations: u64) -> Case {
    let mut c = case.clone();
    c.phases.truncate(1);
    let ph = &mut c.phases[0];
    ph.min_iterations = 0;
    ph.until = Until::Iterations;
    ph.average = false;
    // τ was set from the target before the probe (`phase.NAME.tau` names the file's phases)
    ph.target_ev = None;
    let mut probe = ph.clone();
    ph.name = "warmup".into();
    ph.max_iterations = WARMUP;
    probe.name = "probe".into();
    probe.max_iterations = iterations;
    c.phases.push(probe);
    c.cuts
        .retain(|cut| !matches!(cut.reference, Some(Reference::Case { .. })));
    c
}

/// Cache key: the probe case, the binaries (path, size, modification time), the CPU and the
/// core count.
fn cache_key(probe: &Case, plan: &Plan) -> String {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    serde_json::to_string(probe)
        .unwrap_or_default()
        .hash(&mut h);
    let exe = std::env::current_exe().ok();
    for b in plan.regions.iter().map(|r| r.binary.clone()).chain(exe) {
        b.hash(&mut h);
        if let Ok(m) = std::fs::metadata(&b) {
            m.len().hash(&mut h);
            if let Ok(t) = m.modified() {
                t.hash(&mut h);
            }
        }
    }
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(str::to_string)
        })
        .unwrap_or_default();
    cpu.hash(&mut h);
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .hash(&mut h);
    format!("{:016x}", h.finish())
}

/// Where probes are cached: `$TD_CACHE_DIR`, else `$XDG_CACHE_HOME/triple-decker`, else
/// `~/.cache/triple-decker`, each with `predict/`.
fn cache_dir() -> Option<PathBuf> {
    Some(proto::cache::dir().join("predict"))
}

fn read_cached(path: &Path, iterations: u64) -> Option<Probe> {
    let p: Probe = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    (p.iterations == iterations && p.step_s.iter().all(|c| c.is_finite())).then_some(p)
}

/// Measure (or load from the cache unless `fresh`) the probe of `case`; `interrupted` stops it
/// as it stops a run (solvers ended, shared memory removed).
pub fn probe(
    case: &Case,
    plan: &Plan,
    overrides: &[(String, PathBuf)],
    iterations: u64,
    fresh: bool,
    interrupted: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
) -> Result<(Probe, bool)> {
    if iterations == 0 {
        return Err(CouplerError::Usage(
            "--probe-iterations must be at least 1".into(),
        ));
    }
    let pc = probe_case(case, iterations);
    let cached = cache_dir().map(|d| d.join(format!("{}.json", cache_key(&pc, plan))));
    if !fresh {
        if let Some(p) = cached.as_deref().and_then(|p| read_cached(p, iterations)) {
            return Ok((p, true));
        }
    }
    let out = std::env::temp_dir().join(format!("triple-decker-probe-{}", std::process::id()));
    let opts = RunOptions {
        out: Some(out.clone()),
        overrides: overrides.to_vec(),
        progress: false,
        interrupted,
        checkpoint: None,
        resume: None,
        existing: crate::run_folder::Existing::Clear,
    };
    let outcome = run_case(&pc, &opts);
    let _ = std::fs::remove_dir_all(&out);
    let report = outcome?.report;
    if report.status != "converged" {
        return Err(CouplerError::Probe {
            reason: format!(
                "the probe run of {} iterations ended `{}`: {}",
                iterations,
                report.status,
                report.error.as_deref().unwrap_or("no reason given")
            ),
        });
    }
    // a probe that ran anything but its own phases measured another case
    if report.iterations != WARMUP + iterations {
        return Err(CouplerError::Probe {
            reason: format!(
                "the probe ran {} iterations, not its {WARMUP} + {iterations}: its phases were \
                 replaced on the way to the run (a bug; please report it)",
                report.iterations
            ),
        });
    }
    // the probe phase's wall time per iteration, split between the regions by their compute
    // time over the whole probe and the exchange overhead by its share of the coupled time
    let n = iterations as f64;
    let wall_of = |name: &str| report.phase_wall_s.get(name).copied().unwrap_or(0.0);
    let t_it = wall_of("probe") / n;
    let compute: Vec<f64> = report.regions.iter().map(|r| r.compute_s).collect();
    let critical = if case.schedule.mode == Mode::Concurrent {
        compute.iter().cloned().fold(0.0, f64::max)
    } else {
        compute.iter().sum()
    };
    let coupled: f64 = report.phase_wall_s.values().sum();
    let overhead = if coupled > 0.0 {
        ((coupled - critical) / coupled).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let steps = &plan.regions;
    let step_s: Vec<f64> = compute
        .iter()
        .zip(steps)
        .map(|(c, r)| {
            let n_r = r.steps[0] as f64;
            if critical > 0.0 && n_r > 0.0 {
                (1.0 - overhead) * t_it * c / critical / n_r
            } else {
                0.0
            }
        })
        .collect();
    let warmup_excess = (wall_of("warmup") - WARMUP as f64 * t_it).max(0.0);
    // the warm start runs before the run proper, outside its wall time
    let warm_s = report.warm_start.as_ref().map_or(0.0, |w| w.wall_s);
    let p = Probe {
        iterations,
        startup_s: (report.wall_s - coupled).max(0.0) + warmup_excess + warm_s,
        step_s,
        overhead_s: overhead * t_it,
        measured_at_unix: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0),
    };
    if let Some(path) = cached {
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        if let Ok(text) = serde_json::to_vec_pretty(&p) {
            let _ = std::fs::write(&path, text);
        }
    }
    Ok((p, false))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// t_it = o + Σ n_r c_r, and the total adds the start-up and N_phase t_it.
    #[test]
    fn sums_the_phases() {
        let case = Case::load_with(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/couette-small.toml"),
            &[],
        )
        .expect("couette-small loads");
        let solvers = crate::solvers::Solvers::fetch(&case, &[]).expect("the solvers answer");
        let plan = Plan::new(&case, &solvers).expect("plan");
        let probe = Probe {
            iterations: 3,
            startup_s: 2.0,
            step_s: vec![1e-3; case.regions.len()],
            overhead_s: 0.01,
            measured_at_unix: 0.0,
        };
        let pr = predict(&case, &plan, probe, false);
        let mut want = 2.0;
        for (i, (p, ph)) in pr.phases.iter().zip(&case.phases).enumerate() {
            let steps: u64 = plan.regions.iter().map(|r| r.steps[i]).sum();
            assert!((p.iteration_s - (0.01 + steps as f64 * 1e-3)).abs() < 1e-12);
            want += ph.max_iterations as f64 * p.iteration_s;
        }
        let (lo, hi) = pr.total_s();
        assert!((hi - want).abs() < 1e-9, "{hi} vs {want}");
        assert!(lo <= hi);
    }
}
