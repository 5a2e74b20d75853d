//! Viscosity of both MD fluids by the periodic reverse-Poiseuille method (Backer et al. 2005).
//!
//! The paper states nu = 0.576 (Table 1 MD) and 2.44 (Table 2 MD). The tolerance is 4
//! block-averaging standard errors of this (short) run, and the run must be precise enough for
//! that to mean something (standard error < 4% of nu). Blocks are longer than the slowest-mode
//! decay time (L_y / 2 pi)^2 / nu, so they are independent (docs/calibration.md). The long
//! runs are in docs/calibration.md (`md-solver viscosity`).

use md_solver::{measure_viscosity, MdFluid, ViscosityParams};
use particles::cli::testing::assert_viscosity;

#[test]
fn viscosity_of_table1_and_table2_fluids() {
    for (fluid, paper, vp) in [
        (
            MdFluid::table1(),
            0.576,
            // relax time (12 / 2 pi)^2 / 0.576 = 6.3; 8 blocks of 10 time units after 20; g =
            // 0.15 and the fit leaving out half a cutoff at the planes (not the default one) for
            // precision in a short run
            ViscosityParams {
                box_len: [8.0, 12.0, 5.0],
                g: 0.15,
                equil_steps: 4000,
                steps: 16000,
                blocks: 8,
                skip: 0.5,
                nu_guess: 0.58,
                seed: 21,
                threads: 2,
                ..MdFluid::table1().viscosity_defaults()
            },
        ),
        (
            MdFluid::table2(),
            2.44,
            // L_y = 24 to leave room between the cut-out layers (one cutoff, 2.94, either side
            // of the planes); relax time (24 / 2 pi)^2 / 2.44 = 6.0; 6 blocks of 10 time units
            // after 20
            ViscosityParams {
                box_len: [10.0, 24.0, 6.0],
                g: 0.5,
                equil_steps: 4000,
                steps: 12000,
                blocks: 6,
                nu_guess: 2.4,
                seed: 21,
                threads: 2,
                ..MdFluid::table2().viscosity_defaults()
            },
        ),
    ] {
        let kbt = fluid.kbt;
        let r = measure_viscosity(fluid, &vp).unwrap();
        assert_viscosity(&r, paper, 0.04);
        // viscous heating: the k = 1 thermostat of the MD fluid is much weaker than the DPD
        // one (omega_D = (1 - r)^2), so the flow heats the fluid by a few percent (measured for
        // Table 1: 1.7% at g = 0.1, 7% at g = 0.2; heating grows as g^2 / nu; Table 2 at g
        // = 0.5 in L_y = 24: 3.4%). g is chosen so that it stays below 5%.
        assert!(
            (r.temperature / kbt - 1.0).abs() < 0.05,
            "{}: kBT {}",
            r.fluid,
            r.temperature
        );
    }
}
