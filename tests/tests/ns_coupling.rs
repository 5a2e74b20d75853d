//! Coupling without noise (issue 2, item 5): overlapping NS subdomains exchange boundary
//! values through the coupler; the coupled steady state must equal the exact (channel) or
//! single-domain (cavity) solution to discretisation error. Each test spawns the real
//! `coupler` and `ns-solver` binaries.

use std::path::Path;
use tests::*;

fn run(case_file: &str, tag: &str, set: &[&str]) -> (serde_json::Value, std::path::PathBuf) {
    let out = out_dir(tag);
    let mut extra = Vec::new();
    for s in set {
        extra.push("--set");
        extra.push(s);
    }
    let o = coupler_run(&case(case_file), &out, &extra);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    (s, out)
}

fn err(s: &serde_json::Value, cut: &str, key: &str) -> f64 {
    s["errors"][cut][key]
        .as_f64()
        .unwrap_or_else(|| panic!("errors.{cut}.{key} missing in {s:#}"))
}

/// Steady Couette is linear in y: the MAC discretisation and the linear interpolation of the
/// exchanged values represent it exactly, so what remains is the unconverged part of the
/// Schwarz iteration. The iteration stops when the per-iteration change is below 1e-9·U; the
/// slowest mode decays by e every H²/(π²ν)/τ ≈ 140 iterations, so the remaining error is below
/// ~140·1e-9·U ≈ 1.4e-7·U; we allow 1e-6·U (also covers the linear solvers' tolerance).
const COUPLED_COUETTE_BOUND: f64 = 1e-6;

#[test]
fn couette_three_ns_layers_sequential_and_concurrent() {
    for mode in ["sequential", "concurrent"] {
        let (s, out) = run(
            "ns-ns-couette.toml",
            &format!("couette-{mode}"),
            &[&format!("schedule.mode={mode}")],
        );
        let e = err(&s, "profile", "linf_rel");
        println!(
            "ns-ns-couette {mode}: iterations {} linf_rel {e:.2e} exchange_fraction {}",
            s["iterations"], s["exchange_fraction"]
        );
        assert!(e < COUPLED_COUETTE_BOUND, "{mode}: linf_rel {e}");
        check_run_folder(&out, "profile");
    }
}

/// Steady Poiseuille is quadratic. The 3-point Laplacian is exact for it, and the MAC solution
/// with its wall ghosts is the exact parabola shifted by g h²/(8ν) at cell centres; linear
/// interpolation to a face (where every exchange point and cut point of this case lies, h = 0.25)
/// removes exactly that shift. So face values are exact and only the Schwarz remainder is left,
/// bounded as for Couette.
#[test]
fn poiseuille_three_ns_layers_sequential_and_concurrent() {
    let bound = COUPLED_COUETTE_BOUND;
    for mode in ["sequential", "concurrent"] {
        let (s, out) = run(
            "ns-ns-poiseuille.toml",
            &format!("poiseuille-{mode}"),
            &[&format!("schedule.mode={mode}")],
        );
        let e = err(&s, "profile", "linf_rel");
        println!(
            "ns-ns-poiseuille {mode}: iterations {} linf_rel {e:.2e} (bound {bound:.2e})",
            s["iterations"]
        );
        assert!(e < bound, "{mode}: linf_rel {e} > {bound}");
        check_run_folder(&out, "profile");
    }
}

/// The cavity split in two overlapping subdomains against the single-domain solution on the
/// same 64² grid (issue: within 1e-3 of the lid speed in the max norm), along eight lines
/// crossing both subdomains and the overlap.
#[test]
fn cavity_split_matches_single_domain() {
    let (s, _) = run("ns-ns-cavity.toml", "ns-ns-cavity", &[]);
    let errors = s["errors"].as_object().expect("errors");
    assert_eq!(errors.len(), 8, "{s:#}");
    let worst = errors
        .values()
        .map(|e| e["linf_rel"].as_f64().unwrap_or(f64::INFINITY))
        .fold(0.0, f64::max);
    println!(
        "ns-ns-cavity: iterations {} worst linf_rel {worst:.2e}",
        s["iterations"]
    );
    assert!(
        worst < 1e-3,
        "max-norm difference {worst} ≥ 1e-3 of the lid speed: {s:#}"
    );
}

/// The cavity as an L-shaped NS region whose inner edges take their velocity from an NS square
/// over the lid corner (the DPD–NS corner case of issue 12 with NS in place of DPD), against
/// the single-domain run on the same 64² grid, along ten lines (two through the excluded
/// square). The exchange points are the receiving grids' own faces and centres on aligned
/// grids, so the coupled steady state is the single-domain discrete solution; what remains is
/// each run's distance to its steady state: both stop when the per-exchange change is below
/// 1e-6 U, and the flow relaxes by ~0.12 per exchange (0.3 per unit time, τ = 0.4), so each is
/// within ~1e-5 U of it, 2e-5 U for the difference.
#[test]
fn cavity_l_shape_and_corner_square_match_single_domain() {
    let (s, _) = run("ns-ns-corner.toml", "ns-ns-corner", &[]);
    let errors = s["errors"].as_object().expect("errors");
    assert_eq!(errors.len(), 10, "{s:#}");
    let worst = errors
        .values()
        .map(|e| e["linf_rel"].as_f64().unwrap_or(f64::INFINITY))
        .fold(0.0, f64::max);
    println!(
        "ns-ns-corner: iterations {} worst linf_rel {worst:.2e}",
        s["iterations"]
    );
    assert!(
        worst < 2e-5,
        "max-norm difference {worst} ≥ 2e-5 of the lid speed: {s:#}"
    );
}

/// The single-region cavity case reports its errors against Ghia et al. (1982) along both
/// centrelines; at 128² they are within 0.01 (the 2nd-order MAC error is ~1e-3 here, Ghia's
/// own tables are off the converged solution by up to ~0.008).
#[test]
fn cavity_re100_case_reports_ghia_errors() {
    let (s, out) = run("ns-cavity-re100.toml", "ns-cavity-re100", &[]);
    let eu = err(&s, "u_vertical_centreline", "linf");
    let ev = err(&s, "v_horizontal_centreline", "linf");
    println!(
        "ns-cavity-re100: iterations {} wall {} s max|du| {eu:.4} max|dv| {ev:.4}",
        s["iterations"], s["wall_s"]
    );
    assert!(eu <= 0.01 && ev <= 0.01, "Ghia errors u {eu} v {ev}");
    assert!(s["errors"]["u_vertical_centreline"]["reference"]
        .as_str()
        .unwrap_or_default()
        .contains("ghia1982"));
    assert!(
        out.join("cavity.vtk").is_file(),
        "NS field written for ParaView"
    );
    check_run_folder(&out, "u_vertical_centreline");
}

fn check_run_folder(out: &Path, cut: &str) {
    let (header, rows) = read_csv(&out.join(format!("{cut}.csv")));
    assert_eq!(&header[..5], &["s", "x", "y", "u", "v"]);
    assert!(header.contains(&"u_ref".to_string()));
    assert!(rows.len() >= 2);
    let png = std::fs::metadata(out.join(format!("{cut}.png"))).expect("plot written");
    assert!(png.len() > 1000);
}
