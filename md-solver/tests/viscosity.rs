//! Viscosity of both MD fluids by the periodic reverse-Poiseuille method (Backer et al. 2005).
//!
//! The paper states nu = 0.576 (Table 1 MD) and 2.44 (Table 2 MD). The tolerance is 4
//! block-averaging standard errors of this (short) run, and the run must be precise enough for
//! that to mean something (standard error < 4% of nu). Blocks are >= 1.5 slowest-mode decay
//! times (L_y / 2 pi)^2 / nu long, so they are close to independent. The long runs are in the
//! report (`md-solver viscosity`).

use md_solver::{measure_viscosity, MdFluid, ViscosityParams};
use particles::cli::testing::assert_viscosity;

#[test]
fn viscosity_of_table1_and_table2_fluids() {
    for (fluid, paper, vp) in [
        (
            MdFluid::table1(),
            0.576,
            // relax time (12 / 2 pi)^2 / 0.576 = 6.3; 6 blocks of 10 time units
            ViscosityParams {
                box_len: [8.0, 12.0, 5.0],
                g: 0.1,
                equil_steps: 2000,
                steps: 12000,
                blocks: 6,
                nu_guess: 0.58,
                seed: 21,
                threads: 2,
                ..ViscosityParams::default()
            },
        ),
        (
            MdFluid::table2(),
            2.44,
            // relax time (12 / 2 pi)^2 / 2.44 = 1.5; 6 blocks of 5 time units
            ViscosityParams {
                box_len: [12.0, 12.0, 6.0],
                g: 0.6,
                equil_steps: 1000,
                steps: 6000,
                blocks: 6,
                nu_guess: 2.4,
                seed: 21,
                threads: 2,
                ..ViscosityParams::default()
            },
        ),
    ] {
        let kbt = fluid.kbt;
        let r = measure_viscosity(fluid, &vp).unwrap();
        assert_viscosity(&r, paper, 0.04);
        // viscous heating: the k = 1 thermostat of the MD fluid is much weaker than the DPD
        // one (omega_D = (1 - r)^2), so the flow heats the fluid by a few percent (measured for
        // Table 1: 1.7% at g = 0.1, 7% at g = 0.2; heating grows as g^2 / nu). g is chosen so
        // that it stays below 5%.
        assert!(
            (r.temperature / kbt - 1.0).abs() < 0.05,
            "{}: kBT {}",
            r.fluid,
            r.temperature
        );
    }
}
