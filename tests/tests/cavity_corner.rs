//! The DPD–NS corner cavity (issue 12 item 7, paper §3.2, Figs. 10–13), test-sized
//! (`cases/cavity-corner-re100-small.toml`: L = 50, Re = 100, DPD depth 4, NS 50²): the DPD
//! region over the lid corner has two open sides with normal flow, the NS region is the cavity
//! minus the corner square. Checked against the fine NS reference (256², committed in
//! reference/cavity-corner/re100):
//!
//! - u and v along VV′ and DD′: L∞ (the singular lid corner's points apart) within the issue's
//!   3% of V plus 4 standard errors of the worst particle-sampled point, `total_se_rel` as the
//!   run measures it (sampling, coupling noise and what the average keeps of the slow Schwarz
//!   mode; see tests/triple_decker.rs). The NS part on 50² differs from the 256² reference by
//!   at most 0.7% of V along VV′ and 2% along DD′ outside the particle region (measured with
//!   the same cuts on an NS-only 50² run), inside the 3%.
//! - the number density along VV′ flat within ±3% (the goal), the lid-corner density
//!   below 2.5 × the bulk (the paper's criterion for the Table 2 fluid);
//! - the open sides: particles inserted and deleted, N unchanged (every deletion re-inserts),
//!   no failed insertion, the mass-flux correction applied every exchange;
//! - ∇·v along DD′ and the singular corner's own errors are reported.
//!
//! The run starts from rest, as the case does (600 exchanges, then 40 windows). A warm start with
//! 100 transient exchanges halves the cost, but the slow mode's estimate (from the last half of
//! the transient) then rests on 50 windows: it came out at 2.5–3% of U in two runs and 8.7% in
//! a third, over [`MAX_TOTAL_SE`], with the errors themselves at 2.1–3.4% (docs/results.md).

use tests::*;

#[test]
fn cavity_corner_matches_the_fine_reference() {
    let out = out_dir("cavity-corner");
    let o = coupler_run(&case("cavity-corner-re100-small.toml"), &out, &[]);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    for cut in ["vv_u", "vv_v", "dd_u", "dd_v"] {
        let e = &s["errors"][cut];
        let linf = e["linf_rel"].as_f64().expect("linf_rel");
        let bound = profile_bound(e, 0.03);
        println!("{cut}: L∞ {linf:.4} V (bound {bound:.4})");
        assert!(linf <= bound, "{cut}: L∞ {linf} V > {bound}: {e:#}");
    }
    // VV′ is sampled by DPD above y = 40: its density is flat
    let dv = s["errors"]["vv_u"]["density_dev"]
        .as_f64()
        .expect("density_dev");
    println!("VV′ density deviation {dv:.4}");
    assert!(dv <= 0.03, "density along VV′ deviates by {dv}");
    // the lid corner's density, relative to the map's median
    let m = &s["maps"]["corner_density"];
    let dmax = m["density_max_rel"].as_f64().expect("density_max_rel");
    println!(
        "corner density {dmax:.3} × median at {}",
        m["density_max_at"]
    );
    assert!(dmax < 2.5, "corner density {dmax} × bulk: {m}");
    // the singular corner is reported apart, not dropped
    let sg = &s["errors"]["dd_u"]["singular"];
    assert!(sg["compared"].as_u64().unwrap_or(0) >= 1, "{sg}");
    assert!(s["errors"]["dd_u"]["divergence_max"].is_array());
    // the open sides' balance
    let ob = &s["regions"]["dpd"]["open_boundaries"];
    println!("open boundaries: {ob}");
    let n = |k: &str| ob[k].as_u64().unwrap_or_else(|| panic!("{k} in {ob}"));
    assert!(n("inserted") > 100 && n("deleted") > 100, "{ob}");
    assert_eq!(n("particles"), n("initial_particles"), "N changed: {ob}");
    assert_eq!(n("failed_insertions"), 0, "{ob}");
    let iterations = s["iterations"].as_u64().expect("iterations");
    assert_eq!(n("flux_corrections"), iterations, "{ob}");
}
