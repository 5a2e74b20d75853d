//! USHER insertion (Delgado-Buscalioni & Coveney, J. Chem. Phys. 119, 978, 2003): a new
//! particle is placed where its interaction energy with the fluid equals a target U_0, found by
//! a Newton-like walk on the energy landscape from a random start in the insertion layer:
//!
//! r_{n+1} = r_n + f^_n ds_n,  f^ = F/|F|,
//! ds_n = ds_ovlp = max(r_jump - sigma (4 eps / U_n)^{1/12}, ds_max)   if U_n > U_ovlp
//!        (escape from an overlap: jump out as if one neighbour caused all of U_n),
//! ds_n = clamp((U_n - U_0) / |F_n|, -ds_max, ds_max)                      otherwise
//!        (Newton step towards U = U_0: downhill when U > U_0, uphill when below).
//!
//! A walk is accepted when |U - U_0| < tol and no neighbour is closer than r_min; otherwise it
//! restarts from a new random point after `max_iter` steps, up to `max_restarts` times, and
//! then fails (the insertion stays due; no particle is moved, no overlap is ever created).
//! Positions are kept inside the insertion layer and the bin widened by the layer thickness on
//! each side.
//!
//! U_0 defaults to the mean interaction energy of particles already in the insertion layer of
//! the same bin (an exponential moving average over insertions), so an inserted particle has the
//! energy of its neighbours-to-be; a fixed U_0 (e.g. an excess chemical potential) can be set.

use crate::lennard_jones::{LjForce, MdFluid};
use particles::rng::StreamRng;
use particles::{Face, InsertionPlacer, InsertionSite, PlacementStats, SimBox};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// Target energy of an inserted particle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum UsherTarget {
    /// Mean interaction energy of the particles in the layer (moving average).
    LayerMean,
    Fixed(f64),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UsherParams {
    pub target: UsherTarget,
    /// Acceptance tolerance |U - U_0| < tol.
    pub tol: f64,
    /// Maximum Newton step.
    pub ds_max: f64,
    /// Overlap regime threshold U_ovlp and jump radius r_jump.
    pub u_ovlp: f64,
    pub r_jump: f64,
    /// No neighbour closer than this in an accepted position.
    pub r_min: f64,
    pub max_iter: usize,
    /// Restart a walk whose |U - U_0| has not improved for this many iterations (stuck in a
    /// local minimum above U_0, or against the layer boundary).
    pub patience: usize,
    pub max_restarts: usize,
    /// When no walk reaches |U - U_0| < tol: the best position of all walks (no neighbour
    /// closer than r_min) is accepted if its |U - U_0| is below this; otherwise the
    /// insertion fails.
    pub fallback_tol: f64,
    /// Weight of the newest layer mean in the moving average of U_0.
    pub ema: f64,
    /// Layer particles sampled per insertion for the layer mean.
    pub layer_samples: usize,
    /// Insertion energies kept for diagnostics.
    pub keep: usize,
}

impl UsherParams {
    /// Defaults scaled by the fluid's sigma_MD and epsilon: tol = 0.1 eps (3% of k_BT for
    /// Table 1, 6% for Table 2), ds_max = 0.1 sigma, U_ovlp = 10 eps, r_jump = 0.9 sigma,
    /// r_min = 0.85 sigma (U(0.85 sigma) = 17.6 eps: such close pairs have Boltzmann weight
    /// < 0.5% in both fluids), walks of at most 50 iterations (restarted after 10 without
    /// progress), 40 restarts, a fallback within 1 eps (0.56 k_BT for Table 2). Measured: a successful walk takes a median ~12 (Table 1) to
    /// ~20 (Table 2) iterations; walks that have not converged by 50 rarely do.
    pub fn for_fluid(f: &MdFluid) -> Self {
        Self {
            target: UsherTarget::LayerMean,
            tol: 0.1 * f.epsilon,
            ds_max: 0.1 * f.sigma_lj,
            u_ovlp: 10.0 * f.epsilon,
            r_jump: 0.9 * f.sigma_lj,
            r_min: 0.85 * f.sigma_lj,
            max_iter: 50,
            patience: 10,
            max_restarts: 40,
            fallback_tol: f.epsilon,
            ema: 0.1,
            layer_samples: 32,
            keep: 4096,
        }
    }
}

