//! The triple-decker cavities (issue 13, paper §3.2, Figs. 4–9).
//!
//! - `coupler check` reproduces the paper's a priori sampling estimates (Eqs. 1–2) from the
//!   case files alone: for `cavity-re50` (Table 1 MD, v̄ = 0.576, V = 8.33) M_v = 48.2 and
//!   M_v^c = 8680 with E_v ≈ 22% at τ = 450 steps; for `cavity-immiscible` (Table 2 MD in its own
//!   units, v̄ = 1.22 by Eq. 13, V = 33.2) M_v = 24.28 and M_v^c = 3237 (3238 unrounded).
//! - `cavity-re50-small` (L = 20, Re = 50, depth 4): MD under the lid with an open bottom side
//!   (USHER), DPD with open top and bottom sides, NS below, against the fine NS reference at
//!   Re = 50 scaled to L and V (see the test's comments for the tolerances).
//! - `cavity-immiscible-small` (Table 2 fluids in their own units, every length of
//!   `cavity-immiscible` halved, Re = 50, depth 4): the same checks through Eq. (13)'s maps.

use std::process::Command;
use tests::*;

/// `(M_v, M_v^c, [E_v per phase])` of the `sampling <region>` line of `coupler check`.
fn sampling_line(text: &str, region: &str) -> (f64, f64, Vec<f64>) {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("sampling {region} ")))
        .unwrap_or_else(|| panic!("no sampling line for {region} in:\n{text}"));
    let after = |key: &str| -> f64 {
        let rest = &line[line.find(key).unwrap_or_else(|| panic!("{key} in {line}")) + key.len()..];
        let num: String = rest
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect();
        num.parse().unwrap_or_else(|_| panic!("{key} in {line}"))
    };
    let per_window = &line[line.find("per window:").expect("per window") + 11..];
    let ev = per_window
        .split(',')
        .map(|p| {
            let p = p.trim().trim_end_matches('%');
            p.rsplit(' ')
                .next()
                .and_then(|x| x.parse::<f64>().ok())
                .expect("E_v")
                / 100.0
        })
        .collect();
    (after("M_v = "), after("M_v^c = "), ev)
}

