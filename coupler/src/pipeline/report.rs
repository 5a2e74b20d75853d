//! Report stage: typed records of the run folder, serialised with serde.

use crate::error::Result;
use crate::launch::Fleet;
use crate::output::{self, RunReport};
use proto::case::Case;
use std::collections::BTreeMap;
use std::path::Path;

/// `processes.json`: the process ids of a run, for an operator who must find them.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Processes {
    /// The coupler's.
    pub coupler: u32,
    /// Every region's (0: not running).
    pub regions: BTreeMap<String, u32>,
    /// Run id (channel scope).
    pub run_id: String,
}

/// Write `processes.json` (best effort: the run does not depend on it).
pub fn write_processes(out: &Path, run_id: &str, fleet: &Fleet) {
    let p = Processes {
        coupler: std::process::id(),
        regions: fleet
            .pids()
            .into_iter()
            .map(|(n, p)| (n, p.unwrap_or(0)))
            .collect(),
        run_id: run_id.to_string(),
    };
    let _ = std::fs::write(
        out.join("processes.json"),
        serde_json::to_string_pretty(&p).unwrap_or_default(),
    );
}

/// Write the summary, the cut CSVs and plots, and the residual history.
pub fn write_all(case: &Case, out: &Path, report: &RunReport) -> Result<()> {
    output::write_summary(out, report)?;
    for c in &report.cuts {
        output::write_cut_csv(out, c)?;
        let png = out.join(format!("{}.png", c.name));
        if let Err(e) = crate::plot::cut_plot(&png, case, c) {
            eprintln!("warning: could not draw {}: {e}", png.display());
        }
        for (suffix, draw) in [
            (
                "density",
                crate::plot::cut_density_plot as crate::plot::CutPlot,
            ),
            ("divergence", crate::plot::cut_divergence_plot),
        ] {
            let png = out.join(format!("{}-{suffix}.png", c.name));
            if let Err(e) = draw(&png, case, c) {
                eprintln!("warning: could not draw {}: {e}", png.display());
            }
        }
    }
    for m in &report.maps {
        output::write_map_csv(out, m)?;
        let png = out.join(format!("{}.png", m.name));
        if let Err(e) = crate::plot::map_plot(&png, case, m) {
            eprintln!("warning: could not draw {}: {e}", png.display());
        }
    }
    output::write_residuals(case, out, report)
}
