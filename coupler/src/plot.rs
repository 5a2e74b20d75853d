//! PNG plots: each cut against its reference, its density and ∇·v, and each field map.

use crate::output::{CutResult, MapResult};
use plotters::prelude::*;
use proto::case::Case;
use std::path::Path;
use std::sync::Once;

/// Registers the bundled DejaVu Sans as plotters' `sans-serif` (pure-Rust text rendering).
pub(crate) fn register_font() -> Result<(), Box<dyn std::error::Error>> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        )
        .map_err(|_| "the bundled DejaVu Sans font cannot be read".to_string());
    });
    result.map_err(Into::into)
}

/// One marker and shading colour per region, by its index in the case.
const REGION_COLOURS: [RGBColor; 4] = [
    RGBColor(0, 140, 0),
    RGBColor(230, 120, 0),
    RGBColor(120, 0, 160),
    RGBColor(0, 140, 140),
];

/// Maximal runs of equal values: (value, first index, last index).
fn region_runs(region: &[usize]) -> Vec<(usize, usize, usize)> {
    let mut out: Vec<(usize, usize, usize)> = Vec::new();
    for (k, &r) in region.iter().enumerate() {
        match out.last_mut() {
            Some(last) if last.0 == r && last.2 + 1 == k => last.2 = k,
            _ => out.push((r, k, k)),
        }
    }
    out
}

/// Maximal runs of `Some`: (first index, last index).
fn some_runs(v: &[Option<f64>]) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (k, x) in v.iter().enumerate() {
        if x.is_none() {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.1 + 1 == k => last.1 = k,
            _ => out.push((k, k)),
        }
    }
    out
}

/// A plot of one cut.
pub type CutPlot = fn(&Path, &Case, &CutResult) -> Result<(), Box<dyn std::error::Error>>;

/// Plot scales: (length, velocity) that coordinates and velocities are divided by, and the
/// axis names. With `length_scale` the paper's x/L and u/V; else case units.
fn scales(case: &Case) -> (f64, f64, &'static str, &'static str) {
    match case.length_scale {
        Some(l) => (l, case.velocity_scale, "/ L", "/ V"),
        None => (1.0, 1.0, "", ""),
    }
}

/// Smallest and largest finite value; (0, 1) when there is none, widened when they are equal.
fn extent_of(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in vals.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        return (lo - 0.5 * lo.abs().max(1e-3), hi + 0.5 * hi.abs().max(1e-3));
    }
    (lo, hi)
}

