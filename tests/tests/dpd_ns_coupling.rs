//! Coupled DPD–NS channel flows (issue 3, item 5), test-sized: the DPD region (Table 1 fluid)
//! next to the wall at rest, NS up to the other wall, exchanging boundary values through the
//! coupler; after a transient of ≈ 5.7 H²/(π²ν) and 2e4 steps of averaging the profile must
//! match the exact solution.
//!
//! Tolerance: the 2% of the velocity scale for the averaged profile (the systematic part:
//! slip at the particle boundaries, ν_DPD vs ν_NS) plus 4 standard errors of the worst
//! particle-sampled point ([`profile_bound`]: the sampling error of Eqs. 1–2 and what the
//! average keeps of the slow Schwarz mode, as the run reports them in
//! `errors.profile.total_se_rel`; see tests/triple_decker.rs), because these runs average 5× less
//! than the paper's 1e5 steps on a smaller box.

use tests::*;

fn run(case_file: &str, tag: &str) -> serde_json::Value {
    let out = out_dir(tag);
    let o = coupler_run(&case(case_file), &out, &[]);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    assert!(
        out.join("dpd-faces.json").is_file(),
        "adaptive-force state written"
    );
    s
}

fn check(s: &serde_json::Value, name: &str) {
    let e = &s["errors"]["profile"];
    let linf = e["linf_rel"].as_f64().expect("linf_rel");
    let dens = e["density_dev"].as_f64().expect("density_dev");
    let bound = profile_bound(e, 0.02);
    println!(
        "{name}: linf_rel {linf:.4} (bound {bound:.4}; noise_rel {}, slow_mode_se_rel {}), \
         density deviation {dens:.4}",
        e["noise_rel"], e["slow_mode_se_rel"]
    );
    assert!(linf <= bound, "{name}: L∞ error {linf} > {bound}: {s:#}");
    check_slow_mode_time(e, 10.0, 0.576);
    // density flat within ±3% along the cut (next to the wall included: the first point is the
    // first full sampling cell)
    assert!(dens <= 0.03, "{name}: density deviates by {dens}");
    // Eq. (1)-(2) against the measured window-to-window scatter of the exchanged values: the
    // measured standard deviation from 40 windows is uncertain by ~1/√80 ≈ 11% per point, and
    // τ_v is the paper's, not measured for this fluid: agreement within a factor 2 is required.
    let st = &s["statistical_error"]["ns.bottom"];
    let expected = st["e_v_expected"].as_f64().expect("e_v_expected");
    let measured = st["e_v_measured"].as_f64().expect("e_v_measured");
    println!("{name}: E_v expected {expected:.4}, measured {measured:.4}");
    assert!(
        measured / expected > 0.5 && measured / expected < 2.0,
        "{name}: E_v expected {expected} vs measured {measured}"
    );
    assert!(
        s["regions"]["dpd"]["particle_steps_per_s"]
            .as_f64()
            .unwrap_or(0.0)
            > 0.0
    );
}

#[test]
fn dpd_ns_couette_matches_exact() {
    let s = run("dpd-ns-couette-small.toml", "dpd-ns-couette");
    check(&s, "dpd-ns-couette-small");
}

#[test]
fn dpd_ns_poiseuille_matches_exact() {
    let s = run("dpd-ns-poiseuille-small.toml", "dpd-ns-poiseuille");
    check(&s, "dpd-ns-poiseuille-small");
}
