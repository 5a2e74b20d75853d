//! The `md-solver` binary: usage without a subcommand, clear errors, JSON output.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_md-solver"))
}

#[test]
fn no_subcommand_prints_usage_and_fails() {
    let out = bin().output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let so = String::from_utf8_lossy(&out.stdout);
    assert!(err.contains("no subcommand") && (so.contains("Usage") || err.contains("Usage")));
}

#[test]
fn invalid_flags_give_clear_errors() {
    let out = bin().args(["bench", "--fluid", "water"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown fluid 'water'"));
    let out = bin().args(["bench", "--box", "5,5"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected Lx,Ly,Lz"));
    let out = bin().args(["bench", "--dt", "-1"]).output().unwrap();
    assert!(!out.status.success());
    let out = bin().args(["bench", "--sigma", "2"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("fluctuation-dissipation"));
}

#[test]
fn bench_json_reports_throughput() {
    let out = bin()
        .args([
            "bench",
            "--fluid",
            "table1",
            "--box",
            "5,5,4",
            "--steps",
            "20",
            "--threads",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["particles"], 300); // n = 3 x 100
    assert_eq!(v["steps"], 20);
    assert!(v["particle_steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["wall_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn pressure_force_table_is_cached() {
    let dir = std::env::temp_dir().join(format!("td-cache-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = || {
        let out = bin()
            .args([
                "pressure-force",
                "--fluid",
                "table1",
                "--json",
                "--cache-dir",
            ])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let a = run();
    assert_eq!(a["cached"], false);
    let b = run();
    assert_eq!(b["cached"], true);
    assert_eq!(a["table"], b["table"]);
    let f = a["table"]["f"].as_array().unwrap();
    // repulsion from the missing half-space pushes inward, strongest at the face, ~0 at r_c
    let f0 = f[0].as_f64().unwrap();
    let fl = f.last().unwrap().as_f64().unwrap();
    assert!(
        f0 > 1.0 && fl.abs() < 0.1 * f0,
        "F_p(0+) {f0}, F_p(r_c-) {fl}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
