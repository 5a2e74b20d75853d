//! PNG plots of each cut against its reference.

use crate::output::CutResult;
use plotters::prelude::*;
use proto::case::Case;
use std::path::Path;
use std::sync::Once;

/// Registers the bundled DejaVu Sans as plotters' `sans-serif` (pure-Rust text rendering).
fn register_font() -> Result<(), Box<dyn std::error::Error>> {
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

/// Draw u (and v where it is compared or non-zero) along the cut, with the reference.
pub fn cut_plot(path: &Path, case: &Case, c: &CutResult) -> Result<(), Box<dyn std::error::Error>> {
    register_font()?;
    let root = BitMapBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let refs_u: Vec<(f64, f64)> =
        c.st.s
            .iter()
            .zip(&c.st.reference)
            .filter_map(|(s, r)| r[0].map(|u| (*s, u)))
            .collect();
    let refs_v: Vec<(f64, f64)> =
        c.st.s
            .iter()
            .zip(&c.st.reference)
            .filter_map(|(s, r)| r[1].map(|v| (*s, v)))
            .collect();
    let show_v = !refs_v.is_empty() && refs_v.iter().any(|p| p.1 != 0.0)
        || c.v.iter().any(|v| v.abs() > 1e-3 * case.velocity_scale);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |x: f64| {
        if x.is_finite() {
            lo = lo.min(x);
            hi = hi.max(x);
        }
    };
    c.u.iter().for_each(|&x| take(x));
    refs_u.iter().for_each(|p| take(p.1));
    if show_v {
        c.v.iter().for_each(|&x| take(x));
        refs_v.iter().for_each(|p| take(p.1));
    }
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        hi = lo + 1.0;
    }
    let pad = 0.05 * (hi - lo);
    let smax = c.st.s.last().cloned().unwrap_or(1.0).max(1e-12);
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
            "s along {} ({:?} → {:?})",
            c.name,
            c.st.points.first().cloned().unwrap_or_default(),
            c.st.points.last().cloned().unwrap_or_default()
        ))
        .y_desc("velocity")
        .draw()?;
    let pts_u: Vec<(f64, f64)> = c.st.s.iter().cloned().zip(c.u.iter().cloned()).collect();
    chart
        .draw_series(LineSeries::new(pts_u.clone(), BLUE.stroke_width(2)))?
        .label("u (coupled)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if show_v {
        let pts_v: Vec<(f64, f64)> = c.st.s.iter().cloned().zip(c.v.iter().cloned()).collect();
        chart
            .draw_series(LineSeries::new(pts_v, RED.stroke_width(2)))?
            .label("v (coupled)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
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
