//! Tabulation of the boundary pressure force F_p(h), Eq. (7): an equilibrium periodic run with
//! fictitious planes normal to y, spaced by at least r_c; F_p(h) is the mean normal conservative
//! force on a particle at distance h from a plane from the particles beyond it.

use crate::force::PairForce;
use crate::pressure_force::PressureTable;
use crate::simbox::SimBox;
use crate::system::{System, SystemConfig, SystemError};

/// Parameters of the tabulation run.
#[derive(Clone, Debug)]
pub struct TabulationParams {
    pub box_len: [f64; 3],
    pub equil_steps: usize,
    pub steps: usize,
    /// Sample every `every` steps.
    pub every: usize,
    pub nbins: usize,
}

impl Default for TabulationParams {
    fn default() -> Self {
        Self {
            box_len: [8.0, 8.0, 8.0],
            equil_steps: 500,
            steps: 4000,
            every: 5,
            nbins: 20,
        }
    }
}

impl PressureTable {
    /// Measure the table in an equilibrium periodic run of `pf` at `cfg`'s density and
    /// temperature. Planes are normal to y, spaced by at least r_c.
    pub fn measure<F: PairForce>(
        key: &str,
        pf: F,
        cfg: SystemConfig,
        tp: &TabulationParams,
    ) -> Result<Self, SystemError> {
        let rc = pf.cutoff();
        let bx = SimBox::periodic(tp.box_len);
        let mut sys = System::new(pf, bx, Vec::new(), cfg)?;
        sys.sampling = false;
        sys.fill_density();
        sys.run(tp.equil_steps);
        let nb = tp.nbins.max(1);
        let dh = rc / nb as f64;
        let ly = bx.len[1];
        let nplanes = ((ly / rc).floor() as usize).max(1);
        let spacing = ly / nplanes as f64;
        let mut sum = vec![0.0; nb];
        let mut cnt = vec![0.0; nb];
        let mut s_mean = vec![0.0; nb];
        let mut s_mean2 = vec![0.0; nb];
        let mut s_n = vec![0.0; nb];
        let mut samples = 0u64;
        let (mut fbv, mut fav) = (Vec::new(), Vec::new());
        let mut done = 0;
        while done < tp.steps {
            let k = tp.every.min(tp.steps - done).max(1);
            sys.run(k);
            done += k;
            let mut ssum = vec![0.0; nb];
            let mut scnt = vec![0.0; nb];
            let p = &sys.p;
            // force on each particle from the particles beyond the plane below (fb) and
            // above (fa) it, pair by pair
            fbv.clear();
            fbv.resize(p.len(), 0.0);
            fav.clear();
            fav.resize(p.len(), 0.0);
            let planes = |y: f64| {
                let yi = y - bx.lo[1];
                let plane_b = (yi / spacing).floor() * spacing;
                (yi, plane_b, plane_b + spacing)
            };
            let mut add = |i: usize, dy: f64, fy: f64| {
                let (yi, plane_b, plane_a) = planes(p.y[i]);
                if yi - plane_b >= rc && plane_a - yi >= rc {
                    return;
                }
                let yj = yi - dy;
                if yj < plane_b {
                    fbv[i] += fy;
                } else if yj > plane_a {
                    fav[i] -= fy;
                }
            };
            sys.for_each_pair(rc, |i, j, dr, r2| {
                if r2 == 0.0 {
                    return;
                }
                let fy = sys.pf.conservative_f_over_r(r2) * dr[1];
                add(i, dr[1], fy);
                add(j, -dr[1], -fy);
            });
            for i in 0..p.len() {
                let (yi, plane_b, plane_a) = planes(p.y[i]);
                let hb = yi - plane_b;
                let ha = plane_a - yi;
                if hb >= rc && ha >= rc {
                    continue;
                }
                let (fb, fa) = (fbv[i], fav[i]);
                if hb < rc {
                    let b = ((hb / dh) as usize).min(nb - 1);
                    ssum[b] += fb;
                    scnt[b] += 1.0;
                }
                if ha < rc {
                    let b = ((ha / dh) as usize).min(nb - 1);
                    ssum[b] += fa;
                    scnt[b] += 1.0;
                }
            }
            for b in 0..nb {
                sum[b] += ssum[b];
                cnt[b] += scnt[b];
                if scnt[b] > 0.0 {
                    let m = ssum[b] / scnt[b];
                    s_mean[b] += m;
                    s_mean2[b] += m * m;
                    s_n[b] += 1.0;
                }
            }
            samples += 1;
        }
        let f: Vec<f64> = (0..nb)
            .map(|b| if cnt[b] > 0.0 { sum[b] / cnt[b] } else { 0.0 })
            .collect();
        let err: Vec<f64> = (0..nb)
            .map(|b| {
                if s_n[b] > 1.0 {
                    let m = s_mean[b] / s_n[b];
                    ((s_mean2[b] / s_n[b] - m * m).max(0.0) / (s_n[b] - 1.0)).sqrt()
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        Ok(Self {
            key: key.to_string(),
            rc,
            dh,
            h: (0..nb).map(|b| (b as f64 + 0.5) * dh).collect(),
            f,
            err,
            samples,
        })
    }
}