/// One accepted insertion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UsherRecord {
    pub energy: f64,
    pub target: f64,
    /// Nearest neighbour distance at the accepted position.
    pub r_nearest: f64,
    /// Iterations of the accepted walk plus all failed ones before it.
    pub iterations: usize,
    pub restarts: usize,
    pub pos: [f64; 3],
}

/// Counters of a region's USHER insertions.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct UsherStats {
    pub attempts: u64,
    pub inserted: u64,
    /// Insertions that found no position (max_restarts exhausted, no fallback).
    pub failures: u64,
    /// Insertions placed at the best position of their walks within `fallback_tol`.
    #[serde(default)]
    pub fallbacks: u64,
    pub iterations: u64,
    pub restarts: u64,
    /// Current U_0 (moving average).
    pub target: f64,
    /// The most recent accepted insertions (up to `keep`).
    pub recent: Vec<UsherRecord>,
}

impl UsherStats {
    pub fn mean_iterations(&self) -> f64 {
        self.iterations as f64 / self.attempts.max(1) as f64
    }
}

/// USHER as an engine insertion placer.
pub struct Usher {
    pub lj: LjForce,
    pub params: UsherParams,
    stats: Arc<Mutex<UsherStats>>,
    /// Moving average of the layer mean per (face, bin).
    ema: Vec<(Face, usize, f64)>,
    near: Vec<[f64; 3]>,
    layer: Vec<usize>,
}

/// Energy, force and nearest distance of a test particle at `pos` among `near`.
pub fn probe(lj: &LjForce, bx: &SimBox, near: &[[f64; 3]], pos: [f64; 3]) -> (f64, [f64; 3], f64) {
    let rc2 = lj.rc * lj.rc;
    let mut u = 0.0;
    let mut f = [0.0; 3];
    let mut m2 = f64::INFINITY;
    for q in near {
        let d = [
            bx.min_image(0, pos[0] - q[0]),
            bx.min_image(1, pos[1] - q[1]),
            bx.min_image(2, pos[2] - q[2]),
        ];
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        m2 = m2.min(r2);
        if r2 < rc2 && r2 > 0.0 {
            u += lj.energy(r2);
            let fr = lj.lj_f_over_r(r2);
            for k in 0..3 {
                f[k] += fr * d[k];
            }
        }
    }
    (u, f, m2.sqrt())
}

impl Usher {
    pub fn new(lj: LjForce, params: UsherParams) -> Self {
        Self {
            lj,
            params,
            stats: Arc::new(Mutex::new(UsherStats::default())),
            ema: Vec::new(),
            near: Vec::new(),
            layer: Vec::new(),
        }
    }

    /// Shared handle on the counters.
    pub fn stats(&self) -> Arc<Mutex<UsherStats>> {
        self.stats.clone()
    }

    /// Clamp a position into the insertion layer of the bin (wrap periodic axes).
    fn confine(site: &InsertionSite<'_>, pos: &mut [f64; 3]) {
        let fb = site.face;
        let face = fb.face();
        let a = face.axis();
        let bx = site.bx;
        let hmin = 1e-3 * site.layer;
        let h = face.distance(bx, pos[a]).clamp(hmin, site.layer);
        pos[a] = if face.is_lo() {
            bx.lo[a] + h
        } else {
            bx.hi(a) - h
        };
        let ba = fb.spec.bin_axis;
        let (blo, bhi) = fb.bin_range(site.bin);
        for k in 0..3 {
            if k == a {
                continue;
            }
            if k == ba && !(bx.periodic[k] && fb.nbins() == 1) {
                // the bin widened by the layer thickness on each side (a walk confined to a
                // narrow bin fails often: 11% of attempts for bins of 1 × depth 4)
                let m = site.layer;
                pos[k] = pos[k].clamp(blo - m, bhi + m);
                pos[k] = if bx.periodic[k] {
                    bx.wrap(k, pos[k])
                } else {
                    pos[k].clamp(bx.lo[k], bx.hi(k))
                };
            } else if bx.periodic[k] {
                pos[k] = bx.wrap(k, pos[k]);
            } else {
                pos[k] = pos[k].clamp(bx.lo[k], bx.hi(k));
            }
        }
    }

