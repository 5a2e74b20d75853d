//! Warm start (`schedule.warm_start`, issue 14 item 2): the coupler runs one NS region over the
//! union of the case's regions to steady state and every region starts from that field.
//! Spawns the real `coupler` and solver binaries.

use tests::*;

fn run(case_file: &str, tag: &str, set: &[&str]) -> serde_json::Value {
    let out = out_dir(tag);
    let mut extra = vec!["--set", "schedule.timeout_s=120"];
    for s in set {
        extra.push("--set");
        extra.push(s);
    }
    let o = coupler_run(&case(case_file), &out, &extra);
    assert!(o.status.success(), "{}", show(&o));
    summary(&out)
}

fn linf(s: &serde_json::Value, cut: &str) -> f64 {
    s["errors"][cut]["linf_rel"]
        .as_f64()
        .unwrap_or_else(|| panic!("errors.{cut}.linf_rel missing in {s:#}"))
}

/// The NS | NS cavity at Re = 100 after two exchanges of τ = 0.4. Warm: the union run is the
/// same discretisation on the same 64² spacing as the single-domain reference, steady to 1e-4 U
/// per τ (its slowest mode loses ~10% per τ, so it is within ~1e-3 U of steady), and the
/// bilinear transfer of the field to the regions' faces errs by O(h² |∇²u|) ~ 1e-3 U; the
/// bound 1e-2 U leaves a factor 5. From rest, two exchanges (t = 0.8, a tenth of the time the
/// lid's shear needs to reach the cuts) leave the interior near rest: the error is the size of
/// the flow itself, above 0.1 U at every cut.
#[test]
fn warm_start_begins_the_ns_ns_cavity_at_its_answer() {
    let short = [
        "phase.steady.max_iterations=2",
        "phase.steady.until=iterations",
    ];
    let mut warm_set = short.to_vec();
    warm_set.push("schedule.warm_start=true");
    let warm = run("ns-ns-cavity.toml", "warm-ns-ns-cavity", &warm_set);
    let w = &warm["warm_start"];
    assert_eq!(w["status"], "converged", "{w:#}");
    assert_eq!(
        (w["nx"].as_u64(), w["ny"].as_u64()),
        (Some(64), Some(64)),
        "{w:#}"
    );
    let rest = run("ns-ns-cavity.toml", "rest-ns-ns-cavity", &short);
    assert!(rest["warm_start"].is_null());
    for cut in ["y025", "y040", "y050"] {
        let (ew, er) = (linf(&warm, cut), linf(&rest, cut));
        assert!(ew < 1e-2, "{cut}: warm-started L∞ {ew:.3e} U ≥ 1e-2 U");
        assert!(
            er > 0.1,
            "{cut}: from rest L∞ {er:.3e} U ≤ 0.1 U: the comparison shows nothing"
        );
    }
}

/// `coupler check --predict` of a warm-started case measures the probe's own 2 + 1 exchanges
/// (the coupler refuses a probe that ran any other number). The warm start used to reload the
/// case file with its `initial` keys and so bring back the case's own phases: the probe ran
/// the whole case.
#[test]
fn the_probe_of_a_warm_started_case_runs_only_the_probe() {
    let cache = out_dir("probe-cache-warm");
    let o = coupler()
        .arg("check")
        .arg(case("ns-ns-cavity.toml"))
        .args(["--predict", "--fresh", "--probe-iterations", "1"])
        .args(["--set", "schedule.warm_start=true"])
        .env("TD_CACHE_DIR", &cache)
        .output()
        .expect("spawn coupler");
    let text = show(&o);
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("phase probe             1 iterations"),
        "{text}"
    );
    assert!(text.contains("predicted wall time"), "{text}");
}
