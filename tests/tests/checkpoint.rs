//! Checkpoint and resume (issue 11, item 2): a run killed (SIGKILL of the coupler) after a
//! checkpoint and resumed gives bit-identical results to one that ran straight through, for an
//! NS case and the MD | DPD | NS case; a finished run's averaging phase can be extended by a resume
//! (equal, bit for bit, to a run with the longer phase); a mismatched resume (format, build,
//! executable, case text, a `--set` of the physics) and a damaged checkpoint are refused with
//! exit 2 before anything is started; a torn later checkpoint is never read.
//!
//! Bit identity is the criterion, so every comparison is exact: the cut CSVs and residuals as
//! bytes, and the summary's results (errors, statistical errors, phases, iterations, steps).

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};
use tests::*;

fn sets(s: &[&str]) -> Vec<String> {
    s.iter()
        .flat_map(|x| ["--set".to_string(), x.to_string()])
        .collect()
}

fn run(case_file: &Path, out: &Path, extra: &[String]) -> Output {
    let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
    coupler_run(case_file, out, &extra)
}

fn resume(out: &Path, extra: &[String]) -> Output {
    coupler()
        .arg("resume")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .expect("spawn coupler resume")
}

fn manifest(out: &Path) -> serde_json::Value {
    let p = out.join("checkpoint").join("manifest.json");
    std::fs::read_to_string(p)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// Start the run, SIGKILL the coupler once a checkpoint of exchange ≥ `kill_at` is committed
/// (the run must still be going), and wait until its solvers are gone.
fn run_and_kill(case_file: &Path, out: &Path, extra: &[String], kill_at: u64) -> u64 {
    let _ = bin("ns-solver");
    let mut child = coupler()
        .arg("run")
        .arg(case_file)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn coupler");
    let t0 = Instant::now();
    let at = loop {
        let it = manifest(out)["iteration"].as_u64().unwrap_or(0);
        if it >= kill_at {
            break it;
        }
        assert!(
            child.try_wait().expect("try_wait").is_none(),
            "the run ended before a checkpoint of exchange {kill_at}"
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(5));
    };
    assert!(
        child.try_wait().expect("try_wait").is_none(),
        "the run ended before it could be killed"
    );
    child.kill().expect("SIGKILL the coupler");
    let _ = child.wait();
    // the solvers notice that their parent is gone and exit
    let text = std::fs::read_to_string(out.join("processes.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let pids: Vec<u32> = v["regions"]
        .as_object()
        .map(|m| {
            m.values()
                .filter_map(|p| p.as_u64())
                .map(|p| p as u32)
                .collect()
        })
        .unwrap_or_default();
    let t1 = Instant::now();
    while pids.iter().any(|&p| alive(p)) {
        assert!(
            t1.elapsed() < Duration::from_secs(10),
            "solvers still running"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    at
}

/// The results of two run folders are the same, bit for bit.
fn assert_same(a: &Path, b: &Path, cuts: &[&str]) {
    for f in cuts
        .iter()
        .map(|c| format!("{c}.csv"))
        .chain(["residuals.csv".to_string()])
    {
        let x =
            std::fs::read(a.join(&f)).unwrap_or_else(|e| panic!("{}: {e}", a.join(&f).display()));
        let y =
            std::fs::read(b.join(&f)).unwrap_or_else(|e| panic!("{}: {e}", b.join(&f).display()));
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    let (sa, sb) = (summary(a), summary(b));
    for key in [
        "status",
        "iterations",
        "phases",
        "errors",
        "statistical_error",
        "interfaces",
    ] {
        assert_eq!(sa[key], sb[key], "summary.{key} differs");
    }
    for (name, r) in sa["regions"].as_object().expect("regions") {
        assert_eq!(r["steps"], sb["regions"][name]["steps"], "steps of {name}");
        assert_eq!(
            r["particles"], sb["regions"][name]["particles"],
            "particles of {name}"
        );
    }
}

const NS_CASE: &str = "ns-ns-couette.toml";

#[test]
fn ns_run_killed_and_resumed_is_bit_identical() {
    let c = case(NS_CASE);
    let s = sets(&["phase.steady.max_iterations=1000"]);
    let straight = out_dir("ckpt-ns-straight");
    let o = run(&c, &straight, &s);
    assert_eq!(o.status.code(), Some(4), "{}", show(&o)); // not steady within 1000
    let killed = out_dir("ckpt-ns-killed");
    let mut k = s.clone();
    k.extend(["--checkpoint-every".into(), "100".into()]);
    let at = run_and_kill(&c, &killed, &k, 200);
    assert!(
        !killed.join("summary.json").is_file(),
        "the killed run wrote no summary"
    );
    let o = resume(&killed, &[]);
    assert_eq!(o.status.code(), Some(4), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("resumed at exchange {at}")), "{err}");
    assert_same(&straight, &killed, &["profile"]);
}

#[test]
fn particle_run_killed_resumed_and_extended_is_bit_identical() {
    // MD (with USHER insertion) | DPD | NS: 20 exchanges of transient, then 12 windows of
    // averaging of 100 steps each
    let c = case("couette-small.toml");
    let base = ["phase.transient.max_iterations=20", "phase.average.tau=0.5"];
    let with = |windows: u64| {
        let mut v: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        v.push(format!("phase.average.max_iterations={windows}"));
        v
    };
    let refs = |v: &[String]| sets(&v.iter().map(String::as_str).collect::<Vec<_>>());
    let straight = out_dir("ckpt-dpd-straight");
    let o = run(&c, &straight, &refs(&with(12)));
    assert!(o.status.success(), "{}", show(&o));
    let killed = out_dir("ckpt-dpd-killed");
    let mut k = refs(&with(12));
    k.extend(["--checkpoint-every".into(), "5".into()]);
    // killed inside the averaging phase: accumulators, window series and the adaptive force
    // state travel through the checkpoint
    let at = run_and_kill(&c, &killed, &k, 25);
    assert!(at > 20, "checkpoint {at} is not in the averaging phase");
    let o = resume(&killed, &[]);
    assert!(o.status.success(), "{}", show(&o));
    assert_same(&straight, &killed, &["profile"]);
    // "run 4 more windows": the finished run's last checkpoint continues the averaging phase
    let longer = out_dir("ckpt-dpd-longer");
    let o = run(&c, &longer, &refs(&with(16)));
    assert!(o.status.success(), "{}", show(&o));
    let o = resume(&killed, &sets(&["phase.average.max_iterations=16"]));
    assert!(o.status.success(), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("resumed at exchange 32"), "{err}");
    assert_same(&longer, &killed, &["profile"]);
}

/// A region run as 2 replicas (`region.md.replicas = 2`): each replica checkpoints its own
/// state (`md-N.state`, `md.r1-N.state`) and the resumed run is the straight one, bit for bit.
#[test]
fn replicated_run_killed_and_resumed_is_bit_identical() {
    let c = case("couette-small.toml");
    let s = sets(&[
        "phase.transient.max_iterations=20",
        "phase.average.tau=0.5",
        "phase.average.max_iterations=8",
        "region.md.replicas=2",
    ]);
    let straight = out_dir("ckpt-replicas-straight");
    let o = run(&c, &straight, &s);
    assert!(o.status.success(), "{}", show(&o));
    let killed = out_dir("ckpt-replicas-killed");
    let mut k = s.clone();
    k.extend(["--checkpoint-every".into(), "5".into()]);
    let at = run_and_kill(&c, &killed, &k, 20);
    let files = manifest(&killed)["region_files"].to_string();
    assert!(
        files.contains(&format!("md.r1-{at}.state")),
        "manifest lists {files}"
    );
    let o = resume(&killed, &[]);
    assert!(o.status.success(), "{}", show(&o));
    assert_same(&straight, &killed, &["profile"]);
}

/// A finished NS run with checkpoints every 50 exchanges (the last one at 200).
fn checkpointed_ns_run(tag: &str, case_file: &Path) -> PathBuf {
    let out = out_dir(tag);
    let o = run(
        case_file,
        &out,
        &[
            "--set".into(),
            "phase.steady.max_iterations=200".into(),
            "--checkpoint-every".into(),
            "50".into(),
        ],
    );
    assert_eq!(o.status.code(), Some(4), "{}", show(&o));
    assert_eq!(manifest(&out)["iteration"], 200);
    out
}

fn assert_refused(o: &Output, what: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", show(o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cannot resume") && err.contains(what),
        "expected `{what}`: {err}"
    );
}

#[test]
fn mismatched_resume_is_refused() {
    let dir = out_dir("ckpt-refuse-case");
    let copy = dir.join("case.toml");
    std::fs::copy(case(NS_CASE), &copy).expect("copy case");
    let out = checkpointed_ns_run("ckpt-refuse", &copy);
    let id = summary(&out)["run_id"].clone();
    // a --set of the physics; of a key of a phase that is not in progress
    assert_refused(
        &resume(&out, &sets(&["region.middle.dt=0.025"])),
        "region.middle.dt",
    );
    assert_refused(
        &resume(&out, &sets(&["phase.steady.tau=0.25"])),
        "phase.steady.tau",
    );
    // another format, another coupler build, a changed solver executable
    let mpath = out.join("checkpoint").join("manifest.json");
    let good = std::fs::read_to_string(&mpath).expect("manifest");
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(&good).expect("json");
        f(&mut v);
        std::fs::write(&mpath, v.to_string()).expect("write manifest");
    };
    edit(&|v| v["format"] = 999.into());
    assert_refused(&resume(&out, &[]), "format 999");
    edit(&|v| v["build"] = "coupler 0.0.0 (0000000000000000)".into());
    assert_refused(&resume(&out, &[]), "written by coupler 0.0.0");
    edit(&|v| v["binaries"][1]["hash"] = "0000000000000000".into());
    assert_refused(&resume(&out, &[]), "region `middle`");
    std::fs::write(&mpath, &good).expect("restore manifest");
    // the case text changed since the checkpoint
    let text = std::fs::read_to_string(&copy).expect("case");
    std::fs::write(&copy, format!("{text}\n# edited\n")).expect("edit case");
    assert_refused(&resume(&out, &[]), "changed since the checkpoint");
    std::fs::write(&copy, text).expect("restore case");
    // a folder without a checkpoint
    assert_refused(&resume(&dir, &[]), "no checkpoint");
    // nothing was started by any of these: the run folder still names the original run
    assert_eq!(summary(&out)["run_id"], id);
}

#[test]
fn torn_checkpoint_is_never_read() {
    let c = case(NS_CASE);
    let out = checkpointed_ns_run("ckpt-torn", &c);
    let before = out_dir("ckpt-torn-before");
    for f in ["profile.csv", "residuals.csv", "summary.json"] {
        std::fs::copy(out.join(f), before.join(f)).expect("copy");
    }
    let ck = out.join("checkpoint");
    // a later checkpoint torn while it was written: state files cut short, the manifest not
    // yet renamed into place
    let coupler_state = std::fs::read(ck.join("coupler-200.state")).expect("coupler state");
    std::fs::write(
        ck.join("coupler-250.state"),
        &coupler_state[..coupler_state.len() / 2],
    )
    .expect("write");
    std::fs::write(ck.join("top-250.state"), b"partial").expect("write");
    let m = std::fs::read_to_string(ck.join("manifest.json")).expect("manifest");
    std::fs::write(ck.join(".manifest.json.tmp4242"), &m[..m.len() / 2]).expect("write");
    let o = resume(&out, &[]);
    assert_eq!(o.status.code(), Some(4), "{}", show(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("resumed at exchange 200"));
    assert_same(&before, &out, &["profile"]);
    // the committed checkpoint itself damaged: refused before anything starts
    let id = summary(&out)["run_id"].clone();
    for f in ["coupler-200.state", "middle-200.state"] {
        let p = ck.join(f);
        let good = std::fs::read(&p).expect("state");
        let mut bad = good.clone();
        bad[good.len() / 3] ^= 0x10;
        std::fs::write(&p, &bad).expect("write");
        assert_refused(&resume(&out, &[]), "torn or damaged");
        std::fs::write(&p, &good[..good.len() - 1]).expect("write");
        assert_refused(&resume(&out, &[]), "torn or damaged");
        std::fs::write(&p, &good).expect("restore");
    }
    assert_eq!(summary(&out)["run_id"], id);
}

#[test]
fn solver_without_checkpoint_support_is_reported() {
    let out = out_dir("ckpt-unsupported");
    let o = fault_run(
        &case(NS_CASE),
        &out,
        &["top", "middle", "bottom"],
        "none",
        "middle",
    )
    .args(["--checkpoint-every", "5"])
    .output()
    .expect("spawn");
    assert_eq!(o.status.code(), Some(1), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cannot checkpoint"), "{err}");
}
