//! τ from a target statistical error (`phase.target_ev`, issue 14 item 2; paper Eqs. 1–2):
//! the coupler sets the phase's τ to the smallest common multiple of the regions' time steps
//! whose windows reach the target in every particle region, and the solvers run with it.

use tests::*;

/// The paper's triple-decker cavity: at E_v = 5% its MD region needs M_v^c = 8680 steps per
/// window (Eq. 2 with the paper's τ_v = 0.45, V = (50/30) × 0.5 × 10; the value the paper
/// quotes and `coupler/src/sampling_error.rs` checks), the DPD region as many (the same
/// density, k_BT and sampling cell), so the averaging
/// phase's τ is the first multiple of both dt 0.005 (MD, DPD) and 0.015 (NS) at or above
/// 8680 × 0.005 = 43.40: 43.41, instead of the case's hand-set 45.
#[test]
fn check_sets_the_cavity_window_from_the_papers_five_percent() {
    let o = coupler()
        .arg("check")
        .arg(case("cavity-re50.toml"))
        .args(["--set", "phase.average.target_ev=0.05"])
        .output()
        .expect("coupler check runs");
    let text = show(&o);
    assert!(o.status.success(), "{text}");
    let line = text
        .lines()
        .find(|l| l.starts_with("phase average: tau = "))
        .unwrap_or_else(|| panic!("no tau line: {text}"));
    let tau: f64 = line["phase average: tau = ".len()..]
        .split_whitespace()
        .next()
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no tau in {line}"));
    assert_eq!(tau, 43.41, "{line}");
    assert!(line.contains("needs 8680 steps"), "{line}");
    // the plan uses it: 8682 particle steps and 2894 NS steps per exchange of that phase
    assert!(
        text.contains("md 8682") && text.contains("ns 2894"),
        "{text}"
    );
}

/// A phase that names neither τ nor a target is refused at load, naming the key.
#[test]
fn a_phase_without_tau_or_target_is_refused() {
    let o = coupler()
        .arg("check")
        .arg(case("ns-ns-couette.toml"))
        .args(["--set", "phase.steady.tau=0"])
        .output()
        .expect("coupler check runs");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(text.contains("phase[0] (steady).tau"), "{text}");
}
