//! Helpers for the integration tests: find the workspace binaries, run the coupler on a case,
//! read its run folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A case file of `cases/`.
pub fn case(name: &str) -> PathBuf {
    root().join("cases").join(name)
}

/// The folder holding the workspace binaries of the profile the tests were built with.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("deps dir");
    deps.parent().expect("profile dir").to_path_buf()
}

/// Path of a workspace binary; builds the binaries if they are missing (e.g. `cargo test -p tests`).
pub fn bin(name: &str) -> PathBuf {
    let p = bin_dir().join(name);
    if !p.is_file() {
        let release = bin_dir().ends_with("release");
        let mut c = Command::new(env!("CARGO"));
        c.args(["build", "--workspace", "--bins"])
            .current_dir(root());
        if release {
            c.arg("--release");
        }
        let st = c.status().expect("cargo build");
        assert!(st.success(), "building the workspace binaries failed");
    }
    assert!(p.is_file(), "{} not found after building", p.display());
    p
}

/// A fresh, empty output folder under the target dir.
pub fn out_dir(tag: &str) -> PathBuf {
    let d = bin_dir()
        .join("test-runs")
        .join(format!("{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create out dir");
    d
}

/// The coupler binary as a command. `CARGO` is removed from its environment: under `cargo
/// test` it is set, and the coupler would take itself to run under `cargo run` and rebuild the
/// solvers in the middle of the test.
pub fn coupler() -> Command {
    let mut c = Command::new(bin("coupler"));
    c.env_remove("CARGO");
    c
}

/// `coupler run CASE --out OUT --quiet` with the regions `stand_ins` run by the protocol
/// stand-in `fault-solver`, which `TD_FAULT=fault` makes misbehave in region `region` (the
/// faults are listed in tests/src/bin/fault-solver.rs).
pub fn fault_run(
    case: &Path,
    out: &Path,
    stand_ins: &[&str],
    fault: &str,
    region: &str,
) -> Command {
    let f = bin("fault-solver");
    let mut c = coupler();
    c.arg("run").arg(case).arg("--out").arg(out).arg("--quiet");
    for r in stand_ins {
        c.args(["--region", &format!("{r}.binary={}", f.display())]);
    }
    c.env("TD_FAULT", fault).env("TD_FAULT_REGION", region);
    c
}

/// Run `coupler run CASE --out OUT --quiet [extra]`.
pub fn coupler_run(case: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut c = coupler();
    c.arg("run")
        .arg(case)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra);
    // make sure every solver binary exists before the coupler looks for them
    for b in ["ns-solver", "fault-solver"] {
        let _ = bin(b);
    }
    c.output().expect("spawn coupler")
}

/// Parse `summary.json` of a run folder.
pub fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", out.join("summary.json").display()));
    serde_json::from_str(&text).expect("summary.json parses")
}

/// Print a finished command's output (for failing assertions).
pub fn show(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Read a cut CSV into (header, rows).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// Whether a process is alive (signal 0).
pub fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
        && std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map(|s| !s.contains(") Z "))
            .unwrap_or(false)
}

/// Standard errors allowed on an averaged profile.
pub const PROFILE_K: f64 = 4.0;

/// Largest plausible `total_se_rel` of a test-sized coupled case: the largest measured is 3.3%
/// of u_max (`poiseuille-small`); a coupling gone wrong must not widen its own tolerance.
pub const MAX_TOTAL_SE: f64 = 0.05;

/// Tolerance on the L∞ error of an averaged profile (`errors.<cut>` of summary.json): the
/// systematic allowance `tolerance` (the 2% or 3% of U) plus [`PROFILE_K`] standard
/// errors of the worst point, `total_se_rel`: the sampling error (Eqs. 1–2), the coupling
/// noise of the averaging phase and what the average keeps of the slow Schwarz mode, as the run
/// measured them (README, "errors.<cut>"). The slow-mode part is in effect one Gaussian
/// variable with the mode's shape, so 4 of its standard errors leave room for the ~25%
/// uncertainty of the estimate itself (σ_s from ~100 windows, τ_s from one start-up).
pub fn profile_bound(e: &serde_json::Value, tolerance: f64) -> f64 {
    let se = e["total_se_rel"].as_f64().expect("total_se_rel");
    assert!(
        se > 0.0 && se < MAX_TOTAL_SE,
        "implausible standard error of the averaged profile {se} of U: {e}"
    );
    tolerance + PROFILE_K * se
}

/// The slow Schwarz mode's relaxation time of a channel of width `h` and viscosity `nu`, where
/// the fit finds one, must lie within [0.25, 4] × H²/(π²ν), the channel's slowest diffusive
/// mode, at whose pace the coupled start-up relaxes. Over 8 seeds each of `couette-small` and
/// `poiseuille-small` the fit gave 1.19 ± 0.43 and 1.14 ± 0.49 times it (range 0.56–2.14: one
/// start-up per run, with the wandering mode on its tail), so the bounds catch a fit gone
/// wrong, not the scatter. A start-up that shows no clean decay (one boundary only, as in the
/// DPD | NS channels, whose single start-up is on some CPUs too noisy for the fit) leaves τ_s
/// unknown; then what the average keeps of the slow mode must be the conservative σ_s itself
/// (README, `slow_mode_se_rel`), so the test's bound only widens.
pub fn check_slow_mode_time(e: &serde_json::Value, h: f64, nu: f64) {
    let Some(t) = e["slow_mode_time"].as_f64() else {
        let (kept, sd) = (
            e["slow_mode_se_rel"].as_f64().expect("slow_mode_se_rel"),
            e["slow_mode_rel"].as_f64().expect("slow_mode_rel"),
        );
        println!("slow mode: relaxation time not found; the average keeps σ_s = {sd:.2e} U");
        assert_eq!(
            kept, sd,
            "without τ_s the slow mode must count in full: {e}"
        );
        return;
    };
    let diffusive = h * h / (std::f64::consts::PI.powi(2) * nu);
    println!(
        "slow mode: relaxation time {t:.1} = {:.2} H²/(π²ν)",
        t / diffusive
    );
    assert!(
        t > 0.25 * diffusive && t < 4.0 * diffusive,
        "slow-mode relaxation time {t} against H²/(π²ν) = {diffusive}: {e}"
    );
}
