//! Run-time health (issue 15, items 1 and 3; docs/health.md): every particle region reports
//! its kinetic temperature, block density extremes and insertion balance with each exchange;
//! the coupler checks them against the case's `[health]` bounds, stores a verdict per region
//! and phase in `summary.json`, and never reports a run outside the bounds as converged. A bad
//! sample value fails the run naming the region that sent it.

use std::process::Output;
use tests::*;

/// A coupled run on a 2-core machine shared with other work: the default 4 s deadline is a
/// load artefact, not a property of the run.
const TIMEOUT: &str = "schedule.timeout_s=300";

fn run(case_name: &str, tag: &str, sets: &[&str], extra: &[&str]) -> (Output, std::path::PathBuf) {
    let out = out_dir(tag);
    let mut args: Vec<&str> = vec!["--set", TIMEOUT];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(extra);
    let o = coupler_run(&case(case_name), &out, &args);
    (o, out)
}

fn phase_health<'a>(s: &'a serde_json::Value, region: &str, phase: &str) -> &'a serde_json::Value {
    s["health"][region]
        .as_array()
        .and_then(|a| a.iter().find(|p| p["phase"] == phase))
        .unwrap_or_else(|| panic!("no health of {region} in phase {phase}: {}", s["health"]))
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// dt = 0.02 in both particle regions: the MD fluid (LJ ε = 0.3, σ = 0.6, so τ_LJ =
/// σ √(m/ε) ≈ 1.1) is integrated at 0.018 τ_LJ, beyond the velocity-Verlet stability of its
/// r⁻¹² core (dt ≲ 0.005 τ_LJ); its kinetic temperature runs away (measured: k_BT ≈ 2.7 at the
/// second exchange). The runaway bound, 50 % of k_BT, is 9 standard errors of one snapshot
/// of its 300 particles (sqrt(2/dof) ≈ 5.5 %, dof ≈ 660): noise never trips it. The run stops
/// there, naming the MD region and the temperature; it is never "converged".
#[test]
fn dt_0_02_is_not_reported_converged() {
    let (o, out) = run(
        "couette-small.toml",
        "health-dt002",
        &["region.md.dt=0.02", "region.dpd.dt=0.02"],
        &[],
    );
    let text = show(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("region `md` is unhealthy") && text.contains("kinetic temperature k_BT"),
        "{text}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{text}");
    assert!(
        s["error"].as_str().is_some_and(|e| e.contains("md")),
        "{text}"
    );
    // the phase it stopped in, as far as it got, with the report that stopped it
    let h = phase_health(&s, "md", "transient (stopped)");
    assert!(f(&h["temperature_error"]) > 0.5, "{h}");
}

/// A particle solver under a name the workspace does not know (`md-solver` as the third-party
/// solver `lj-md`, given by its binary) is judged as a particle region because its `validate`
/// answer reports a fluid state, not by its name: with a temperature bound of ±0.1%, far inside
/// the MD region's measured +3.3% (transient) and +5.8% (average) of viscous heating at this
/// shear (docs/health.md), both phases' verdicts fail and the run is `unhealthy`, exit 4.
#[test]
fn a_third_party_particle_solver_is_health_checked() {
    let md = format!(
        "region.md.binary={:?}",
        bin("md-solver").display().to_string()
    );
    let (o, out) = run(
        "couette-small.toml",
        "health-third-party",
        &[
            "health={temperature_tolerance = 0.001}",
            "region.md.solver=\"lj-md\"",
            &md,
        ],
        &[],
    );
    let text = show(&o);
    assert_eq!(o.status.code(), Some(4), "{text}");
    let s = summary(&out);
    assert_eq!(s["status"], "unhealthy", "{text}");
    for phase in ["transient", "average"] {
        let h = phase_health(&s, "md", phase);
        assert_eq!(h["verdict"], "fail", "{h}");
    }
}

/// dt = 0.05: the particle region whose values went wrong is named, not the NS region they
/// would have been forwarded to (the check runs on the region's `Done`, before its samples
/// are sent on).
#[test]
fn dt_0_05_fails_naming_the_particle_region() {
    let (o, out) = run(
        "couette-small.toml",
        "health-dt005",
        &["region.md.dt=0.05", "region.dpd.dt=0.05"],
        &[],
    );
    let text = show(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("region `md` is unhealthy"), "{text}");
    assert!(!text.contains("region `ns`"), "{text}");
    assert_eq!(summary(&out)["status"], "failed");
}