/// [`extent_of`] with 5% padding on each side, for an axis.
fn range_of(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = extent_of(vals);
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// One quantity along the cut against s (only where it is known), as `<cut>-<what>.png`.
fn cut_series_plot(
    path: &Path,
    case: &Case,
    c: &CutResult,
    title: String,
    y_desc: &str,
    pts: Vec<(f64, f64)>,
    zero_line: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    register_font()?;
    let (ls, _, lname, _) = scales(case);
    let root = BitMapBackend::new(path, (960, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let smax = c.st.s.last().cloned().unwrap_or(1.0).max(1e-12) / ls;
    let (lo, hi) = range_of(pts.iter().map(|p| p.1).chain(zero_line.then_some(0.0)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..smax, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc(format!("s {lname} along {}", c.name))
        .y_desc(y_desc)
        .draw()?;
    if zero_line {
        chart.draw_series(LineSeries::new(
            vec![(0.0, 0.0), (smax, 0.0)],
            BLACK.mix(0.4).stroke_width(1),
        ))?;
    }
    chart.draw_series(LineSeries::new(pts.clone(), BLUE.stroke_width(2)))?;
    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))?;
    root.present()?;
    Ok(())
}

/// Number density along the cut relative to its mean over the particle-sampled points
/// (`<cut>-density.png`); nothing where no point is particle-sampled.
pub fn cut_density_plot(
    path: &Path,
    case: &Case,
    c: &CutResult,
) -> Result<(), Box<dyn std::error::Error>> {
    let (bulks, rel) = c.relative_density();
    if bulks.is_empty() {
        return Ok(());
    }
    let mean = bulks
        .iter()
        .map(|(r, b)| format!("{} {b:.3}", case.regions[*r].name))
        .collect::<Vec<_>>()
        .join(", ");
    let (ls, ..) = scales(case);
    let pts =
        c.st.s
            .iter()
            .zip(&rel)
            .filter_map(|(s, d)| d.map(|d| (*s / ls, d)))
            .collect();
    let dev = c.errors.as_ref().and_then(|e| e.density_dev);
    let title = match dev {
        Some(d) => format!(
            "{} — {}: number density / its region's mean ({mean}), largest deviation {:.1}%",
            case.name,
            c.name,
            100.0 * d
        ),
        None => format!(
            "{} — {}: number density / its region's mean ({mean})",
            case.name, c.name
        ),
    };
    cut_series_plot(path, case, c, title, "n / n̄", pts, false)
}

/// ∇·v along the cut (`<cut>-divergence.png`, with `divergence_h`), times L/V with
/// `length_scale`.
pub fn cut_divergence_plot(
    path: &Path,
    case: &Case,
    c: &CutResult,
) -> Result<(), Box<dyn std::error::Error>> {
    let Some(div) = &c.divergence else {
        return Ok(());
    };
    let (ls, vs, ..) = scales(case);
    let pts =
        c.st.s
            .iter()
            .zip(div)
            .filter_map(|(s, d)| d.map(|d| (*s / ls, d * ls / vs)))
            .collect();
    let y = if case.length_scale.is_some() {
        "∇·v · L / V"
    } else {
        "∇·v"
    };
    let title = format!(
        "{} — {}: divergence of the velocity ({y})",
        case.name, c.name
    );
    cut_series_plot(path, case, c, title, y, pts, true)
}

/// Colour of t in [0, 1]: a perceptually ordered blue–green–yellow ramp (viridis-like).
fn ramp(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let t = t.clamp(0.0, 1.0);
    let k = STOPS.iter().position(|s| s.0 >= t).unwrap_or(4).max(1);
    let (a, b) = (STOPS[k - 1], STOPS[k]);
    let f = (t - a.0) / (b.0 - a.0);
    let c = |i: usize| (a.1[i] + f * (b.1[i] - a.1[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Field map (`<map>.png`): the number density relative to its median where particles are
/// sampled (the paper's Fig. 9), else the speed |v| / V; levels in bands of 1/20 of the range,
/// so that equal colours are contours.
pub fn map_plot(path: &Path, case: &Case, m: &MapResult) -> Result<(), Box<dyn std::error::Error>> {
    register_font()?;
    let (ls, vs, lname, vname) = scales(case);
    let (bulks, rel) = m.relative_density();
    let (vals, what): (Vec<Option<f64>>, String) = match bulks.is_empty() {
        false => {
            let med = bulks
                .iter()
                .map(|(r, b)| format!("{} {b:.3}", case.regions[*r].name))
                .collect::<Vec<_>>()
                .join(", ");
            (rel, format!("number density / its region's median ({med})"))
        }
        true => (
            m.u.iter()
                .zip(&m.v)
                .map(|(u, v)| Some((*u)?.hypot((*v)?) / vs))
                .collect(),
            format!("speed |v| {vname}"),
        ),
    };
    let (lo, hi) = extent_of(vals.iter().flatten().cloned());
    const BANDS: f64 = 20.0;
    let level = |v: f64| ((v - lo) / (hi - lo) * BANDS).floor().min(BANDS - 1.0) / (BANDS - 1.0);
    let root = BitMapBackend::new(path, (900, 760)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot, bar) = root.split_horizontally(780);
    let [x, y] = m.extent;
    let mut chart = ChartBuilder::on(&plot)
        .caption(
            format!("{} — {}: {what}", case.name, m.name),
            ("sans-serif", 18),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x[0] / ls..x[1] / ls, y[0] / ls..y[1] / ls)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("x {lname}"))
        .y_desc(format!("y {lname}"))
        .draw()?;
    let (dx, dy) = ((x[1] - x[0]) / m.nx as f64, (y[1] - y[0]) / m.ny as f64);
    chart.draw_series(m.points.iter().zip(&vals).filter_map(|(p, v)| {
        let v = (*v)?;
        let (x0, y0) = ((p[0] - 0.5 * dx) / ls, (p[1] - 0.5 * dy) / ls);
        Some(Rectangle::new(
            [(x0, y0), (x0 + dx / ls, y0 + dy / ls)],
            ramp(level(v)).filled(),
        ))
    }))?;
    // colour bar
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_style(("sans-serif", 14))
        .draw()?;
    let n = BANDS as usize;
    cb.draw_series((0..n).map(|k| {
        let (a, b) = (
            lo + (hi - lo) * k as f64 / BANDS,
            lo + (hi - lo) * (k + 1) as f64 / BANDS,
        );
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ramp(k as f64 / (BANDS - 1.0)).filled(),
        )
    }))?;
    root.present()?;
    Ok(())
}

/// Draw u (and v where it is compared or non-zero) along the cut, with the reference.
pub fn cut_plot(path: &Path, case: &Case, c: &CutResult) -> Result<(), Box<dyn std::error::Error>> {
    register_font()?;
    let root = BitMapBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (ls, vs, lname, vname) = scales(case);
    let sc: Vec<f64> = c.st.s.iter().map(|s| s / ls).collect();
    let cu: Vec<f64> = c.u.iter().map(|u| u / vs).collect();
    let cv: Vec<f64> = c.v.iter().map(|v| v / vs).collect();
    let refs_u: Vec<(f64, f64)> = sc
        .iter()
        .zip(&c.st.reference)
        .filter_map(|(s, r)| r[0].map(|u| (*s, u / vs)))
        .collect();
    let refs_v: Vec<(f64, f64)> = sc
        .iter()
        .zip(&c.st.reference)
        .filter_map(|(s, r)| r[1].map(|v| (*s, v / vs)))
        .collect();
    let show_v = !refs_v.is_empty() && refs_v.iter().any(|p| p.1 != 0.0)
        || c.v.iter().any(|v| v.abs() > 1e-3 * case.velocity_scale);
    let (c_u, c_v) = (&cu, &cv);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |x: f64| {
        if x.is_finite() {
            lo = lo.min(x);
            hi = hi.max(x);
        }
    };
    c_u.iter().for_each(|&x| take(x));
    refs_u.iter().for_each(|p| take(p.1));
    if show_v {
        c_v.iter().for_each(|&x| take(x));
        refs_v.iter().for_each(|p| take(p.1));
    }
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        hi = lo + 1.0;
    }
    let pad = 0.05 * (hi - lo);
    let smax = sc.last().cloned().unwrap_or(1.0).max(1e-12);
    let title = match &c.errors {
        Some(e) => format!(
            "{} — {}: L∞ {:.3e} ({:.2}% of U), L2 {:.2}%",
            case.name,
            c.name,
            e.linf,
            100.0 * e.linf_rel,
            100.0 * e.l2_rel
        ),
        None => format!("{} — {}", case.name, c.name),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..smax, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc(format!(
            "s {lname} along {} ({:?} → {:?})",
            c.name,
            c.st.points.first().cloned().unwrap_or_default(),
            c.st.points.last().cloned().unwrap_or_default()
        ))
        .y_desc(format!("velocity {vname}"))
        .draw()?;
    // the stretch of the cut each region's values came from, shaded in its marker colour
    let (ylo, yhi) = (lo - pad, hi + pad);
    for (ri, k0, k1) in region_runs(&c.region) {
        let a = if k0 == 0 {
            0.0
        } else {
            0.5 * (sc[k0 - 1] + sc[k0])
        };
        let b = if k1 + 1 >= sc.len() {
            smax
        } else {
            0.5 * (sc[k1] + sc[k1 + 1])
        };
        let col = REGION_COLOURS[ri % REGION_COLOURS.len()];
        chart.draw_series(std::iter::once(Rectangle::new(
            [(a, ylo), (b, yhi)],
            col.mix(0.08).filled(),
        )))?;
    }
    // ± one standard error of the particle-sampled values (the largest of the a priori and the
    // measured estimates at each point)
    let se: Vec<Option<f64>> = (0..sc.len())
        .map(|k| {
            let a = c.averaged.get(k).and_then(|a| a.as_ref());
            [
                c.se.get(k).copied().flatten(),
                a.and_then(|a| a.window),
                a.and_then(|a| a.batch),
            ]
            .into_iter()
            .flatten()
            .filter(|x| x.is_finite())
            .reduce(f64::max)
            .map(|x| x / vs)
        })
        .collect();
    let mut band_label = true;
    for (vals, col) in [(c_u, BLUE), (c_v, RED)] {
        if std::ptr::eq(vals, c_v) && !show_v {
            continue;
        }
        for (k0, k1) in some_runs(&se) {
            let mut poly: Vec<(f64, f64)> = (k0..=k1)
                .filter_map(|k| Some((sc[k], vals[k] + se[k]?)))
                .collect();
            poly.extend(
                (k0..=k1)
                    .rev()
                    .filter_map(|k| Some((sc[k], vals[k] - se[k]?))),
            );
            let series = chart.draw_series(std::iter::once(Polygon::new(poly, col.mix(0.18))))?;
            if band_label {
                band_label = false;
                series.label("± 1 standard error").legend(move |(x, y)| {
                    Rectangle::new([(x, y - 4), (x + 20, y + 4)], col.mix(0.18).filled())
                });
            }
        }
    }
    let pts_u: Vec<(f64, f64)> = sc.iter().cloned().zip(c_u.iter().cloned()).collect();
    chart
        .draw_series(LineSeries::new(pts_u.clone(), BLUE.stroke_width(2)))?
        .label("u (coupled)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if show_v {
        let pts_v: Vec<(f64, f64)> = sc.iter().cloned().zip(c_v.iter().cloned()).collect();
        chart
            .draw_series(LineSeries::new(pts_v, RED.stroke_width(2)))?
            .label("v (coupled)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    }
    // which region each value came from: one marker colour per region
    for (ri, r) in case.regions.iter().enumerate() {
        let col = REGION_COLOURS[ri % REGION_COLOURS.len()];
        let mine = |vals: &[f64]| -> Vec<(f64, f64)> {
            (0..vals.len())
                .filter(|&k| c.region[k] == ri)
                .map(|k| (sc[k], vals[k]))
                .collect()
        };
        let pu = mine(c_u);
        if pu.is_empty() {
            continue;
        }
        let mut pts = pu;
        if show_v {
            pts.extend(mine(c_v));
        }
        chart
            .draw_series(
                pts.into_iter()
                    .map(move |p| Circle::new(p, 3, col.filled())),
            )?
            .label(format!(
                "from {} ({})",
                r.name,
                format!("{:?}", r.solver).to_lowercase()
            ))
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, col.filled()));
    }
    if !refs_u.is_empty() {
        chart
            .draw_series(
                refs_u
                    .iter()
                    .map(|&p| Circle::new(p, 4, BLACK.stroke_width(1))),
            )?
            .label(format!("u reference ({})", c.st.label))
            .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.stroke_width(1)));
    }
    if show_v && !refs_v.is_empty() {
        chart
            .draw_series(
                refs_v
                    .iter()
                    .map(|&p| TriangleMarker::new(p, 5, MAGENTA.stroke_width(1))),
            )?
            .label("v reference")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 5, MAGENTA.stroke_width(1)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    root.present()?;
    Ok(())
}