    fn random_start(site: &InsertionSite<'_>, rng: &mut StreamRng) -> [f64; 3] {
        let fb = site.face;
        let a = fb.face().axis();
        let bx = site.bx;
        let (blo, bhi) = fb.bin_range(site.bin);
        let mut pos = [0.0; 3];
        for k in 0..3 {
            pos[k] = if k == a {
                let h = site.layer * rng.uniform();
                if fb.face().is_lo() {
                    bx.lo[a] + h
                } else {
                    bx.hi(a) - h
                }
            } else if k == fb.spec.bin_axis {
                blo + (bhi - blo) * rng.uniform()
            } else {
                bx.lo[k] + bx.len[k] * rng.uniform()
            };
        }
        Self::confine(site, &mut pos);
        pos
    }

    /// Collect the particles that can interact with a position in the layer of the bin, and
    /// those inside the layer and bin (for the layer mean).
    fn gather(&mut self, site: &InsertionSite<'_>) {
        self.near.clear();
        self.layer.clear();
        let fb = site.face;
        let face = fb.face();
        let a = face.axis();
        let ba = fb.spec.bin_axis;
        let bx = site.bx;
        let rc = self.lj.rc;
        let (blo, bhi) = fb.bin_range(site.bin);
        let (bc, bw) = (0.5 * (blo + bhi), 0.5 * (bhi - blo));
        let p = site.p;
        for j in 0..p.len() {
            if j == site.moving {
                continue;
            }
            let pos = p.pos(j);
            let h = face.distance(bx, pos[a]);
            if h >= site.layer + rc {
                continue;
            }
            let db = bx.min_image(ba, pos[ba] - bc).abs();
            if db >= bw + site.layer + rc {
                continue;
            }
            if h < site.layer && db < bw {
                self.layer.push(self.near.len());
            }
            self.near.push(pos);
        }
    }

    /// Mean interaction energy of up to `layer_samples` layer particles of the bin.
    fn layer_mean(&self, site: &InsertionSite<'_>, rng: &mut StreamRng) -> Option<f64> {
        if self.layer.is_empty() {
            return None;
        }
        let k = self.params.layer_samples.min(self.layer.len()).max(1);
        let mut s = 0.0;
        for _ in 0..k {
            let idx = self.layer[rng.below(self.layer.len())];
            let q = self.near[idx];
            // exclude the particle itself (r2 = 0 is skipped by probe)
            let (u, _, _) = probe(&self.lj, site.bx, &self.near, q);
            s += u;
        }
        Some(s / k as f64)
    }
}

impl InsertionPlacer for Usher {
    fn stats(&self) -> Option<PlacementStats> {
        let st = self.stats.lock().ok()?;
        Some(PlacementStats {
            attempts: st.attempts,
            failures: st.failures,
            iterations: st.iterations,
            restarts: st.restarts,
            fallbacks: st.fallbacks,
        })
    }

