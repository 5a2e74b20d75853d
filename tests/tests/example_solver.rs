//! The example solver of docs/protocol.md, `proto/examples/couette_region.rs`, runs under the
//! real coupler: named for a region with `--region NAME.binary=PATH`, alone (all three layers of
//! `ns-ns-couette`) and beside two `ns-solver` layers.

use std::path::PathBuf;
use std::process::Command;
use tests::*;

/// The example binary, built (release or debug as the tests are) if it is missing.
fn example() -> PathBuf {
    let p = bin_dir().join("examples").join("couette_region");
    if !p.is_file() {
        let mut c = Command::new(env!("CARGO"));
        c.args(["build", "-p", "proto", "--example", "couette_region"])
            .current_dir(root());
        if bin_dir().ends_with("release") {
            c.arg("--release");
        }
        assert!(
            c.status().expect("cargo build").success(),
            "building the example failed"
        );
    }
    assert!(p.is_file(), "{} not found after building", p.display());
    p
}

/// Run `ns-ns-couette` with the example in `regions`; returns summary.json after checking
/// that the run converged and the example's handshake was accepted.
fn run(tag: &str, regions: &[&str]) -> serde_json::Value {
    let ex = example();
    let out = out_dir(tag);
    let flags: Vec<String> = regions
        .iter()
        .map(|r| format!("{r}.binary={}", ex.display()))
        .collect();
    let extra: Vec<&str> = flags
        .iter()
        .flat_map(|f| ["--region", f.as_str()])
        .collect();
    let o = coupler_run(&case("ns-ns-couette.toml"), &out, &extra);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    for name in regions {
        let r = &s["regions"][name];
        assert_eq!(r["solver"], "ns", "the handshake's announced model: {r}");
        let d = r["describe"].as_str().unwrap_or_default();
        assert!(d.starts_with("couette_region"), "describe of {name}: {r}");
    }
    s
}

fn linf(s: &serde_json::Value) -> f64 {
    s["errors"]["profile"]["linf_rel"]
        .as_f64()
        .unwrap_or_else(|| panic!("errors.profile.linf_rel missing in {s:#}"))
}

/// Three analytic layers: every layer is exactly linear between its boundary values, so the
/// only error is the unconverged Schwarz remainder. The run stops when the per-iteration change
/// stays below 1e-9·U for 5 iterations; the sequential Schwarz sweep (top, middle, bottom) of
/// three linear layers of width 8 overlapping by 2 shrinks the error by a factor tending to
/// 0.75 per iteration (iterating the layers' interpolation weights 6/8 and 2/8), so the
/// remainder is below 0.75/(1 − 0.75)·1e-9·U = 3e-9·U. Bound 1e-8·U.
#[test]
fn example_solver_runs_every_layer() {
    let s = run("example-all", &["top", "middle", "bottom"]);
    let e = linf(&s);
    println!(
        "couette_region ×3: iterations {} linf_rel {e:.2e}",
        s["iterations"]
    );
    assert!(e < 1e-8, "linf_rel {e}");
}

/// The example as the middle layer between two `ns-solver` layers: the MAC layers represent the
/// linear profile exactly, so the bound is the NS layers' Schwarz remainder, as for the all-NS
/// case (tests/tests/ns_coupling.rs, 1e-6·U).
#[test]
fn example_solver_between_ns_layers() {
    let s = run("example-middle", &["middle"]);
    let e = linf(&s);
    println!(
        "couette_region in the middle: iterations {} linf_rel {e:.2e}",
        s["iterations"]
    );
    assert!(e < 1e-6, "linf_rel {e}");
}
