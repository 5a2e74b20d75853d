//! Replicas (`region.NAME.replicas = K`, issue 14 item 3): a particle region runs as K
//! processes with seeds of their own, the coupler sends them the same boundary values and
//! averages their samples, so the sampling noise of the region's values falls as 1/√K.

use tests::*;

/// The MD | DPD | NS Couette (`couette-small`), once as it is and once with both particle
/// regions run as 2 replicas, the same seeds: 200 transient windows of τ = 0.5 and 20 of τ = 5.
///
/// What must hold, and why the bounds:
/// - every replica is a process of its own (`processes.json`, its log), and the summary
///   counts the particles of both;
/// - the replicas are independent: the measured scatter of the exchanged values over the 200
///   transient windows (`statistical_error.<exchange>.se_measured`) falls by 1/√2. Each
///   scatter is a standard deviation from ~200 windows, known to about 1/√(2·200) = 5%; the
///   slow Schwarz mode that also moves them (relaxation ~40 windows) leaves some 5 independent
///   stretches of it per run, so the ratio is allowed ±25% around 1/√2 (0.53–0.88). Copies on
///   one seed would give a ratio near 1;
/// - the error claimed for one window (Eqs. 1–2 with K × the samples, `e_v_expected`) agrees
///   with the measured one within the same ±25%;
/// - the averaged profile is within [`PROFILE_K`] of its standard errors (all sources, as
///   every channel test) of the exact line.
#[test]
fn replicas_average_independent_copies_and_their_noise_falls_as_one_over_root_k() {
    let c = case("couette-small.toml");
    let one = out_dir("replicas-k1");
    let o = coupler_run(&c, &one, &[]);
    assert!(o.status.success(), "{}", show(&o));
    let two = out_dir("replicas-k2");
    let o = coupler_run(
        &c,
        &two,
        &[
            "--set",
            "region.md.replicas=2",
            "--set",
            "region.dpd.replicas=2",
        ],
    );
    assert!(o.status.success(), "{}", show(&o));
    let (s1, s2) = (summary(&one), summary(&two));
    assert_eq!(s2["status"], "converged", "{s2}");
    let procs: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(two.join("processes.json")).expect("processes.json"),
    )
    .expect("processes.json parses");
    for name in ["md", "md.r1", "dpd", "dpd.r1", "ns"] {
        assert!(
            procs["regions"][name].as_u64().is_some(),
            "no process {name}: {procs}"
        );
        assert!(two.join(format!("{name}.log")).is_file(), "{name}.log");
    }
    for r in ["md", "dpd"] {
        assert_eq!(s2["regions"][r]["replicas"], 2, "{r}");
        assert_eq!(
            s2["regions"][r]["particles"].as_u64(),
            s1["regions"][r]["particles"].as_u64().map(|n| 2 * n),
            "{r}: both replicas' particles"
        );
    }
    for x in ["md.top", "dpd.bottom"] {
        let (a, b) = (&s1["statistical_error"][x], &s2["statistical_error"][x]);
        let ratio = b["se_measured"].as_f64().expect("se_measured")
            / a["se_measured"].as_f64().expect("se_measured");
        let want = 1.0 / 2f64.sqrt();
        assert!(
            (ratio / want - 1.0).abs() < 0.25,
            "{x}: measured scatter with 2 replicas / with 1 = {ratio:.3}, expected {want:.3} ± 25%"
        );
        let claim = b["e_v_expected"].as_f64().expect("e_v_expected")
            / b["e_v_measured"].as_f64().expect("e_v_measured");
        assert!(
            (claim - 1.0).abs() < 0.25,
            "{x}: E_v claimed / measured = {claim:.3} with 2 replicas"
        );
    }
    let e = &s2["errors"]["profile"];
    let linf = e["linf_rel"].as_f64().expect("linf_rel");
    let bound = profile_bound(e, 0.0);
    assert!(linf < bound, "L∞ {linf:.4} U above {bound:.4} U: {e}");
}

/// A replica number the region does not have is refused by the solver, naming the key.
/// Replicas across a zero-overlap interface (`couette-zero-overlap-small`, the MD region as 2
/// replicas): the interface iteration merges the two MD samples of the interface velocity and
/// sends its stress to both. What must hold, with the bounds of the single-process test
/// (`tests/triple_decker.rs::zero_overlap_interface_equal_viscosity`):
/// - two MD processes and logs, the summary counting both replicas' particles;
/// - the averaged velocity jump within 3 of its standard errors (Eqs. 1–2 of the averaged
///   interface samples): a replica left without the stress would open a jump of order U;
/// - the profile within the 3% plus [`PROFILE_K`] standard errors of the exact line.
#[test]
fn replicas_work_across_a_zero_overlap_interface() {
    let out = out_dir("replicas-zero-overlap");
    let o = coupler_run(
        &case("couette-zero-overlap-small.toml"),
        &out,
        &["--set", "region.md.replicas=2"],
    );
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    for name in ["md", "md.r1", "dpd"] {
        assert!(out.join(format!("{name}.log")).is_file(), "{name}.log");
    }
    assert_eq!(s["regions"]["md"]["replicas"], 2);
    assert_eq!(
        s["regions"]["md"]["particles"].as_u64(),
        s["regions"]["dpd"]["particles"].as_u64().map(|n| 2 * n),
        "both MD replicas' particles (the two regions hold the same number each)"
    );
    let it = &s["interfaces"]["md.top|dpd.bottom"];
    let jump = it["velocity_jump"].as_f64().expect("velocity_jump");
    let se = it["velocity_jump_se"].as_f64().expect("velocity_jump_se");
    println!("averaged jump {jump:.4} ± {se:.4}: {it}");
    assert!(se > 0.0 && se < 0.1, "implausible jump se {se}");
    assert!(jump.abs() <= 3.0 * se, "jump {jump} > 3 × {se}");
    let e = &s["errors"]["profile"];
    let linf = e["linf_rel"].as_f64().expect("linf_rel");
    let bound = profile_bound(e, 0.03);
    println!("L∞ {linf:.4} U (bound {bound:.4})");
    assert!(linf <= bound, "L∞ {linf} > {bound}: {e}");
}

#[test]
fn a_replica_beyond_the_regions_count_is_refused() {
    let o = std::process::Command::new(bin("dpd-solver"))
        .args(["--case"])
        .arg(case("couette-small.toml"))
        .args(["--region", "dpd", "--run-id", "x", "--replica", "1"])
        .output()
        .expect("dpd-solver runs");
    let text = show(&o);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(text.contains("region.dpd.replicas"), "{text}");
}
