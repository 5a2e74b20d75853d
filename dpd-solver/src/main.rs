//! `dpd-solver`: the DPD region of a coupled run (`--case CASE --region NAME --run-id ID`,
//! started by the coupler), and standalone DPD calibration and benchmark runs. Everything but
//! the DPD-only flags is shared with `md-solver` in [`particles::cli`].

use clap::Args;
use dpd_solver::DpdFluid;
use particles::cli::{NoFlags, SolverCli};
use std::process::ExitCode;

/// The DPD-only fluid overrides.
#[derive(Args, Debug)]
struct DpdFlags {
    /// Override the conservative coefficient a.
    #[arg(long)]
    a: Option<f64>,
    /// Override the weight exponent k.
    #[arg(long)]
    k: Option<f64>,
}

/// The `dpd-solver` binary.
struct DpdSolver;

impl SolverCli for DpdSolver {
    type Fluid = DpdFluid;
    type FluidFlags = DpdFlags;
    type ViscosityFlags = NoFlags;
    const NAME: &'static str = "dpd-solver";
    const ABOUT: &'static str = "DPD region of the triple-decker MD-DPD-NS simulator";
    const FLUID_HELP: &'static str = "Fluid preset: table1 (k=0.221) or table2 (k=0.25)";
    const DT_HELP: &'static str =
        "Time step (paper: 0.005 for Tables 1-2, 0.00375 / 0.01 in some cases)";

    fn apply_flags(fluid: &mut DpdFluid, flags: &DpdFlags) -> bool {
        fluid.a = flags.a.unwrap_or(fluid.a);
        fluid.k = flags.k.unwrap_or(fluid.k);
        flags.a.is_some() || flags.k.is_some()
    }
}

fn main() -> ExitCode {
    particles::cli::main::<DpdSolver>()
}