/// The short couette-small run (60 exchanges of τ = 0.5, then 2 averaging windows) at its
/// dt = 0.005: no verdict is fail, and the DPD region's is ok in the transient, its
/// temperature within 4 standard errors of k_BT = 1. The standard error of a phase mean is
/// sqrt(2/Σ dof): a snapshot of N particles in B sampling bins is a χ² of 3(N − B) degrees,
/// σ_T/T = sqrt(2/(3(N − B))) ≈ sqrt(2/(3N)), and snapshots one exchange (0.5) apart are close
/// to independent (the thermostat relaxes k_BT in ≈ 0.3). The MD region runs warm under the
/// U = 5 shear (measured +3 % over the 200-exchange transient, +6 % to +10 % in the averaging
/// windows after it, −0.4 % at rest; docs/health.md), so its verdict may be a warning (2
/// snapshots: a standard error of ≈ 4 %).
#[test]
fn normal_run_is_healthy() {
    let (o, out) = run(
        "couette-small.toml",
        "health-normal",
        &[
            "phase.transient.max_iterations=60",
            "phase.average.max_iterations=2",
        ],
        &[],
    );
    let text = show(&o);
    assert_eq!(o.status.code(), Some(0), "{text}");
    let s = summary(&out);
    assert_eq!(s["status"], "converged");
    for region in ["md", "dpd"] {
        for phase in ["transient", "average"] {
            let h = phase_health(&s, region, phase);
            if region == "dpd" && phase == "transient" {
                assert_eq!(h["verdict"], "ok", "{region} {phase}: {h}");
            } else {
                // not outside the ±10 % bound by more than 3 standard errors
                assert_ne!(h["verdict"], "fail", "{region} {phase}: {h}");
            }
            assert_eq!(h["particles_start"], h["particles_end"], "{h}"); // closed Couette
            assert!(f(&h["density_max"]) < 2.0, "{h}");
            assert!(text.contains(&format!("health {region}")), "{text}");
        }
    }
    let h = phase_health(&s, "dpd", "transient");
    let (err, se) = (f(&h["temperature_error"]), f(&h["temperature_se"]));
    // 60 snapshots of dof ≈ 660: se ≈ 0.7 %
    assert!(se > 0.003 && se < 0.012, "{h}");
    assert!(err.abs() < 4.0 * se, "DPD k_BT off by {err} (se {se}): {h}");
    assert!(s["health"].get("ns").is_none(), "a continuum has no health");
}

/// A bound the run is outside of: without `stop` the run goes on to the end but reports
/// `unhealthy` (exit 4), with the failing quantity in the region's verdict; with `stop` the
/// first breach ends the run naming region, quantity, value, bound and iteration. A density
/// bound of 1.01 × mean is below the noise of any 1 × 1 block average (measured 0.9–1.1).
#[test]
fn a_result_outside_the_bounds_is_never_converged() {
    let short = [
        "phase.transient.max_iterations=12",
        "phase.average.max_iterations=1",
    ];
    let mut sets = short.to_vec();
    sets.push("health={density_max = 1.01}");
    let (o, out) = run("couette-small.toml", "health-mark", &sets, &[]);
    let text = show(&o);
    assert_eq!(o.status.code(), Some(4), "{text}");
    let s = summary(&out);
    assert_eq!(s["status"], "unhealthy", "{text}");
    let h = phase_health(&s, "dpd", "transient");
    assert_eq!(h["verdict"], "fail", "{h}");
    assert!(
        h["reason"]
            .as_str()
            .is_some_and(|r| r.contains("block density")),
        "{h}"
    );

    let mut sets = short.to_vec();
    sets.push("health={density_max = 1.01, stop = true}");
    let (o, out) = run("couette-small.toml", "health-stop", &sets, &[]);
    let text = show(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("is unhealthy at iteration")
            && text.contains("largest block density / mean density")
            && text.contains("(health.density_max)"),
        "{text}"
    );
    assert_eq!(summary(&out)["status"], "failed");
}

/// A sample value that is not finite (here a NaN variance) stops the run naming the region
/// that sent it, the point, the probe set and the iteration, before it is used.
#[test]
fn a_bad_sample_value_names_its_sender() {
    let o = fault_run(
        &case("ns-ns-couette.toml"),
        &out_dir("health-nan-var"),
        &["top", "middle", "bottom"],
        "nan-var:2",
        "middle",
    )
    .args(["--set", TIMEOUT])
    .output()
    .expect("coupler runs");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("region `middle` sent samples with field `var_u` = NaN at point 0")
            && text.contains("of probe set")
            && text.contains("in iteration")
            && text.contains("expected a finite value >= 0"),
        "{text}"
    );
}

/// A particle region run by a solver that sends no health (a third-party binary: here the
/// protocol stand-in) gets the verdict "unknown", which is no failure.
#[test]
fn no_health_is_unknown_not_failure() {
    let f = bin("fault-solver");
    let arg = format!("dpd.binary={}", f.display());
    let (o, out) = run(
        "dpd-ns-couette-small.toml",
        "health-unknown",
        &[],
        &["--region", &arg],
    );
    let text = show(&o);
    let s = summary(&out);
    assert_ne!(s["status"], "unhealthy", "{text}");
    assert_ne!(s["status"], "failed", "{text}");
    let h = &s["health"]["dpd"];
    assert!(
        h.as_array()
            .is_some_and(|a| !a.is_empty() && a.iter().all(|p| p["verdict"] == "unknown")),
        "{text}\n{h}"
    );
}
