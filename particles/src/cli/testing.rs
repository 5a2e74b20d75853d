//! Helpers for the solver crates' tests (feature `testing`): the command-line contract every
//! particle solver binary keeps, and bit-exact reproducibility checks of a system.

use crate::boundary::Face;
use crate::force::PairForce;
use crate::system::System;
use serde_json::Value;
use std::process::{Command, Output};

/// Tag and the bits of position and velocity of every particle, sorted by tag.
pub type StateBits = Vec<(u64, [u64; 6])>;

/// The exact state of a system, independent of particle order.
pub fn state_bits<F: PairForce>(sys: &System<F>) -> StateBits {
    let p = &sys.p;
    let mut v: StateBits = (0..p.len())
        .map(|i| {
            let c = [p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i]];
            (p.tag[i], c.map(f64::to_bits))
        })
        .collect();
    v.sort();
    v
}

/// `run(threads, seed)` gives the same state and extra output (`T`) for the same seed on 1
/// and 2 threads, and another state for another seed. Returns the run on 1 thread, seed 9.
pub fn assert_reproducible<T: PartialEq>(
    run: impl Fn(usize, u64) -> (StateBits, T),
) -> (StateBits, T) {
    let a = run(1, 9);
    assert!(a == run(1, 9), "same seed and threads differ");
    assert!(a == run(2, 9), "1 and 2 threads differ");
    assert!(a.0 != run(2, 10).0, "different seeds agree");
    a
}

/// `set(face, velocities)` on a region with y walls of one bin each accepts one velocity for
/// the top wall and refuses two, or a face that has no boundary.
pub fn assert_face_bin_checks<E>(mut set: impl FnMut(Face, &[[f64; 3]]) -> Result<(), E>) {
    assert!(set(Face::YHi, &[[2.0, 0.0, 0.0]]).is_ok());
    assert!(set(Face::YHi, &[[2.0, 0.0, 0.0]; 2]).is_err());
    assert!(set(Face::XLo, &[[0.0; 3]]).is_err());
}

fn output(bin: &str, args: &[&str]) -> Output {
    Command::new(bin)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {bin}: {e}"))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The JSON a successful run prints.
fn json(bin: &str, args: &[&str]) -> Value {
    let out = output(bin, args);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: not JSON: {e}"))
}

/// Without a subcommand the binary prints its usage and exits with 2.
pub fn assert_usage_without_subcommand(bin: &str) {
    let out = output(bin, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    let so = String::from_utf8_lossy(&out.stdout);
    assert!(err.contains("no subcommand") && (so.contains("Usage") || err.contains("Usage")));
}

/// Bad flags fail with messages naming the problem.
pub fn assert_clear_flag_errors(bin: &str) {
    let fails = |args: &[&str], says: &str| {
        let out = output(bin, args);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
    };
    fails(&["bench", "--fluid", "water"], "unknown fluid 'water'");
    fails(&["bench", "--box", "5,5"], "expected Lx,Ly,Lz");
    fails(&["bench", "--dt", "-1"], "");
    fails(&["bench", "--sigma", "2"], "fluctuation-dissipation");
}

/// `bench --json` of a 5 x 5 x 4 box of `fluid` for 20 steps on one thread reports its
/// throughput; returns the JSON for the solver's own checks.
pub fn bench_json(bin: &str, fluid: &str) -> Value {
    let v = json(
        bin,
        &[
            "bench",
            "--fluid",
            fluid,
            "--box",
            "5,5,4",
            "--steps",
            "20",
            "--threads",
            "1",
            "--json",
        ],
    );
    assert_eq!(v["steps"], 20);
    assert!(v["particle_steps_per_s"].as_f64().is_some_and(|x| x > 0.0));
    assert!(v["wall_s"].as_f64().is_some_and(|x| x > 0.0));
    v
}

/// `pressure-force --json` tabulates F_p(h) of `fluid` into a fresh cache directory, then
/// reads the same table back; the force pushes inward, strongest at the face, ~0 at r_c.
pub fn assert_pressure_table_cached(bin: &str, fluid: &str) {
    let name = bin.rsplit('/').next().unwrap_or("solver");
    let dir = std::env::temp_dir().join(format!("td-cache-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let dir_s = dir.to_string_lossy().into_owned();
    let args = [
        "pressure-force",
        "--fluid",
        fluid,
        "--json",
        "--cache-dir",
        &dir_s,
    ];
    let a = json(bin, &args);
    assert_eq!(a["cached"], false);
    let b = json(bin, &args);
    assert_eq!(b["cached"], true);
    assert_eq!(a["table"], b["table"]);
    let f: Vec<f64> = a["table"]["f"]
        .as_array()
        .map(|f| f.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    let (f0, fl) = (
        f.first().copied().unwrap_or(0.0),
        f.last().copied().unwrap_or(0.0),
    );
    assert!(
        f0 > 1.0 && fl.abs() < 0.1 * f0,
        "F_p(0+) {f0}, F_p(r_c-) {fl}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