fn check(name: &str) -> String {
    let o = Command::new(bin("coupler"))
        .arg("check")
        .arg(case(name))
        .env_remove("CARGO")
        .output()
        .expect("coupler check runs");
    assert!(o.status.success(), "{}", show(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn check_gives_the_papers_sampling_estimates() {
    // the paper's numbers to the digits it prints
    let t = check("cavity-re50.toml");
    let (mv, mvc, ev) = sampling_line(&t, "md");
    assert!((mv - 48.225).abs() < 0.01, "M_v {mv}");
    assert!((mvc - 8680.0).abs() <= 1.0, "M_v^c {mvc}");
    assert!((ev[0] - 0.22).abs() < 0.001, "E_v at τ = 450 steps: {ev:?}");
    assert!(
        ev[1] < 0.05,
        "refinement windows must reach E_v < 5%: {ev:?}"
    );
    let t = check("cavity-immiscible.toml");
    let (mv, mvc, ev) = sampling_line(&t, "md");
    assert!((mv - 24.28).abs() < 0.005, "M_v {mv}");
    assert!((mvc - 3237.0).abs() <= 1.0, "M_v^c {mvc}");
    assert!(ev[1] < 0.05, "{ev:?}");
    let (_, _, ev) = sampling_line(&t, "dpd");
    assert!(ev[1] < 0.05, "DPD refinement windows: {ev:?}");
}

/// `cavity-re50-small` against the fine NS reference at Re = 50:
///
/// - u and v along VV′ (x = L/2) and DD′: L∞ (points within r_c of the lid corner (L, L) apart)
///   within the 3% of V plus 4 standard errors of the worst particle-sampled point as the
///   run measures them (`total_se_rel`: sampling, coupling noise and what the average keeps of
///   the slow Schwarz mode), and the RMS error L2 within 3% + 1 standard error. The NS part on
///   40 × 24 (h = L/40) is inside the 3%: the 50² NS-only corner-cavity cuts at h = L/50 were
///   within 0.7% of V along VV′ (docs/results.md). The run is warm-started
///   (`schedule.warm_start`: every region starts from the NS solution over the whole cavity) and
///   ends its transient after 60 exchanges instead of the case's 400 from rest: side by side on
///   the portable kernel the warm 60 + 20 exchanges took 200 s against 374 s from rest, with
///   the same errors within their standard errors and a smaller `total_se_rel` (7.9–8.1% against
///   8.9–9.1%; docs/speed-vs-error.md). It averages the case's 10 windows, the knee of its
///   error against the number of windows (the sweep there: max L2 1.92%, max `total_se_rel`
///   8.55% at 10; 1.90% and 8.13% at 20). The slow Schwarz mode's deviation, σ_s ≈ 8% of V as the
///   run measures it before averaging, dominates `total_se_rel` (above the channels' 5% ceiling
///   `MAX_TOTAL_SE`), and the errors it leaves (L∞ 2–11% of V, largest in the MD region under
///   the lid and next to the singular corner) are of that size. The bound here therefore
///   allows `total_se_rel` up to 12%; the full `cavity-re50` (docs/results.md) is where the 3%
///   goal is measured.
/// - the number density along VV′ uniform within the issue's ±3% plus 3 of its standard errors
///   (test-sized: depth 4 and 10 windows), the lid-corner density below 2.0 × the bulk (the
///   paper's limit for the Table 1 fluids);
/// - both particle regions' open sides: particles inserted and deleted, N unchanged, the
///   mass-flux correction applied every exchange; USHER places the MD insertions, and fails on
///   fewer than 10% of them (a broken energy search fails on most).
#[test]
fn cavity_re50_small_matches_the_fine_reference() {
    let out = out_dir("cavity-re50");
    let o = coupler_run(
        &case("cavity-re50-small.toml"),
        &out,
        &[
            "--set",
            "schedule.warm_start=true",
            "--set",
            "phase.transient.max_iterations=60",
        ],
    );
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_cavity(
        &s,
        &Limits {
            total_se: 0.12,
            corner_density: 2.0,
        },
    );
}

/// Bounds of [`assert_cavity`] that differ between the cases.
struct Limits {
    /// ceiling of a cut's `total_se_rel` (fraction of V): above it the run did not settle
    total_se: f64,
    /// the paper's lid-corner density limit (× the bulk): 2.0 for Table 1, 2.5 for Table 2
    corner_density: f64,
}

/// The checks both test-sized cavities share: each cut's L∞ and L2 against the reference, the
/// density along VV′, the lid-corner density, the warm start, and both particle regions' open
/// sides (see `cavity_re50_small_matches_the_fine_reference` for the tolerances).
fn assert_cavity(s: &serde_json::Value, limits: &Limits) {
    assert_eq!(s["status"], "converged", "{s:#}");
    for cut in ["vv_u", "vv_v", "dd_u", "dd_v"] {
        let e = &s["errors"][cut];
        let linf = e["linf_rel"].as_f64().expect("linf_rel");
        let l2 = e["l2_rel"].as_f64().expect("l2_rel");
        let se = e["total_se_rel"].as_f64().expect("total_se_rel");
        assert!(
            se > 0.0 && se < limits.total_se,
            "{cut}: implausible total_se_rel {se}: {e:#}"
        );
        let bound = 0.03 + PROFILE_K * se;
        println!(
            "{cut}: L∞ {linf:.4} V (bound {bound:.4}), L2 {l2:.4} V (bound {:.4})",
            0.03 + se
        );
        assert!(linf <= bound, "{cut}: L∞ {linf} V > {bound}: {e:#}");
        assert!(l2 <= 0.03 + se, "{cut}: L2 {l2} V > {}: {e:#}", 0.03 + se);
    }
    let e = &s["errors"]["vv_u"];
    let dv = e["density_dev"].as_f64().expect("density_dev");
    let dse = e["density_se_rel"].as_f64().expect("density_se_rel");
    println!("VV′ density deviation {dv:.4} (se {dse:.4})");
    assert!(dv <= 0.03 + 3.0 * dse, "density along VV′ deviates by {dv}");
    let m = &s["maps"]["lid_corner_density"];
    let dmax = m["density_max_rel"].as_f64().expect("density_max_rel");
    println!(
        "lid-corner density {dmax:.3} × median at {}",
        m["density_max_at"]
    );
    assert!(
        dmax < limits.corner_density,
        "lid-corner density {dmax} × bulk: {m}"
    );
    assert!(
        s["errors"]["dd_u"]["singular"]["compared"]
            .as_u64()
            .unwrap_or(0)
            >= 1
    );
    assert!(
        s["warm_start"].is_object(),
        "the warm start is not in the summary: {s:#}"
    );
    let iterations = s["iterations"].as_u64().expect("iterations");
    for region in ["md", "dpd"] {
        let ob = &s["regions"][region]["open_boundaries"];
        println!("{region} open boundaries: {ob}");
        let n = |k: &str| ob[k].as_u64().unwrap_or_else(|| panic!("{k} in {ob}"));
        assert!(n("inserted") > 100 && n("deleted") > 100, "{region}: {ob}");
        assert_eq!(
            n("particles"),
            n("initial_particles"),
            "{region}: N changed: {ob}"
        );
        assert_eq!(n("flux_corrections"), iterations, "{region}: {ob}");
        // the wall time per stage of the step: every stage, the pair forces the largest, and
        // their sum within the solver's wall time (models and sampling run side by side, so
        // the sum may pass the step's time by at most the smaller of the two)
        let st = &s["regions"][region]["stages"];
        let sec = |k: &str| st[k].as_f64().unwrap_or_else(|| panic!("{k} in {st}"));
        let names = [
            "drift",
            "insertion",
            "neighbours",
            "pair_forces",
            "finish",
            "models",
            "sampling",
        ];
        let total: f64 = names.iter().map(|k| sec(k)).sum();
        let wall = s["regions"][region]["wall_s"].as_f64().expect("wall_s");
        println!("{region} stages: {st} (sum {total:.2} s, wall {wall:.2} s)");
        assert!(
            names.iter().all(|k| sec(k) <= sec("pair_forces")),
            "{region}: {st}"
        );
        assert!(
            total <= wall + sec("models").min(sec("sampling")) + 0.5,
            "{region}: {st}, wall {wall}"
        );
        assert!(total > 0.5 * wall, "{region}: {st}, wall {wall}");
    }
    let p = &s["regions"]["md"]["open_boundaries"]["placement"];
    let (attempts, failures) = (
        p["attempts"].as_u64().expect("USHER attempts"),
        p["failures"].as_u64().expect("USHER failures"),
    );
    assert!(
        attempts > 100 && (failures as f64) < 0.1 * attempts as f64,
        "{p}"
    );
}

/// `cavity-immiscible-small` (Table 2 fluids, every region in its own units, Re = 50 in each
/// by Eq. 13) against the same fine NS reference at Re = 50, scaled to the case's units (the
/// reference's `length_scale` and `velocity_scale`): the boundary values cross three unit
/// systems on every exchange, so a wrong map of lengths (by L) or velocities (by ν/L) shows as
/// errors of order V. Warm start, 20 transient exchanges of τ = 0.75, 4 windows of τ = 3.75
/// (case file). The same bounds as `cavity_re50_small_matches_the_fine_reference`
/// (3% of V plus 4 standard errors as the run measures them), the lid-corner density below the
/// paper's 2.5 × the bulk for the Table 2 fluids.
#[test]
fn cavity_immiscible_small_matches_the_fine_reference() {
    let out = out_dir("cavity-immiscible");
    let o = coupler_run(&case("cavity-immiscible-small.toml"), &out, &[]);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_cavity(
        &s,
        &Limits {
            total_se: 0.12,
            corner_density: 2.5,
        },
    );
}
