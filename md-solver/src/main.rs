//! `md-solver`: the MD region of a coupled run (`--case CASE --region NAME --run-id ID`,
//! started by the coupler), and standalone MD calibration and benchmark runs. Everything but
//! the MD-only flags is shared with `dpd-solver` in [`particles::cli`].

use clap::Args;
use md_solver::MdFluid;
use particles::cli::SolverCli;
use particles::viscosity::ViscosityParams;
use std::process::ExitCode;

/// The MD-only fluid overrides.
#[derive(Args, Debug)]
struct MdFlags {
    /// Override the LJ energy epsilon.
    #[arg(long)]
    epsilon: Option<f64>,
    /// Override the LJ length sigma_MD.
    #[arg(long)]
    sigma_lj: Option<f64>,
    /// Override the cutoff r_c.
    #[arg(long)]
    rc: Option<f64>,
    /// Switch the DPD thermostat off (pure LJ, NVE).
    #[arg(long)]
    no_thermostat: bool,
}

/// The MD-only flags of `viscosity`.
#[derive(Args, Debug)]
struct MdViscosityFlags {
    /// Viscosity guess for the initial profile (default: 0.58 for table1, 2.4 for table2).
    #[arg(long)]
    nu_guess: Option<f64>,
}

/// The `md-solver` binary.
struct MdSolver;

impl SolverCli for MdSolver {
    type Fluid = MdFluid;
    type FluidFlags = MdFlags;
    type ViscosityFlags = MdViscosityFlags;
    const NAME: &'static str = "md-solver";
    const ABOUT: &'static str = "MD region of the triple-decker MD-DPD-NS simulator";
    const FLUID_HELP: &'static str =
        "Fluid preset: table1 (eps=0.3, sigma_MD=0.6, n=3) or table2 (eps=1, sigma_MD=1, n=0.6)";
    const DT_HELP: &'static str = "Time step (paper: 0.005 for Table 1, 0.00375 for Table 2)";

    fn apply_flags(fluid: &mut MdFluid, flags: &MdFlags) -> bool {
        fluid.epsilon = flags.epsilon.unwrap_or(fluid.epsilon);
        fluid.sigma_lj = flags.sigma_lj.unwrap_or(fluid.sigma_lj);
        fluid.rc = flags.rc.unwrap_or(fluid.rc);
        fluid.thermostat = !flags.no_thermostat;
        let given = [flags.epsilon, flags.sigma_lj, flags.rc];
        given.iter().any(Option::is_some) || flags.no_thermostat
    }

    fn nu_guess(fluid: &MdFluid, flags: &MdViscosityFlags) -> Option<f64> {
        let preset = if fluid.name.starts_with("table2") {
            2.4
        } else {
            0.58
        };
        Some(flags.nu_guess.unwrap_or(preset))
    }

    fn viscosity_defaults(fluid: &MdFluid) -> ViscosityParams {
        fluid.viscosity_defaults()
    }
}

fn main() -> ExitCode {
    particles::cli::main::<MdSolver>()
}
