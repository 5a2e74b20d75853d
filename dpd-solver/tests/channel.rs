//! Wall-bounded DPD channels (walls at y = 0 and y = H with reflection, adaptive shear force
//! and the tabulated pressure force): Couette and body-force Poiseuille.

use dpd_solver::{DpdFluid, DpdRegion, DpdRegionSpec};
use particles::{BodyForce, Face};

struct Profile {
    y: Vec<f64>,
    u: Vec<f64>,
    u_err: Vec<f64>,
    density: Vec<f64>,
    dens_err: Vec<f64>,
}

/// Average u(y) and n(y) over bins of width `dy` for `steps` steps, in `blocks` blocks
/// (standard errors from the spread of block means).
fn profile(r: &mut DpdRegion, dy: f64, steps: usize, blocks: usize) -> Profile {
    let bx = r.sys.bx;
    let ly = bx.len[1];
    let nb = (ly / dy).round() as usize;
    let area = bx.len[0] * bx.len[2];
    let mut bu = vec![vec![0.0; nb]; blocks];
    let mut bn = vec![vec![0.0; nb]; blocks];
    for b in 0..blocks {
        let mut su = vec![0.0; nb];
        let mut c = vec![0.0; nb];
        for _ in 0..steps / blocks {
            r.step(1);
            let p = &r.sys.p;
            for i in 0..p.len() {
                let k = ((p.y[i] / dy) as usize).min(nb - 1);
                su[k] += p.vx[i];
                c[k] += 1.0;
            }
        }
        for k in 0..nb {
            bu[b][k] = su[k] / c[k];
            bn[b][k] = c[k] / ((steps / blocks) as f64 * area * dy);
        }
    }
    let stat = |v: &Vec<Vec<f64>>, k: usize| {
        let m = v.iter().map(|x| x[k]).sum::<f64>() / blocks as f64;
        let s2 = v.iter().map(|x| (x[k] - m).powi(2)).sum::<f64>() / (blocks as f64 - 1.0);
        (m, (s2 / blocks as f64).sqrt())
    };
    let mut out = Profile {
        y: vec![],
        u: vec![],
        u_err: vec![],
        density: vec![],
        dens_err: vec![],
    };
    for k in 0..nb {
        let (u, ue) = stat(&bu, k);
        let (n, ne) = stat(&bn, k);
        out.y.push((k as f64 + 0.5) * dy);
        out.u.push(u);
        out.u_err.push(ue);
        out.density.push(n);
        out.dens_err.push(ne);
    }
    out
}

fn channel(fluid: DpdFluid, ly: f64, v1: f64, seed: u64) -> DpdRegion {
    let mut spec = DpdRegionSpec::new(fluid, [6.0, ly, 6.0]).with_y_walls([0.0; 3], [v1, 0.0, 0.0]);
    spec.seed = seed;
    spec.threads = 2;
    DpdRegion::new(spec).expect("region")
}

#[test]
fn couette_channel() {
    let h = 10.0;
    let vw = 5.0;
    let mut r = channel(DpdFluid::table1(), h, vw, 3);
    // start from the exact profile so only the adaptive forces have to settle
    for i in 0..r.sys.p.len() {
        r.sys.p.vx[i] += vw * r.sys.p.y[i] / h;
    }
    r.sys.invalidate_forces();
    r.step(4000);
    let p = profile(&mut r, 0.5, 6000, 6);
    for k in 0..p.y.len() {
        let exact = vw * p.y[k] / h;
        eprintln!(
            "y {:5.2} u {:7.4} +- {:.4} exact {:7.4} n {:6.3} +- {:.3}",
            p.y[k], p.u[k], p.u_err[k], exact, p.density[k], p.dens_err[k]
        );
    }
    let lo = r.shear(Face::YLo).unwrap();
    let hi = r.shear(Face::YHi).unwrap();
    eprintln!("C lo {:?} dv {:?} | C hi {:?} dv {:?}", lo.c, lo.last_dv, hi.c, hi.last_dv);
}

#[test]
fn poiseuille_channel() {
    let h = 10.0;
    let g = 0.06;
    let nu = 0.574;
    let mut r = channel(DpdFluid::table1(), h, 0.0, 4);
    for i in 0..r.sys.p.len() {
        let y = r.sys.p.y[i];
        r.sys.p.vx[i] += g * y * (h - y) / (2.0 * nu);
    }
    r.set_body_force(BodyForce::Uniform([g, 0.0, 0.0]));
    r.step(4000);
    let p = profile(&mut r, 0.5, 6000, 6);
    for k in 0..p.y.len() {
        let y = p.y[k];
        let exact = g * y * (h - y) / (2.0 * nu);
        eprintln!(
            "y {:5.2} u {:7.4} +- {:.4} exact {:7.4} n {:6.3} +- {:.3}",
            y, p.u[k], p.u_err[k], exact, p.density[k], p.dens_err[k]
        );
    }
    let lo = r.shear(Face::YLo).unwrap();
    eprintln!("C lo {:?} dv {:?}", lo.c, lo.last_dv);
}
