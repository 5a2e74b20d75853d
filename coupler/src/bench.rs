//! `coupler bench`: measurements of the coupling machinery (filled in below).

use crate::error::CouplerError;
use std::process::ExitCode;

/// Arguments of `coupler bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// What to measure: `exchange` (message round trip).
    pub what: String,
}

/// Run a benchmark.
pub fn run(args: BenchArgs) -> Result<ExitCode, CouplerError> {
    Err(CouplerError::Usage(format!(
        "unknown benchmark `{}`",
        args.what
    )))
}
