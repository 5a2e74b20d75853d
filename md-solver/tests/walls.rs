//! Density next to walls (y = 0 and y = H, reflection, adaptive shear, pressure force) for the
//! Table 1 MD fluid at rest.
//!
//! Statistics: bins 0.5 wide over a 6 x 6 face hold ~54 particles; over 6000 steps (30 time
//! units) with a density correlation time of ~0.1 (a particle crosses a bin in ~0.5/1 time
//! units, the bin content decorrelates faster than that through exchange), the relative
//! standard error of a bin density is ~ 1/sqrt(54 * 300) = 0.8%, so the +-3% tolerance is
//! ~4 standard errors. Without the pressure force the dip next to the wall is much larger than
//! that (the missing half-space of attraction and repulsion; measured and printed, asserted
//! only to be worse than with the force).

use md_solver::{MdFluid, MdRegion, MdRegionSpec};

fn wall_density(pressure: bool, seed: u64, steps: usize) -> (Vec<f64>, f64) {
    let h = 8.0;
    let mut spec =
        MdRegionSpec::new(MdFluid::table1(), [6.0, h, 6.0]).with_y_walls([0.0; 3], [0.0; 3]);
    spec.seed = seed;
    spec.threads = 2;
    for f in spec.faces.iter_mut() {
        f.pressure = pressure;
    }
    let mut r = MdRegion::new(spec).unwrap();
    r.sys.sampling = false;
    r.step(1000);
    let dy = 0.5;
    let nb = (h / dy) as usize;
    let mut c = vec![0.0; nb];
    for _ in 0..steps {
        r.step(1);
        for &y in &r.sys.p.y {
            c[((y / dy) as usize).min(nb - 1)] += 1.0;
        }
    }
    let n_mean = r.num_particles() as f64 / (6.0 * h * 6.0);
    let dens: Vec<f64> = c
        .iter()
        .map(|&k| k / (steps as f64 * 36.0 * dy) / n_mean)
        .collect();
    (dens, n_mean)
}

#[test]
fn density_is_flat_next_to_walls_with_the_pressure_force() {
    let (with, _) = wall_density(true, 3, 6000);
    let (without, _) = wall_density(false, 3, 2000);
    eprintln!("n(y)/n_mean with F_p:    {with:.3?}");
    eprintln!("n(y)/n_mean without F_p: {without:.3?}");
    let nb = with.len();
    let edge = [0, 1, nb - 2, nb - 1];
    let worst = |d: &[f64]| edge.iter().map(|&k| (d[k] - 1.0).abs()).fold(0.0, f64::max);
    let (w, wo) = (worst(&with), worst(&without));
    eprintln!("worst deviation in the two bins next to each wall: {w:.4} with, {wo:.4} without");
    for &k in &edge {
        assert!(
            (with[k] - 1.0).abs() < 0.03,
            "density {} x n_mean in bin {k} with the pressure force",
            with[k]
        );
    }
    assert!(wo > w, "the pressure force does not help: {wo} vs {w}");
}
