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

fn coupler(out: &Path, fault: &str, region: &str) -> Command {
    let mut c = fault_run(
        &case("ns-ns-couette.toml"),
        out,
        &["top", "middle", "bottom"],
        fault,
        region,
    );
    c.stdout(Stdio::piped()).stderr(Stdio::piped());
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

/// A healthy run's cleanup finds only iceoryx2's global management segment (the config's
/// node counter, persistent by design) and does not report it as something left behind.
#[test]
fn a_healthy_run_reports_nothing_left_behind() {
    let _guard = serial();
    let out = out_dir("healthy-cleanup");
    let o = tests::coupler()
        .arg("run")
        .arg(case("ns-ns-couette.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .expect("coupler");
    assert!(o.status.success(), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("leftover files"), "{err}");
    assert!(proto::cleanup::leftover_files(&run_id(&out)).is_empty());
}

/// Spawn a coupler on the fault-solvers of `ns-ns-couette` with `slow:MS` steps (a healthy
/// run of a few seconds), and wait until its solvers are up.
fn slow_run(out: &Path, ms: u32) -> (std::process::Child, Vec<(String, u32)>) {
    let child = coupler(out, &format!("slow:{ms}"), "")
        .spawn()
        .expect("coupler runs");
    let pids = wait_for_pids(out);
    (child, pids)
}

/// Ctrl-Z and `fg` (SIGSTOP, 1 s, SIGCONT) of the coupler or of a solver is no failure: the
/// interrupted waits (EINTR) are early wake-ups, and 1 s is well inside every deadline.
#[test]
fn a_paused_process_does_not_kill_the_run() {
    let _guard = serial();
    for who in ["coupler", "middle"] {
        let out = out_dir(&format!("pause-{who}"));
        let (child, pids) = slow_run(&out, 20);
        std::thread::sleep(Duration::from_millis(600));
        let pid = if who == "coupler" {
            child.id()
        } else {
            pids.iter().find(|(r, _)| r == who).expect("region").1
        };
        signal(pid, "STOP");
        std::thread::sleep(Duration::from_secs(1));
        signal(pid, "CONT");
        let o = child.wait_with_output().expect("coupler finishes");
        assert!(o.status.success(), "pausing the {who}:\n{}", show(&o));
        assert_eq!(summary(&out)["status"], "converged");
        assert_clean(&out);
    }
}

/// SIGINT and SIGTERM to the coupler: it says "interrupted", exits 130 / 143, stops the
/// solvers, removes the run's shared memory and leaves a summary with status `interrupted`.
#[test]
fn sigint_and_sigterm_interrupt_the_run_cleanly() {
    let _guard = serial();
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let out = out_dir(&format!("interrupt-{sig}"));
        let (child, _) = slow_run(&out, 20);
        std::thread::sleep(Duration::from_millis(600));
        signal(child.id(), sig);
        let o = child.wait_with_output().expect("coupler finishes");
        let text = show(&o);
        assert_eq!(o.status.code(), Some(code), "{text}");
        assert!(text.contains(&format!("interrupted by SIG{sig}")), "{text}");
        let s = summary(&out);
        assert_eq!(s["status"], "interrupted", "{s}");
        assert_clean(&out);
    }
}

/// SIGINT to `coupler check --predict` while its probe runs: the probe stops as a run does
/// (exit 130, solvers ended, none of its shared memory left).
#[test]
fn sigint_stops_the_probe_of_check_predict_cleanly() {
    let _guard = serial();
    let tmp = out_dir("interrupt-probe");
    let f = bin("fault-solver");
    let mut c = tests::coupler();
    c.arg("check")
        .arg(case("ns-ns-couette.toml"))
        .args(["--predict", "--fresh", "--probe-iterations", "100000"])
        .env("TMPDIR", &tmp)
        .env("TD_CACHE_DIR", tmp.join("cache"))
        .env("TD_FAULT", "slow:20")
        .env("TD_FAULT_REGION", "")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for r in ["top", "middle", "bottom"] {
        c.args(["--region", &format!("{r}.binary={}", f.display())]);
    }
    let child = c.spawn().expect("coupler runs");
    let probe = tmp.join(format!("triple-decker-probe-{}", child.id()));
    let pids = wait_for_pids(&probe);
    let id = run_id_from_processes(&probe);
    std::thread::sleep(Duration::from_millis(600));
    signal(child.id(), "INT");
    let o = child.wait_with_output().expect("coupler finishes");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(130), "{text}");
    assert!(text.contains("interrupted by SIGINT"), "{text}");
    for (r, pid) in pids {
        assert!(!alive(pid), "solver {r} (pid {pid}) is still running");
    }
    let left = proto::cleanup::leftover_files(&id);
    assert!(
        left.is_empty(),
        "files of the probe run {id} left behind: {left:?}"
    );
}

/// A SIGKILLed coupler cannot clean up; its solvers leave by themselves, and the next start
/// removes what the dead run left, but nothing of a run that is alive.
#[test]
fn files_of_a_killed_coupler_are_removed_by_the_next_start() {
    let _guard = serial();
    let dead = out_dir("killed-coupler");
    let (mut child, pids) = slow_run(&dead, 20);
    let id = run_id_from_processes(&dead);
    std::thread::sleep(Duration::from_millis(600)); // into the iterations
    signal(child.id(), "KILL");
    let _ = child.wait();
    let t0 = Instant::now();
    while pids.iter().any(|(_, p)| alive(*p)) {
        assert!(t0.elapsed() < DETECT, "solvers outlive their coupler");
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        !proto::cleanup::leftover_files(&id).is_empty(),
        "a killed coupler leaves files (else this test tests nothing)"
    );
    // older than the start-up grace of the cleanup (2 s): a run that is starting has files
    // before its first node, and is left alone
    std::thread::sleep(Duration::from_millis(2200));
    let live = out_dir("killed-coupler-next");
    let (next, _) = slow_run(&live, 20);
    let left = proto::cleanup::leftover_files(&id);
    assert!(left.is_empty(), "files of the dead run {id} left: {left:?}");
    // a third run starting now must leave the live one alone
    let third = out_dir("killed-coupler-third");
    let o3 = coupler(&third, "slow:1", "").output().expect("third run");
    assert!(o3.status.success(), "{}", show(&o3));
    let o2 = next.wait_with_output().expect("second run");
    assert!(o2.status.success(), "{}", show(&o2));
    assert_eq!(summary(&live)["status"], "converged");
}

fn run_id_from_processes(out: &Path) -> String {
    let text = std::fs::read_to_string(out.join("processes.json")).expect("processes.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["run_id"].as_str().expect("run_id").to_string()
}

/// A solver binary of the wrong kind: the real MD solver in a DPD region is refused at the
/// handshake (it announces `md`), with the binary named, and summary.json says what ran.
#[test]
fn a_solver_binary_of_the_wrong_kind_is_refused() {
    let _guard = serial();
    let out = out_dir("wrong-kind");
    let md = bin("md-solver");
    let _ = bin("ns-solver");
    let o = tests::coupler()
        .arg("run")
        .arg(case("dpd-ns-couette-small.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .arg("--region")
        .arg(format!("dpd.binary={}", md.display()))
        .output()
        .expect("coupler");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(
        text.contains("region `dpd`")
            && text.contains("runs `md`")
            && text.contains("solver = \"dpd\""),
        "{text}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    let dpd = &s["regions"]["dpd"];
    assert_eq!(dpd["solver"], "md", "{s}");
    assert!(
        dpd["binary"]
            .as_str()
            .unwrap_or_default()
            .ends_with("md-solver"),
        "{s}"
    );
    assert_clean(&out);
}

/// Two runs with one `--out`: the second is refused while the first holds the folder, and a
/// folder holding an earlier run is refused unless `--clear` is given, which empties it.
#[test]
fn a_run_folder_is_locked_and_never_reused_silently() {
    let _guard = serial();
    let out = out_dir("locked");
    let (first, _) = slow_run(&out, 20);
    let o = coupler(&out, "slow:1", "").output().expect("second run");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(
        text.contains("in use by another run")
            && text.contains(&format!("coupler pid {}", first.id())),
        "{text}"
    );
    let o1 = first.wait_with_output().expect("first run");
    assert!(o1.status.success(), "the first run goes on:\n{}", show(&o1));
    assert_eq!(summary(&out)["status"], "converged");
    // the folder now holds a finished run
    let stale = out.join("stale-from-earlier.csv");
    std::fs::write(&stale, "s,u\n").expect("write");
    let o = coupler(&out, "slow:1", "").output().expect("reuse");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(
        text.contains("of an earlier run") && text.contains("--clear"),
        "{text}"
    );
    assert!(stale.exists(), "a refused run touches nothing");
    let o = coupler(&out, "slow:1", "")
        .arg("--clear")
        .output()
        .expect("clear");
    assert!(o.status.success(), "{}", show(&o));
    assert!(!stale.exists(), "--clear removes the earlier run's files");
    assert!(
        !out.join(".coupler.lock").exists(),
        "the lock goes with the run"
    );
    assert_eq!(summary(&out)["status"], "converged");
}

/// Malformed or out-of-order messages from a solver are rejected with the region and the
/// field named, before they are used; the run stops and cleans up.
#[test]
fn malformed_messages_are_rejected_naming_region_and_field() {
    let _guard = serial();
    for (fault, needle) in [
        ("bad-run:2", "samples with field `run`"),
        (
            "bad-iteration:2",
            "samples with field `iteration` = 3, expected 2",
        ),
        ("bad-seq:2", "samples with field `seq`"),
        ("bad-count:2", "samples with field `len` = 8, expected 9"),
        ("bad-set:2", "samples with field `set` = 100"),
        ("bad-kind:2", "status with unknown field `kind` = 99"),
        ("bad-done:2", "Done status with field `seq`"),
    ] {
        let out = out_dir(&format!("proto-{}", fault.replace(':', "-")));
        let o = coupler(&out, fault, "middle")
            .output()
            .expect("coupler runs");
        let text = show(&o);
        assert_eq!(o.status.code(), Some(1), "{fault}: {text}");
        assert!(
            text.contains("region `middle`")
                && text.contains(needle)
                && text.contains("not applied"),
            "{fault}: {text}"
        );
        assert_eq!(summary(&out)["status"], "failed");
        assert_clean(&out);
    }
}
