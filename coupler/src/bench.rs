//! `coupler bench`: measurements of the coupling machinery and of whole cases.
//!
//! - `coupler bench exchange [--iterations N] [--points P]`: two tiny NS regions (4×4 cells,
//!   one step per exchange) coupled for N iterations, so that the iteration time is almost all
//!   protocol: bc messages, commands, samples, statuses and wake-ups. Reports the time per
//!   iteration and per command round trip.
//! - `coupler bench cases CASE...`: runs each case and prints a table of wall time, iterations,
//!   exchange overhead and error against the reference (speed against accuracy).

use crate::error::{CouplerError, Result};
use crate::run::run_case;
use crate::run_options::RunOptions;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `coupler bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// Protocol round-trip cost.
    Exchange {
        /// Schwarz iterations to time.
        #[arg(long, default_value_t = 2000)]
        iterations: u64,
        /// Exchange points per boundary.
        #[arg(long, default_value_t = 65)]
        points: usize,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run cases and tabulate cost against error.
    Cases {
        /// Case files.
        cases: Vec<PathBuf>,
        /// Folder for the run folders.
        #[arg(long, default_value = "runs/bench")]
        out: PathBuf,
    },
}

fn exchange_case(iterations: u64, points: usize) -> String {
    format!(
        r#"version = 1
name = "bench-exchange"
description = "two 4x4 NS regions, one step per exchange: protocol cost"
velocity_scale = 1.0
[schedule]
mode = "sequential"
order = ["a", "b"]
[[phase]]
name = "timed"
tau = 0.01
max_iterations = {iterations}
until = "iterations"
[[region]]
name = "a"
solver = "ns"
dt = 0.01
x = [0.0, 1.0]
y = [0.0, 0.6]
nu = 0.1
left = {{ kind = "periodic" }}
right = {{ kind = "periodic" }}
bottom = {{ kind = "wall" }}
top = {{ kind = "coupled", source = "b", points = {points} }}
ns = {{ nx = 4, ny = 4 }}
[[region]]
name = "b"
solver = "ns"
dt = 0.01
x = [0.0, 1.0]
y = [0.4, 1.0]
nu = 0.1
left = {{ kind = "periodic" }}
right = {{ kind = "periodic" }}
bottom = {{ kind = "coupled", source = "a", points = {points} }}
top = {{ kind = "wall", velocity = [1.0, 0.0] }}
ns = {{ nx = 4, ny = 4 }}
"#
    )
}

/// Run a benchmark.
pub fn run(args: BenchArgs) -> Result<ExitCode> {
    match args.what {
        What::Exchange {
            iterations,
            points,
            json,
        } => {
            if iterations == 0 || points < 2 {
                return Err(CouplerError::Usage(
                    "--iterations must be ≥ 1 and --points ≥ 2".into(),
                ));
            }
            let dir = std::env::temp_dir().join(format!("td-bench-{}", std::process::id()));
            std::fs::create_dir_all(&dir).map_err(|e| CouplerError::Output {
                path: dir.clone(),
                reason: e.to_string(),
            })?;
            let path = dir.join("bench-exchange.toml");
            std::fs::write(&path, exchange_case(iterations, points)).map_err(|e| {
                CouplerError::Output {
                    path: path.clone(),
                    reason: e.to_string(),
                }
            })?;
            let case = proto::Case::load(&path)?;
            let opts = RunOptions {
                out: Some(dir.join("run")),
                progress: false,
                ..Default::default()
            };
            let o = run_case(&case, &opts)?;
            let r = &o.report;
            let per_it = r.coupled_s / r.iterations as f64;
            // per iteration: 2 regions × (bc message + command → samples + status)
            let round_trips = 2.0;
            let compute: f64 =
                r.regions.iter().map(|x| x.compute_s).sum::<f64>() / r.iterations as f64;
            let v = serde_json::json!({
                "iterations": r.iterations,
                "points_per_boundary": points,
                "iteration_s": per_it,
                "compute_per_iteration_s": compute,
                "round_trip_s": (per_it - compute) / round_trips,
                "exchange_fraction": r.exchange_s / r.coupled_s.max(1e-300),
            });
            let _ = std::fs::remove_dir_all(&dir);
            if json {
                println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
            } else {
                println!(
                    "exchange: {} iterations, {points} points per boundary: {:.1} µs per iteration, of which {:.1} µs compute; {:.1} µs per command round trip (bc + advance → samples + done)",
                    r.iterations,
                    per_it * 1e6,
                    compute * 1e6,
                    (per_it - compute) / round_trips * 1e6
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        What::Cases { cases, out } => {
            println!("| case | status | iterations | wall s | exchange % | cut | L∞/U | L2/U |");
            println!("|---|---|---|---|---|---|---|---|");
            for p in cases {
                let case = proto::Case::load(&p)?;
                let opts = RunOptions {
                    out: Some(out.join(&case.name)),
                    progress: false,
                    ..Default::default()
                };
                let o = run_case(&case, &opts)?;
                let r = &o.report;
                for c in &r.cuts {
                    let (li, l2) = c
                        .errors
                        .as_ref()
                        .map(|e| (format!("{:.2e}", e.linf_rel), format!("{:.2e}", e.l2_rel)))
                        .unwrap_or_default();
                    println!(
                        "| {} | {} | {} | {:.2} | {:.2} | {} | {li} | {l2} |",
                        r.case,
                        r.status,
                        r.iterations,
                        r.wall_s,
                        100.0 * r.exchange_s / r.coupled_s.max(1e-300),
                        c.name
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
