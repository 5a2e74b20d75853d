//! `ns-solver`: the Navier–Stokes region of a coupled run.
//!
//! ```text
//! ns-solver --case CASE.toml --region NAME --run-id ID [--out DIR] [--set KEY=VALUE]...
//! ns-solver validate --case CASE.toml --region NAME [--set KEY=VALUE]...
//! ```
//! (started by the coupler; `validate` is asked before the run, docs/protocol.md). For standalone cavity runs see
//! `cargo run --release -p ns-solver --example cavity -- --help`.

use clap::Parser;
use ns_solver::coupled::NsRegion;
use proto::SolverArgs;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ns-solver",
    version,
    about = "2D incompressible Navier–Stokes region of triple-decker (started by the coupler)"
)]
struct Cli {
    #[command(flatten)]
    args: SolverArgs,
}

fn main() -> ExitCode {
    if proto::solver::is_validate_command() {
        // its grid, ν and models: docs/protocol.md §1
        return proto::solver::validate_main("ns-solver", |case, i| {
            use ns_solver::case_keys::{models, ns_keys, region_info};
            ns_keys(case, i).map(|k| proto::solver::RegionInfo {
                models: Some(models(&case.regions[i])),
                ..region_info(&k)
            })
        });
    }
    let cli = Cli::parse();
    proto::serve(&cli.args, NsRegion::new)
}
