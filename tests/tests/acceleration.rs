//! Acceleration of the Schwarz fixed point (`schedule.acceleration`, issue 14 item 2): Aitken
//! and IQN-ILS. Spawns the real `coupler` and `ns-solver` binaries.

use tests::*;

/// Run an NS | NS | NS channel with `acceleration` (and `extra` settings) to its steady test;
/// returns its exchanges after checking that it converged to the exact profile (linear or
/// parabolic in y, represented exactly by the MAC grid: the bound of `ns_coupling.rs`, 1e-6 U).
fn exchanges_to_exact(tag: &str, case_file: &str, acceleration: &str, extra: &[&str]) -> u64 {
    let out = out_dir(tag);
    let accel = format!("schedule.acceleration={acceleration}");
    let mut args = vec!["--set", accel.as_str(), "--set", "schedule.timeout_s=120"];
    for s in extra {
        args.extend(["--set", s]);
    }
    let o = coupler_run(&case(case_file), &out, &args);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    let e = s["errors"]["profile"]["linf_rel"]
        .as_f64()
        .expect("linf_rel");
    assert!(e < 1e-6, "{tag}: L∞ {e:.3e} U");
    s["iterations"].as_u64().expect("iterations")
}

/// The three-layer NS | NS | NS Couette channel with τ = 50 (each exchange lets every layer
/// nearly settle, so the iteration is a fixed point of the boundary values): plain alternating
/// Schwarz needs 72 exchanges to the steady test (change below 1e-9 U per exchange; measured),
/// Aitken's secant on the lagged values must get there within the goal of 50.
#[test]
fn aitken_converges_the_ns_couette_channel_within_fifty_exchanges() {
    let it = exchanges_to_exact(
        "aitken-ns-ns-couette",
        "ns-ns-couette.toml",
        "aitken",
        &["phase.steady.tau=50"],
    );
    assert!(it <= 50, "{it} exchanges with Aitken, the goal is ≤ 50");
}

/// IQN-ILS on the same channel at τ = 50: the issue's ≤ 50 exchanges (measured 20, against
/// Aitken's 28) to the same exact profile.
#[test]
fn iqn_ils_converges_the_ns_couette_channel_within_fifty_exchanges() {
    let it = exchanges_to_exact(
        "iqn-ns-ns-couette",
        "ns-ns-couette.toml",
        "iqn-ils",
        &["phase.steady.tau=50"],
    );
    assert!(it <= 50, "{it} exchanges with IQN-ILS, the goal is ≤ 50");
}

/// At the default τ = 0.5 a sweep is one short step of a transient, not a map of the boundary
/// values, and a quasi-Newton model of it is wrong: without the growth guard
/// (coupler/src/iqn_ils.rs) IQN-ILS blew this channel up within 1600 NS steps. With it the run
/// relaxes where the model fails and converges to the exact profile like plain relaxation.
#[test]
fn iqn_ils_at_a_short_tau_stays_stable() {
    exchanges_to_exact(
        "iqn-ns-ns-poiseuille-short-tau",
        "ns-ns-poiseuille.toml",
        "iqn-ils",
        &[],
    );
}
