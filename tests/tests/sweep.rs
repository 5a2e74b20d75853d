//! `coupler sweep` (issue 14 item 1): the variants run, the table and the plot are written, and
//! a bad variant is refused before anything runs. Spawns the real `coupler` and `ns-solver`.

use tests::*;

/// Two τ of the NS | NS | NS Couette channel with Aitken (28 and ~20 exchanges, a few seconds
/// each): one run folder per variant, sweep.csv with one row per cut and a `max` row per
/// variant, sweep.md with both, the plot; each variant's result is its own summary's.
#[test]
fn a_sweep_runs_every_variant_and_writes_its_table_and_plot() {
    let out = out_dir("sweep");
    let o = coupler()
        .arg("sweep")
        .arg(case("ns-ns-couette.toml"))
        .args(["--vary", "phase.steady.tau=50,100"])
        .args(["--set", "schedule.acceleration=aitken"])
        .args(["--set", "schedule.timeout_s=120"])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("spawn coupler sweep");
    assert!(o.status.success(), "{}", show(&o));
    for (dir, tau) in [("v1-tau=50", 50.0), ("v2-tau=100", 100.0)] {
        let s = summary(&out.join(dir));
        assert_eq!(s["status"], "converged", "{dir}: {s:#}");
        let it = s["iterations"].as_u64().expect("iterations");
        assert!(it <= 50, "{dir}: {it} exchanges at τ = {tau}");
    }
    let csv = std::fs::read_to_string(out.join("sweep.csv")).expect("sweep.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert!(
        lines[0].starts_with("variant,phase.steady.tau,status"),
        "{csv}"
    );
    // one cut (`profile`) and the `max` row per variant
    assert_eq!(lines.len(), 1 + 2 * 2, "{csv}");
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("v2-tau=100,\"100\",converged")),
        "{csv}"
    );
    let md = std::fs::read_to_string(out.join("sweep.md")).expect("sweep.md");
    assert_eq!(
        md.lines().filter(|l| l.contains("converged")).count(),
        2,
        "{md}"
    );
    let png = std::fs::metadata(out.join("sweep.png")).expect("sweep.png");
    assert!(png.len() > 1000, "sweep.png is {} bytes", png.len());
}

/// A value the case refuses stops the sweep before any variant runs, with the case's own
/// error (exit 2) naming the variant and the key.
#[test]
fn a_bad_variant_is_refused_before_anything_runs() {
    let out = out_dir("sweep-bad");
    let o = coupler()
        .arg("sweep")
        .arg(case("ns-ns-couette.toml"))
        .args(["--vary", "phase.steady.tau=50,0"])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("spawn coupler sweep");
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("tau"), "{err}");
    assert!(
        std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0) == 0,
        "a refused sweep wrote into {}",
        out.display()
    );
}
