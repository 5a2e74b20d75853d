//! Numerical stability on hard cases (issue 15 item 1, docs/stability.md): each runs with its
//! error reported and within the bound its statistics give, or stops early with a diagnostic
//! naming the cause and the region; never silently wrong output. The other hard cases of the
//! suite live beside the model they stress: the MD time step in tests/health.rs, the NS cavity
//! at Re = 10⁴ in ns-solver/tests/blow_up.rs, the high insertion flux in the particle solvers'
//! open_boundaries.rs; the long ones (lid speed up to the DPD limit, viscosity ratio 10) are
//! documented runs in docs/stability.md.

use tests::*;

/// A coupled run on a 2-core machine shared with other work: the default deadline is a load
/// artefact, not a property of the run.
const TIMEOUT: &str = "schedule.timeout_s=300";

/// DPD at dt = 0.02, four times the paper's: the Groot–Warren integrator keeps the Table 1
/// fluid within ~1% of its temperature there (docs/health.md), so the coupled DPD–NS Couette
/// channel must still converge, stay healthy and match the exact profile within the bound of
/// tests/dpd_ns_coupling.rs (2% of U for the systematic part plus 4 standard errors of the
/// worst particle-sampled point, which the run measures): a larger time step may cost accuracy
/// only where the run says so.
#[test]
fn dpd_at_dt_0_02_converges_healthy_and_within_its_error() {
    let out = out_dir("stability-dpd-dt002");
    let o = coupler_run(
        &case("dpd-ns-couette-small.toml"),
        &out,
        &["--set", TIMEOUT, "--set", "region.dpd.dt=0.02"],
    );
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    for ph in s["health"]["dpd"].as_array().expect("dpd health") {
        assert_eq!(ph["verdict"], "ok", "{ph:#}");
    }
    let e = &s["errors"]["profile"];
    let linf = e["linf_rel"].as_f64().expect("linf_rel");
    let bound = profile_bound(e, 0.02);
    println!("dpd dt 0.02: L∞ {linf:.4} U (bound {bound:.4})");
    assert!(linf <= bound, "L∞ error {linf} > {bound}: {s:#}");
}

/// Thin overlaps: the NS | NS | NS Couette channel (H = 20) with overlaps of 1 (5% of H, the
/// issue's thinnest) instead of 2. The alternating Schwarz iteration still contracts (an
/// overlapping iteration of an elliptic problem converges for any overlap > 0, more slowly
/// the thinner it is), so the run must reach the exact profile, which the MAC grid represents
/// exactly (the bound of tests/ns_coupling.rs, 1e-6 U), within its iteration limit. τ = 50 lets
/// each layer settle per exchange, so the count measures the overlap's contraction alone.
#[test]
fn thin_overlaps_still_converge_to_the_exact_profile() {
    let out = out_dir("stability-thin-overlap");
    let sets = [
        TIMEOUT,
        "phase.steady.tau=50",
        "phase.steady.max_iterations=400",
        "region.bottom.y=[0.0, 7.5]",
        "region.bottom.ns.ny=30",
        "region.middle.y=[6.5, 13.5]",
        "region.middle.ns.ny=28",
        "region.top.y=[12.5, 20.0]",
        "region.top.ns.ny=30",
    ];
    let args: Vec<&str> = sets.iter().flat_map(|s| ["--set", s]).collect();
    let o = coupler_run(&case("ns-ns-couette.toml"), &out, &args);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    let e = s["errors"]["profile"]["linf_rel"]
        .as_f64()
        .expect("linf_rel");
    println!("thin overlap: {} exchanges, L∞ {e:.3e} U", s["iterations"]);
    assert!(e < 1e-6, "L∞ {e:.3e} U");
}

/// An unstable zero-overlap interface: `interface_gain` 4 on the MD | DPD Couette channel
/// (measured, docs/stability.md: 0.6 still converges to 1.3% of U, 1–1.5 keep the interface
/// jump in a limit cycle, 2 and more drive the MD region's temperature to a runaway within
/// 10–410 exchanges). The run must stop with the runaway diagnostic naming the MD region
/// and the interface gain among the causes, and never finish as converged.
#[test]
fn an_unstable_interface_gain_is_stopped_not_reported() {
    let out = out_dir("stability-interface-gain");
    let o = coupler_run(
        &case("couette-zero-overlap-small.toml"),
        &out,
        &["--set", TIMEOUT, "--set", "schedule.interface_gain=4"],
    );
    let text = show(&o);
    assert!(!o.status.success(), "{text}");
    assert!(
        text.contains("region `md` is unhealthy") && text.contains("schedule.interface_gain"),
        "{text}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{text}");
}

/// An interface in a limit cycle: `interface_gain` 1.5 on the same channel keeps the MD region
/// below its runaway, but the interface stress overshoots every window and the window jumps
/// of the averaging phase scatter 8.5 and 10.3 × their standard error (seeds 1/2 and 5/6,
/// docs/stability.md) against a bound of about 2.1 for a loop that does not overshoot (0.6:
/// 1.6–1.8; the default 0.08: 0.9–1.3). The run must end `interface_unsettled`, exit 4, with
/// the diagnostic naming the interface and the gain, and never report converged.
#[test]
fn an_interface_in_a_limit_cycle_is_not_reported_converged() {
    let out = out_dir("stability-interface-cycle");
    let o = coupler_run(
        &case("couette-zero-overlap-small.toml"),
        &out,
        &["--set", TIMEOUT, "--set", "schedule.interface_gain=1.5"],
    );
    let text = show(&o);
    assert_eq!(o.status.code(), Some(4), "{text}");
    assert!(
        text.contains("interface md.top|dpd.bottom: not settled")
            && text.contains("schedule.interface_gain"),
        "{text}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "interface_unsettled", "{s:#}");
    let st = &s["interfaces"]["md.top|dpd.bottom"]["settling"];
    assert_eq!(st["settled"], false, "{st:#}");
}

/// A coupled iteration that diverges: the middle NS layer of the Couette channel replaced by
/// the protocol stand-in with `TD_FAULT=grow:3`, whose sampled velocities grow 4-fold per
/// exchange from its third advance on (finite values, so the sample check passes them). The
/// coupler must stop once a sampled speed passes 10 × the velocity scale (no flow of a case
/// driven at that scale gets there) with the divergence diagnostic naming the region, the
/// phase and the iteration, and never report a result.
#[test]
fn a_diverging_iteration_is_stopped_naming_the_region() {
    let out = out_dir("stability-diverged");
    let o = fault_run(
        &case("ns-ns-couette.toml"),
        &out,
        &["middle"],
        "grow:3",
        "middle",
    )
    .args(["--set", TIMEOUT])
    .output()
    .expect("coupler runs");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("the coupled iteration diverges")
            && text.contains("region `middle` sampled a speed")
            && text.contains("phase `steady`"),
        "{text}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{text}");
}
