//! Aitken acceleration of the Schwarz fixed point (`schedule.acceleration`, issue 14 item 2).
//! Spawns the real `coupler` and `ns-solver` binaries.

use tests::*;

/// The three-layer NS | NS | NS Couette channel with τ = 50 (each exchange lets every layer
/// nearly settle, so the iteration is a fixed point of the boundary values): plain alternating
/// Schwarz needs 72 exchanges to the steady test (change below 1e-9 U per exchange; measured),
/// Aitken's secant on the lagged values must get there within the goal of 50, and to
/// the same exact solution (linear in y, represented exactly by the MAC grid: the bound of
/// `ns_coupling.rs`, 1e-6 U).
#[test]
fn aitken_converges_the_ns_couette_channel_within_fifty_exchanges() {
    let out = out_dir("aitken-ns-ns-couette");
    let o = coupler_run(
        &case("ns-ns-couette.toml"),
        &out,
        &[
            "--set",
            "schedule.acceleration=aitken",
            "--set",
            "phase.steady.tau=50",
            "--set",
            "schedule.timeout_s=120",
        ],
    );
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    let it = s["iterations"].as_u64().expect("iterations");
    assert!(it <= 50, "{it} exchanges with Aitken, the goal is ≤ 50");
    let e = s["errors"]["profile"]["linf_rel"]
        .as_f64()
        .expect("linf_rel");
    assert!(e < 1e-6, "L∞ {e:.3e} U");
}

/// IQN-ILS (`schedule.acceleration = "iqn-ils"`) on the same channel at τ = 50: the issue's
/// ≤ 50 exchanges (measured 20, against Aitken's 28) to the same exact profile.
#[test]
fn iqn_ils_converges_the_ns_couette_channel_within_fifty_exchanges() {
    let out = out_dir("iqn-ns-ns-couette");
    let o = coupler_run(
        &case("ns-ns-couette.toml"),
        &out,
        &[
            "--set",
            "schedule.acceleration=iqn-ils",
            "--set",
            "phase.steady.tau=50",
            "--set",
            "schedule.timeout_s=120",
        ],
    );
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    let it = s["iterations"].as_u64().expect("iterations");
    assert!(it <= 50, "{it} exchanges with IQN-ILS, the goal is ≤ 50");
    let e = s["errors"]["profile"]["linf_rel"]
        .as_f64()
        .expect("linf_rel");
    assert!(e < 1e-6, "L∞ {e:.3e} U");
}

/// At the default τ = 0.5 a sweep is one short step of a transient, not a map of the boundary
/// values, and a quasi-Newton model of it is wrong: without the growth guard
/// (coupler/src/iqn_ils.rs) IQN-ILS blew this channel up within 1600 NS steps. With it the run
/// relaxes where the model fails and converges to the exact profile like plain relaxation.
#[test]
fn iqn_ils_at_a_short_tau_stays_stable() {
    let out = out_dir("iqn-ns-ns-poiseuille-short-tau");
    let o = coupler_run(
        &case("ns-ns-poiseuille.toml"),
        &out,
        &[
            "--set",
            "schedule.acceleration=iqn-ils",
            "--set",
            "schedule.timeout_s=120",
        ],
    );
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    let e = s["errors"]["profile"]["linf_rel"]
        .as_f64()
        .expect("linf_rel");
    assert!(e < 1e-6, "L∞ {e:.3e} U");
}
