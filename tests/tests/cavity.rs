//! The triple-decker cavities (issue 13, paper §3.2, Figs. 4–9).
//!
//! - `coupler check` reproduces the paper's a priori sampling estimates (Eqs. 1–2) from the
//!   case files alone: for `cavity-re50` (Table 1 MD, v̄ = 0.576, V = 8.33) M_v = 48.2 and
//!   M_v^c = 8680 with E_v ≈ 22% at τ = 450 steps; for `cavity-immiscible` (Table 2 MD in its own
//!   units, v̄ = 1.22 by Eq. 13, V = 33.2) M_v = 24.28 and M_v^c = 3237 (3238 unrounded).
//! - `cavity-re50-small` (L = 20, Re = 50, depth 3): MD under the lid with an open bottom side
//!   (USHER), DPD with open top and bottom sides, NS below, against the fine NS reference at
//!   Re = 50 scaled to L and V (see the test's comments for the tolerances).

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
