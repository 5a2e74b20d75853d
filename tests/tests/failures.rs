//! Failure handling (issue 2, item 6): a solver that exits non-zero, reports an error, panics,
//! is killed (SIGKILL) or hangs (stopped, or stuck inside a step) is detected within 5 s; the
//! coupler stops the others, names the failed region and the reason, exits non-zero and leaves
//! no iceoryx2 files of its run; two runs at once do not interfere; a malformed case is
//! rejected before anything is spawned.
//!
//! The stand-in solver is `fault-solver` (tests/src/bin), which speaks the real protocol.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tests::*;

/// Hang detection: the case's deadline (schedule.timeout_s, default 4 s) plus the coupler's
/// wake period (0.1 s) and process teardown; the issue asks for detection within 5 s.
const DETECT: Duration = Duration::from_secs(5);

fn fault_args() -> Vec<String> {
    let f = bin("fault-solver");
    ["top", "middle", "bottom"]
        .iter()
        .flat_map(|r| {
            [
                "--region".to_string(),
                format!("{r}.binary={}", f.display()),
            ]
        })
        .collect()
}

fn coupler(out: &Path, fault: &str, region: &str) -> Command {
    let mut c = tests::coupler();
    c.arg("run")
        .arg(case("ns-ns-couette.toml"))
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(fault_args())
        .env("TD_FAULT", fault)
        .env("TD_FAULT_REGION", region)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn solver_pids(out: &Path) -> Vec<(String, u32)> {
    let text = std::fs::read_to_string(out.join("processes.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    v["regions"]
        .as_object()
        .map(|m| {
            m.iter()
                .map(|(k, p)| (k.clone(), p.as_u64().unwrap_or(0) as u32))
                .collect()
        })
        .unwrap_or_default()
}

fn run_id(out: &Path) -> String {
    summary(out)["run_id"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// After a failed run: every solver process is gone and no file of the run is left.
fn assert_clean(out: &Path) {
    for (r, pid) in solver_pids(out) {
        assert!(!alive(pid), "solver {r} (pid {pid}) is still running");
    }
    let id = run_id(out);
    assert!(!id.is_empty(), "summary.json names the run id");
    let left = proto::cleanup::leftover_files(&id);
    assert!(left.is_empty(), "files of run {id} left behind: {left:?}");
}

/// The failure tests run one at a time: each spawns a coupler and three solvers, and on a
/// loaded 2-core machine running them together only measures the scheduler.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|p| p.into_inner())
}

/// Seconds from the moment the fault-solver failed (it notes the time in the run folder) to
/// the moment the coupler detected it (summary.json `failed_at_unix`).
fn detection_delay(out: &Path, region: &str) -> Duration {
    let fault: f64 = std::fs::read_to_string(out.join(format!("fault-{region}.time")))
        .expect("fault-solver noted the time of the fault")
        .trim()
        .parse()
        .expect("a number");
    let detected = summary(out)["failed_at_unix"]
        .as_f64()
        .expect("failed_at_unix");
    Duration::from_secs_f64((detected - fault).max(0.0))
}

fn expect_failure(fault: &str, region: &str, needle: &str) -> (String, Duration, PathBuf) {
    let _guard = serial();
    let out = out_dir(&format!("fail-{}", fault.replace(':', "-")));
    let o = coupler(&out, fault, region).output().expect("coupler runs");
    let text = show(&o);
    assert!(!o.status.success(), "coupler must exit non-zero:\n{text}");
    assert!(
        text.contains(&format!("region `{region}` failed")),
        "names the region:\n{text}"
    );
    assert!(text.contains(needle), "says why ({needle}):\n{text}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().unwrap_or_default().contains(region));
    assert_clean(&out);
    let took = detection_delay(&out, region);
    (text, took, out)
}

#[test]
fn solver_exit_is_detected() {
    let (_, took, _) = expect_failure("exit:2", "middle", "exited with code 3");
    assert!(took < DETECT, "took {took:?}");
}

#[test]
fn solver_error_is_reported_with_its_message() {
    expect_failure("error:2", "bottom", "injected failure at advance 2");
}

#[test]
fn solver_panic_is_reported() {
    expect_failure("panic:1", "top", "panicked: injected panic");
}

#[test]
fn solver_stuck_in_a_step_is_detected_by_the_deadline() {
    let (_, took, _) = expect_failure("hang:2", "middle", "hung or stopped");
    assert!(took < DETECT, "detected after {took:?}");
}

fn wait_for_pids(out: &Path) -> Vec<(String, u32)> {
    let t0 = Instant::now();
    loop {
        let p = solver_pids(out);
        if p.len() == 3 {
            return p;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "processes.json never appeared"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn signal(pid: u32, sig: &str) {
    let st = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(pid.to_string())
        .status()
        .expect("kill");
    assert!(st.success());
}

fn kill_or_stop(sig: &str, needle: &str) {
    let _guard = serial();
    let out = out_dir(&format!("sig-{sig}"));
    let child = coupler(&out, "slow:20", "").spawn().expect("coupler runs");
    let pids = wait_for_pids(&out);
    std::thread::sleep(Duration::from_millis(600)); // well into the iterations
    let (_, victim) = pids
        .iter()
        .find(|(r, _)| r == "middle")
        .cloned()
        .expect("middle");
    let signalled = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("clock")
        .as_secs_f64();
    signal(victim, sig);
    let o = child.wait_with_output().expect("coupler finishes");
    let text = show(&o);
    if sig == "STOP" {
        // a stopped process is still reaped by the coupler's SIGKILL
        let _ = Command::new("kill")
            .arg("-CONT")
            .arg(victim.to_string())
            .status();
    }
    assert!(!o.status.success(), "{text}");
    assert!(text.contains("region `middle` failed"), "{text}");
    assert!(text.contains(needle), "{text}");
    let detected = summary(&out)["failed_at_unix"]
        .as_f64()
        .expect("failed_at_unix");
    let took = Duration::from_secs_f64((detected - signalled).max(0.0));
    assert!(took < DETECT, "detected after {took:?}");
    assert_clean(&out);
}

#[test]
fn killed_solver_is_detected_and_everything_cleaned() {
    kill_or_stop("KILL", "killed by signal 9");
}

#[test]
fn stopped_solver_is_detected_by_the_deadline() {
    kill_or_stop("STOP", "hung or stopped");
}

#[test]
fn malformed_case_is_rejected_before_anything_is_spawned() {
    let out = out_dir("malformed");
    let bad = out.join("bad.toml");
    let text = std::fs::read_to_string(case("ns-ns-couette.toml")).expect("case");
    std::fs::write(&bad, text.replacen("dt = 0.05", "dt = 0.07", 1)).expect("write");
    let run_out = out.join("run");
    let o = tests::coupler()
        .arg("run")
        .arg(&bad)
        .arg("--out")
        .arg(&run_out)
        .output()
        .expect("coupler");
    let msg = show(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("bad.toml")
            && msg.contains("phase[0] (steady).tau")
            && msg.contains("integer multiple"),
        "{msg}"
    );
    assert!(
        !run_out.exists(),
        "nothing may be created or spawned for a rejected case"
    );
}

#[test]
fn unknown_region_override_is_rejected() {
    let o = tests::coupler()
        .arg("check")
        .arg(case("ns-ns-couette.toml"))
        .args(["--region", "nosuch.binary=/bin/true"])
        .output()
        .expect("coupler");
    let msg = show(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("no region `nosuch`"), "{msg}");
}

#[test]
fn two_runs_at_once_do_not_interfere() {
    let _guard = serial();
    let a = out_dir("twin-a");
    let b = out_dir("twin-b");
    let ca = coupler(&a, "slow:2", "").spawn().expect("a");
    let cb = coupler(&b, "slow:2", "").spawn().expect("b");
    let oa = ca.wait_with_output().expect("a");
    let ob = cb.wait_with_output().expect("b");
    assert!(oa.status.success(), "{}", show(&oa));
    assert!(ob.status.success(), "{}", show(&ob));
    let (ia, ib) = (run_id(&a), run_id(&b));
    assert_ne!(ia, ib);
    for (s, id) in [(summary(&a), &ia), (summary(&b), &ib)] {
        assert_eq!(s["status"], "converged");
        assert!(proto::cleanup::leftover_files(id).is_empty());
    }
}
