//! Viscosity of both DPD fluids by the periodic reverse-Poiseuille method.
//!
//! The paper states nu = 0.576 (k = 0.221, Table 1) and 0.54 (k = 0.25, Table 2). The
//! tolerance is 4 block-averaging standard errors of this (short) run; the run must also be
//! precise enough that the test means something (standard error < 3% of nu) and long enough
//! that the run itself trusts its error bar (no warnings). g = 0.3 as the CLI default
//! (docs/calibration.md: nu is the same at g = 0.2-0.6 within 0.4%).

use dpd_solver::{measure_viscosity, DpdFluid, ViscosityParams};
use particles::cli::testing::assert_viscosity;

#[test]
fn viscosity_of_table1_and_table2_fluids() {
    for (fluid, paper) in [(DpdFluid::table1(), 0.576), (DpdFluid::table2(), 0.54)] {
        let vp = ViscosityParams {
            box_len: [8.0, 12.0, 5.0],
            g: 0.3,
            // 25 time units, > 3 slowest-mode decay times (L_y/2 pi)^2/nu = 6.3-6.7
            equil_steps: 5000,
            // 8 blocks of 10 time units, > 1 decay time: independent (docs/calibration.md)
            steps: 16000,
            blocks: 8,
            seed: 21,
            threads: 2,
            ..ViscosityParams::default()
        };
        let r = measure_viscosity(fluid, &vp).unwrap();
        assert_viscosity(&r, paper, 0.03);
        assert!(r.warnings.is_empty(), "{}: {:?}", r.fluid, r.warnings);
        // the flow heats the fluid a little: viscous heating nu <gdot^2> per particle against
        // the DPD thermostat's relaxation rate 2 zeta (zeta = gamma n 4pi/3 int r^2 w_D ~ 5.6
        // here) gives dT ~ nu <gdot^2> / (3 zeta) ~ 0.58 * 0.36 / 17 ~ 1.2% at g = 0.2, ~2.7% at the
        // g = 0.3 used here (heating grows as g^2), plus the
        // within-bin spread of the mean flow (~0.25%). Equilibrium T is tested to 1% in
        // thermostat.rs; here the bound 3% is only ~1.1x the expected heating at g = 0.3 (it was
        // twice it at g = 0.2): a margin to revisit (docs/calibration.md).
        assert!(
            (r.temperature - 1.0).abs() < 0.03,
            "{}: kBT {}",
            r.fluid,
            r.temperature
        );
    }
}
