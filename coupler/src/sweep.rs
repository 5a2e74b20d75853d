//! `coupler sweep`: one case run with each combination of the values of some keys, and the
//! table and plot of wall time against error (error against the cut references, the measured
//! standard error, and the Eqs. 1–2 prediction of the boundary-sample error).

use crate::error::CouplerError;
use plotters::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Arguments of `coupler sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Case file.
    case: PathBuf,
    /// A key and its values, KEY=V1,V2,... (any `--set` key; repeatable: every combination
    /// runs).
    #[arg(long = "vary", value_name = "KEY=V1,V2,...", required = true)]
    vary: Vec<String>,
    /// Folder of the sweep: one run folder per variant and sweep.{csv,md,png}
    /// (default runs/<case>-sweep-<time>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a case key in every variant: KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Replace a region's solver binary in every variant: NAME.binary=PATH (repeatable).
    #[arg(long = "region", value_name = "NAME.binary=PATH")]
    regions: Vec<String>,
}

/// One key and the values it takes.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    key: String,
    values: Vec<String>,
}

/// `KEY=V1,V2,...`; a value list in brackets (`KEY=[a,b],[c,d]`) is one value each.
fn parse_axis(s: &str) -> Result<Axis, CouplerError> {
    let usage = |why: &str| CouplerError::Usage(format!("--vary {s}: {why} (KEY=V1,V2,...)"));
    let (key, vals) = s.split_once('=').ok_or_else(|| usage("no `=`"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(usage("no key before `=`"));
    }
    let mut values = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for ch in vals.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 {
            values.push(std::mem::take(&mut cur));
        } else {
            cur.push(ch);
        }
    }
    values.push(cur);
    let values: Vec<String> = values.into_iter().map(|v| v.trim().to_string()).collect();
    if values.iter().any(|v| v.is_empty()) {
        return Err(usage("an empty value"));
    }
    if depth != 0 {
        return Err(usage("unbalanced brackets"));
    }
    Ok(Axis {
        key: key.to_string(),
        values,
    })
}

/// Every combination of the axes' values, the first axis slowest.
fn combinations(axes: &[Axis]) -> Vec<Vec<(String, String)>> {
    let mut out: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for a in axes {
        out = out
            .into_iter()
            .flat_map(|c| {
                a.values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((a.key.clone(), v.clone()));
                    c
                })
            })
            .collect();
    }
    out
}

/// A folder name for a variant: `v3-tau=10` (characters outside [A-Za-z0-9._=-] become `_`).
fn variant_dir(i: usize, combo: &[(String, String)]) -> String {
    let tag: Vec<String> = combo
        .iter()
        .map(|(k, v)| {
            let short = k.rsplit('.').next().unwrap_or(k);
            format!("{short}={v}")
        })
        .collect();
    let raw = format!("v{}-{}", i + 1, tag.join("-"));
    raw.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// What one variant's run gave.
#[derive(Debug, Clone, Default)]
struct Row {
    combo: Vec<(String, String)>,
    dir: String,
    status: String,
    exit: i32,
    iterations: Option<u64>,
    wall_s: Option<f64>,
    /// Per cut: (name, L∞/V, L2/V, total se/V).
    cuts: Vec<(String, f64, f64, f64)>,
    /// Largest Eqs. 1–2 standard error of a boundary sample at the end, / V.
    se_predicted: Option<f64>,
}

impl Row {
    fn max_of(&self, f: impl Fn(&(String, f64, f64, f64)) -> f64) -> Option<f64> {
        self.cuts
            .iter()
            .map(f)
            .filter(|x| x.is_finite())
            .reduce(f64::max)
    }
    fn linf(&self) -> Option<f64> {
        self.max_of(|c| c.1)
    }
    fn l2(&self) -> Option<f64> {
        self.max_of(|c| c.2)
    }
    fn se(&self) -> Option<f64> {
        self.max_of(|c| c.3)
    }
}

/// Read a finished variant's `summary.json`; `v`: the case's velocity scale.
fn read_row(dir: &Path, v: f64, row: &mut Row) {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        if row.status.is_empty() {
            row.status = "no summary".into();
        }
        return;
    };
    let Ok(s) = serde_json::from_str::<Value>(&text) else {
        row.status = "unreadable summary".into();
        return;
    };
    row.status = s["status"].as_str().unwrap_or("?").to_string();
    row.iterations = s["iterations"].as_u64();
    row.wall_s = s["wall_s"].as_f64();
    if let Some(errs) = s["errors"].as_object() {
        for (name, e) in errs {
            let g = |k: &str| e[k].as_f64().unwrap_or(f64::NAN);
            row.cuts
                .push((name.clone(), g("linf_rel"), g("l2_rel"), g("total_se_rel")));
        }
    }
    if let Some(st) = s["statistical_error"].as_object() {
        row.se_predicted = st
            .values()
            .filter_map(|x| x["se_final_expected"].as_f64())
            .map(|x| x / v.max(f64::MIN_POSITIVE))
            .reduce(f64::max);
    }
}

/// Run the sweep; exit 0 when every variant ran to its end (converged or not steady: the
/// table says which), 1 when a variant failed.
pub fn run(args: &SweepArgs) -> Result<ExitCode, CouplerError> {
    let axes: Vec<Axis> = args
        .vary
        .iter()
        .map(|s| parse_axis(s))
        .collect::<Result<_, _>>()?;
    for (i, a) in axes.iter().enumerate() {
        if axes[..i].iter().any(|b| b.key == a.key) {
            return Err(CouplerError::Usage(format!(
                "--vary {}: the key is varied twice; give its values once",
                a.key
            )));
        }
    }
    let combos = combinations(&axes);
    let exe = std::env::current_exe().map_err(|e| {
        CouplerError::Usage(format!("cannot find the coupler's own executable: {e}"))
    })?;
    let common: Vec<String> = args
        .set
        .iter()
        .flat_map(|s| ["--set".to_string(), s.clone()])
        .chain(
            args.regions
                .iter()
                .flat_map(|s| ["--region".to_string(), s.clone()]),
        )
        .collect();
    let variant_args = |combo: &[(String, String)]| -> Vec<String> {
        let mut a = common.clone();
        for (k, v) in combo {
            a.extend(["--set".to_string(), format!("{k}={v}")]);
        }
        a
    };
    // every variant must be a valid case before any runs
    let mut scales = Vec::new();
    for (i, combo) in combos.iter().enumerate() {
        let mut sets = args.set.clone();
        sets.extend(combo.iter().map(|(k, v)| format!("{k}={v}")));
        scales.push(
            proto::Case::load_with(&args.case, &sets)?
                .velocity_scale
                .abs(),
        );
        let o = Command::new(&exe)
            .arg("check")
            .arg(&args.case)
            .args(variant_args(combo))
            .output()
            .map_err(|e| CouplerError::Usage(format!("cannot run `coupler check`: {e}")))?;
        if !o.status.success() {
            return Err(CouplerError::Usage(format!(
                "variant {} ({}) is not a valid case:\n{}",
                i + 1,
                describe_combo(combo),
                String::from_utf8_lossy(&o.stderr).trim()
            )));
        }
    }
    let out = match &args.out {
        Some(o) => o.clone(),
        None => {
            let stem = args
                .case
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "case".into());
            let t = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            PathBuf::from("runs").join(format!("{stem}-sweep-{t}"))
        }
    };
    std::fs::create_dir_all(&out).map_err(|e| CouplerError::Output {
        path: out.clone(),
        reason: e.to_string(),
    })?;
    let mut rows = Vec::new();
    for (i, combo) in combos.iter().enumerate() {
        let dir = variant_dir(i, combo);
        let run_dir = out.join(&dir);
        eprintln!(
            "sweep: variant {}/{} ({}) → {}",
            i + 1,
            combos.len(),
            describe_combo(combo),
            run_dir.display()
        );
        let t0 = std::time::Instant::now();
        let st = Command::new(&exe)
            .arg("run")
            .arg(&args.case)
            .arg("--out")
            .arg(&run_dir)
            .arg("--clear")
            .arg("--quiet")
            .args(variant_args(combo))
            .stdout(std::process::Stdio::null())
            .status()
            .map_err(|e| CouplerError::Usage(format!("cannot run `coupler run`: {e}")))?;
        let mut row = Row {
            combo: combo.clone(),
            dir: dir.clone(),
            exit: st.code().unwrap_or(-1),
            ..Row::default()
        };
        read_row(&run_dir, scales[i], &mut row);
        if row.wall_s.is_none() {
            row.wall_s = Some(t0.elapsed().as_secs_f64());
        }
        eprintln!(
            "sweep: variant {}: {} in {:.1} s, max L∞ {} V, max se {} V",
            i + 1,
            row.status,
            row.wall_s.unwrap_or(f64::NAN),
            pct(row.linf()),
            pct(row.se())
        );
        rows.push(row);
        // the table so far, so that a long sweep can be read while it runs
        write_tables(&out, &axes, &rows)?;
    }
    if let Err(e) = plot(&out.join("sweep.png"), &args.case, &rows) {
        return Err(CouplerError::Output {
            path: out.join("sweep.png"),
            reason: e.to_string(),
        });
    }
    println!("{}", markdown(&axes, &rows));
    println!(
        "sweep: {} variants; table {}, plot {}",
        rows.len(),
        out.join("sweep.md").display(),
        out.join("sweep.png").display()
    );
    let failed = rows.iter().filter(|r| r.exit != 0 && r.exit != 4).count();
    if failed > 0 {
        eprintln!("sweep: {failed} variant(s) failed; their run folders say why");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn describe_combo(combo: &[(String, String)]) -> String {
    combo
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn pct(x: Option<f64>) -> String {
    match x {
        Some(x) if x.is_finite() && x.abs() >= 1e-4 => format!("{:.2}%", 100.0 * x),
        Some(x) if x.is_finite() => format!("{:.1e}%", 100.0 * x),
        _ => "–".into(),
    }
}

fn num(x: Option<f64>) -> String {
    match x {
        Some(x) if x.is_finite() => format!("{x:.6e}"),
        _ => String::new(),
    }
}

/// `sweep.csv` (one row per variant and cut, plus the maxima) and `sweep.md`.
fn write_tables(out: &Path, axes: &[Axis], rows: &[Row]) -> Result<(), CouplerError> {
    let mut csv = String::new();
    let keys: Vec<&str> = axes.iter().map(|a| a.key.as_str()).collect();
    csv.push_str(&format!(
        "variant,{},status,exit,exchanges,wall_s,cut,linf_rel,l2_rel,total_se_rel,se_predicted_rel\n",
        keys.join(",")
    ));
    for r in rows {
        let vals: Vec<&str> = r.combo.iter().map(|(_, v)| v.as_str()).collect();
        let head = format!(
            "{},{},{},{},{},{}",
            r.dir,
            vals.iter()
                .map(|v| format!("\"{v}\""))
                .collect::<Vec<_>>()
                .join(","),
            r.status,
            r.exit,
            r.iterations.map(|n| n.to_string()).unwrap_or_default(),
            num(r.wall_s)
        );
        let mut cuts = r.cuts.clone();
        cuts.push(("max".into(), f64::NAN, f64::NAN, f64::NAN));
        for (name, linf, l2, se) in cuts {
            let (linf, l2, se) = if name == "max" {
                (r.linf(), r.l2(), r.se())
            } else {
                (Some(linf), Some(l2), Some(se))
            };
            csv.push_str(&format!(
                "{head},{name},{},{},{},{}\n",
                num(linf),
                num(l2),
                num(se),
                num(r.se_predicted)
            ));
        }
    }
    let write = |name: &str, text: &str| {
        std::fs::write(out.join(name), text).map_err(|e| CouplerError::Output {
            path: out.join(name),
            reason: e.to_string(),
        })
    };
    write("sweep.csv", &csv)?;
    write("sweep.md", &markdown(axes, rows))
}

/// The table of maxima over the cuts, one row per variant.
fn markdown(axes: &[Axis], rows: &[Row]) -> String {
    let mut s = String::new();
    let keys: Vec<String> = axes.iter().map(|a| format!("`{}`", a.key)).collect();
    s.push_str(&format!(
        "| {} | status | exchanges | wall | max L∞ / V | max L2 / V | max se / V | Eqs. 1–2 se / V |\n",
        keys.join(" | ")
    ));
    s.push_str(&format!("|{}\n", "---|".repeat(axes.len() + 7)));
    for r in rows {
        let vals: Vec<&str> = r.combo.iter().map(|(_, v)| v.as_str()).collect();
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            vals.join(" | "),
            r.status,
            r.iterations.map(|n| n.to_string()).unwrap_or_default(),
            r.wall_s.map(|w| format!("{w:.1} s")).unwrap_or_default(),
            pct(r.linf()),
            pct(r.l2()),
            pct(r.se()),
            pct(r.se_predicted)
        ));
    }
    s
}

/// Wall time (log axis) against the largest L∞ and L2 over the cuts, with the measured standard
/// error as a bar and the Eqs. 1–2 prediction beside each point.
fn plot(path: &Path, case: &Path, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    crate::plot::register_font()?;
    let pts: Vec<&Row> = rows
        .iter()
        .filter(|r| r.wall_s.is_some_and(|w| w > 0.0) && r.linf().is_some())
        .collect();
    let root = BitMapBackend::new(path, (960, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let (wlo, whi) = pts
        .iter()
        .filter_map(|r| r.wall_s)
        .fold((f64::INFINITY, 0.0f64), |(a, b), w| (a.min(w), b.max(w)));
    let (wlo, whi) = if wlo.is_finite() {
        (wlo / 1.5, whi * 1.5)
    } else {
        (1.0, 10.0)
    };
    // log–log: errors of a continuum and of a particle case differ by decades
    let vals: Vec<f64> = pts
        .iter()
        .flat_map(|r| {
            [
                r.linf(),
                r.l2(),
                r.l2().zip(r.se()).map(|(a, b)| a + b),
                r.se_predicted,
            ]
        })
        .flatten()
        .filter(|x| x.is_finite() && *x > 0.0)
        .map(|x| 100.0 * x)
        .collect();
    let elo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
    let ehi = vals.iter().cloned().fold(0.0f64, f64::max);
    let (elo, ehi) = if elo.is_finite() && ehi > 0.0 {
        (elo / 2.0, ehi * 2.0)
    } else {
        (1e-3, 10.0)
    };
    let floor = elo;
    let name = case
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{name}: wall time against error"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(wlo.log10()..whi.log10(), elo.log10()..ehi.log10())?;
    // both axes are log10 of the value, labelled with the value itself
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("error / V (%)")
        .x_label_formatter(&|x| short(10f64.powf(*x)))
        .y_label_formatter(&|y| short(10f64.powf(*y)))
        .draw()?;
    let at = |w: f64, e: f64| (w.log10(), e.max(floor).log10());
    let linf: Vec<(f64, f64)> = pts
        .iter()
        .filter_map(|r| Some(at(r.wall_s?, 100.0 * r.linf()?)))
        .collect();
    chart
        .draw_series(linf.iter().map(|&p| Circle::new(p, 5, BLUE.filled())))?
        .label("max L∞ over the cuts")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLUE.filled()));
    let l2: Vec<(f64, f64, f64)> = pts
        .iter()
        .filter_map(|r| Some((r.wall_s?, 100.0 * r.l2()?, 100.0 * r.se().unwrap_or(0.0))))
        .collect();
    chart
        .draw_series(l2.iter().map(|&(w, e, se)| {
            ErrorBar::new_vertical(
                w.log10(),
                at(w, e - se).1,
                at(w, e).1,
                at(w, e + se).1,
                RED.filled(),
                8,
            )
        }))?
        .label("max L2 over the cuts, ± measured se")
        .legend(|(x, y)| {
            EmptyElement::at((x + 10, y))
                + Circle::new((0, 0), 3, RED.filled())
                + PathElement::new(vec![(0, -6), (0, 6)], RED.stroke_width(1))
        });
    let pred: Vec<(f64, f64)> = pts
        .iter()
        .filter_map(|r| Some(at(r.wall_s? * 1.05, 100.0 * r.se_predicted?)))
        .collect();
    if !pred.is_empty() {
        chart
            .draw_series(
                pred.iter()
                    .map(|&p| TriangleMarker::new(p, 5, BLACK.stroke_width(1))),
            )?
            .label("Eqs. 1–2 se of a boundary sample")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 5, BLACK.stroke_width(1)));
    }
    for r in &pts {
        if let (Some(w), Some(e)) = (r.wall_s, r.linf()) {
            let label = r
                .combo
                .iter()
                .map(|(_, v)| v.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            chart.draw_series(std::iter::once(Text::new(
                label,
                at(w * 1.08, 100.0 * e),
                ("sans-serif", 14),
            )))?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}

/// A tick label: 2 significant digits, scientific outside [0.01, 10⁴).
fn short(x: f64) -> String {
    let a = x.abs();
    if (0.01..1e4).contains(&a) {
        let d = if a >= 10.0 {
            0
        } else {
            1 + (-a.log10()).floor().max(0.0) as usize
        };
        format!("{x:.d$}")
    } else {
        format!("{x:.1e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_values_and_bracketed_lists() {
        let a = parse_axis("phase.average.tau=5, 10,20").expect("parse");
        assert_eq!(a.key, "phase.average.tau");
        assert_eq!(a.values, ["5", "10", "20"]);
        let b = parse_axis("region.md.x=[0,10],[0,20]").expect("parse");
        assert_eq!(b.values, ["[0,10]", "[0,20]"]);
        for bad in ["tau", "=1,2", "tau=1,,2", "x=[0,1"] {
            assert!(parse_axis(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn combinations_run_every_pair_first_axis_slowest() {
        let axes = [
            parse_axis("a=1,2").expect("a"),
            parse_axis("b=x,y,z").expect("b"),
        ];
        let c = combinations(&axes);
        assert_eq!(c.len(), 6);
        assert_eq!(c[0], [("a".into(), "1".into()), ("b".into(), "x".into())]);
        assert_eq!(c[5], [("a".into(), "2".into()), ("b".into(), "z".into())]);
        assert_eq!(variant_dir(2, &c[2]), "v3-a=1-b=z");
        assert_eq!(short(12.589), "13");
        assert_eq!(short(2.51), "2.5");
        assert_eq!(short(0.063), "0.06");
        assert_eq!(short(2.5e-8), "2.5e-8");
        assert_eq!(
            variant_dir(0, &[("region.md.x".into(), "[0, 1]".into())]),
            "v1-x=_0__1_"
        );
    }
}
