//! Pure LJ (thermostat off) at dt = 0.005 conserves energy: no secular drift, bounded
//! fluctuation. Table 1 fluid (eps = 0.3, sigma_MD = 0.6, n = 3, r_c = 1).
//!
//! The force is LJ truncated at r_c without a shift, as in the paper. The energy is booked
//! with the shifted potential U(r) - U(r_c) (same forces, same trajectory), which removes the
//! jumps of U(r_c) = -0.053 every time a pair crosses r_c. What remains is the integration
//! error of the force step F(r_c) = -0.31 at the cutoff: a crossing during a step is integrated
//! with the force on the wrong side for part of the step, an error of order
//! |F(r_c)| |v_r| dt / 2 ~ 4e-4 per crossing with random sign. About 10 pairs per particle
//! cross r_c per time unit, so this is a random walk with a per-particle sd growing as
//! 4e-4 sqrt(10 t) (after t = 20: 0.006 per particle, i.e. 0.6% of k_BT, but averaged over
//! N = 648 particles it is 2.3e-4 per particle). Verlet's own shadow-energy fluctuation is
//! O(dt^2) (measured below: ~1e-4 per particle). Bounds: the linear-fit drift below 2e-4
//! k_BT per particle per time unit (a secular drift of 4e-3 over the run, 10x the random-walk
//! and fluctuation scale), and the rms fluctuation about the fit below 1e-3 per particle.

use md_solver::{MdFluid, MdRegion, MdRegionSpec};
use particles::RegionFluid;

#[test]
fn pure_lj_energy_has_no_secular_drift() {
    let fluid = MdFluid::table1();
    let mut spec = MdRegionSpec::new(fluid.clone(), [6.0, 6.0, 6.0]);
    spec.seed = 5;
    spec.threads = 2;
    let mut r = MdRegion::new(spec).unwrap();
    r.sys.sampling = false;
    // equilibrate with the thermostat (melts the lattice), then switch it off
    r.step(1000);
    let nve = MdFluid {
        thermostat: false,
        ..fluid
    };
    r.sys.pf = nve.force();
    r.sys.invalidate_forces();
    r.step(200);
    let n = r.num_particles() as f64;
    let (mut ts, mut es) = (Vec::new(), Vec::new());
    let dt = r.sys.integ.dt;
    let steps = 4000;
    for k in 0..=steps / 10 {
        if k > 0 {
            r.step(10);
        }
        let e = (r.kinetic_energy() + r.potential_energy(true)) / n;
        ts.push(k as f64 * 10.0 * dt);
        es.push(e);
    }
    let m = ts.len() as f64;
    let tm = ts.iter().sum::<f64>() / m;
    let em = es.iter().sum::<f64>() / m;
    let sxy: f64 = ts.iter().zip(&es).map(|(t, e)| (t - tm) * (e - em)).sum();
    let sxx: f64 = ts.iter().map(|t| (t - tm) * (t - tm)).sum();
    let slope = sxy / sxx;
    let rms = (ts
        .iter()
        .zip(&es)
        .map(|(t, e)| (e - em - slope * (t - tm)).powi(2))
        .sum::<f64>()
        / m)
        .sqrt();
    let t_kin = 2.0 * r.kinetic_energy() / (3.0 * n);
    eprintln!(
        "NVE: E/N = {em:.6}, drift {slope:.3e} per particle per time unit, rms {rms:.3e}, \
         kBT {t_kin:.3}, E/N first {:.6} last {:.6}",
        es[0],
        es[es.len() - 1]
    );
    assert!(
        slope.abs() < 2e-4,
        "secular drift {slope} per particle per time unit"
    );
    assert!(rms < 1e-3, "energy fluctuation {rms} per particle");
    // without the thermostat the temperature is not held: make sure the run did not blow up
    assert!(t_kin > 0.5 && t_kin < 2.0);
}
