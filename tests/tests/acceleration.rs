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