    /// The moving averages of the layer energy per face and bin (the next targets) and the
    /// counters.
    fn save_state(&self) -> Vec<u8> {
        let stats = self.stats.lock().map(|s| s.clone()).unwrap_or_default();
        bincode::serialize(&(&self.ema, stats)).unwrap_or_default()
    }
    fn restore_state(&mut self, state: &[u8]) -> Result<(), String> {
        let (ema, stats): (Vec<(Face, usize, f64)>, UsherStats) =
            bincode::deserialize(state).map_err(|e| format!("USHER state: {e}"))?;
        self.ema = ema;
        if let Ok(mut s) = self.stats.lock() {
            *s = stats;
        }
        Ok(())
    }
    fn place(&mut self, site: &InsertionSite<'_>, rng: &mut StreamRng) -> Option<[f64; 3]> {
        self.gather(site);
        let target = match self.params.target {
            UsherTarget::Fixed(u) => u,
            UsherTarget::LayerMean => {
                let key = (site.face.face(), site.bin);
                let at = self.ema.iter().position(|e| (e.0, e.1) == key);
                if let Some(m) = self.layer_mean(site, rng) {
                    let w = self.params.ema;
                    match at {
                        Some(k) => self.ema[k].2 = (1.0 - w) * self.ema[k].2 + w * m,
                        None => self.ema.push((key.0, key.1, m)),
                    }
                }
                let at = self.ema.iter().position(|e| (e.0, e.1) == key);
                at.map_or(0.0, |k| self.ema[k].2)
            }
        };
        let prm = &self.params;
        let sig = self.lj.sigma_lj;
        let eps = self.lj.epsilon.max(1e-300);
        let mut iters = 0usize;
        let mut found = None;
        let mut fallback: Option<UsherRecord> = None;
        let mut restarts = 0usize;
        'walks: for r in 0..=prm.max_restarts {
            restarts = r;
            let mut pos = Self::random_start(site, rng);
            let mut best = f64::INFINITY;
            let mut since = 0usize;
            for _ in 0..prm.max_iter {
                iters += 1;
                let (u, f, rn) = probe(&self.lj, site.bx, &self.near, pos);
                let miss = (u - target).abs();
                let here = UsherRecord {
                    energy: u,
                    target,
                    r_nearest: rn,
                    iterations: iters,
                    restarts: r,
                    pos,
                };
                if miss < prm.tol && rn >= prm.r_min {
                    found = Some(here);
                    break 'walks;
                }
                if rn >= prm.r_min
                    && miss < prm.fallback_tol
                    && fallback.is_none_or(|b| miss < (b.energy - target).abs())
                {
                    fallback = Some(here);
                }
                if miss < 0.99 * best {
                    best = miss;
                    since = 0;
                } else {
                    since += 1;
                    if since > prm.patience {
                        continue 'walks;
                    }
                }
                let fm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
                let dir = if fm > 1e-12 {
                    [f[0] / fm, f[1] / fm, f[2] / fm]
                } else {
                    // flat landscape: a random direction
                    let g = [rng.gaussian(), rng.gaussian(), rng.gaussian()];
                    let gm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-12);
                    [g[0] / gm, g[1] / gm, g[2] / gm]
                };
                let ds = if u > prm.u_ovlp {
                    (prm.r_jump - sig * (4.0 * eps / u).powf(1.0 / 12.0)).max(prm.ds_max)
                } else if fm > 1e-12 {
                    ((u - target) / fm).clamp(-prm.ds_max, prm.ds_max)
                } else {
                    prm.ds_max
                };
                for k in 0..3 {
                    pos[k] += ds * dir[k];
                }
                Self::confine(site, &mut pos);
            }
        }
        let mut st = self.stats.lock().expect("usher stats");
        if found.is_none() {
            if let Some(mut rec) = fallback {
                rec.iterations = iters;
                rec.restarts = restarts;
                st.fallbacks += 1;
                found = Some(rec);
            }
        }
        st.attempts += 1;
        st.iterations += iters as u64;
        st.restarts += restarts as u64;
        st.target = target;
        match found {
            Some(rec) => {
                st.inserted += 1;
                if st.recent.len() >= self.params.keep {
                    st.recent.remove(0);
                }
                st.recent.push(rec);
                Some(rec.pos)
            }
            None => {
                st.failures += 1;
                None
            }
        }
    }
}
