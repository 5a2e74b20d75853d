//! Boundary pressure force, Eq. (7): a particle at distance h < r_c from a face gets a normal
//! force F_p(h) standing in for the particles missing beyond the face. F_p(h) is tabulated
//! from an equilibrium periodic run with fictitious planes: the mean normal conservative force
//! that a particle at distance h from a plane receives from the particles beyond it. Tables are
//! cached as JSON files keyed by a hash of the fluid parameters.

use crate::force::PairForce;
use crate::simbox::SimBox;
use crate::system::{System, SystemConfig, SystemError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Tabulated F_p(h) at bin centres h_k = (k + 1/2) dh, k < r_c/dh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PressureTable {
    /// Canonical text of the parameters the table was made for.
    pub key: String,
    pub rc: f64,
    pub dh: f64,
    pub h: Vec<f64>,
    /// Mean inward normal force (positive pushes away from the face).
    pub f: Vec<f64>,
    /// Standard error of each entry (samples treated as independent).
    pub err: Vec<f64>,
    /// Number of configurations sampled.
    pub samples: u64,
}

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

/// 64-bit FNV-1a hash (stable across platforms and Rust versions).
pub fn fnv1a(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl PressureTable {
    /// F_p(h): linear interpolation between bin centres, linear extrapolation below the first
    /// centre, going to zero at r_c; 0 for h >= r_c.
    pub fn eval(&self, h: f64) -> f64 {
        if h >= self.rc || self.f.is_empty() {
            return 0.0;
        }
        let n = self.f.len();
        let t = h / self.dh - 0.5;
        if t >= (n - 1) as f64 {
            // between the last centre and r_c
            let s = (h - self.h[n - 1]) / (self.rc - self.h[n - 1]);
            return self.f[n - 1] * (1.0 - s);
        }
        let k = if t < 0.0 { 0 } else { t as usize };
        let w = t - k as f64;
        self.f[k] * (1.0 - w) + self.f[k + 1] * w
    }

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

    /// Default cache directory: `$TD_CACHE_DIR`, else `$XDG_CACHE_HOME/triple-decker`, else
    /// `$HOME/.cache/triple-decker`, else `target/td-cache`.
    pub fn default_cache_dir() -> PathBuf {
        if let Some(d) = std::env::var_os("TD_CACHE_DIR") {
            return PathBuf::from(d);
        }
        if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
            return PathBuf::from(d).join("triple-decker");
        }
        if let Some(d) = std::env::var_os("HOME") {
            return PathBuf::from(d).join(".cache").join("triple-decker");
        }
        PathBuf::from("target").join("td-cache")
    }

    /// Cache file for a key.
    pub fn cache_path(dir: &Path, key: &str) -> PathBuf {
        dir.join(format!("pressure-force-{:016x}.json", fnv1a(key)))
    }

    /// Load the table for `key` from `dir`, or make it with `make` and store it.
    /// Returns the table and whether it came from the cache.
    pub fn load_or_make(
        dir: &Path,
        key: &str,
        make: impl FnOnce() -> Result<Self, SystemError>,
    ) -> Result<(Self, bool), SystemError> {
        let path = Self::cache_path(dir, key);
        if let Ok(text) = std::fs::read_to_string(&path) {
            if let Ok(t) = serde_json::from_str::<PressureTable>(&text) {
                if t.key == key {
                    return Ok((t, true));
                }
            }
        }
        let made = make()?;
        // Use the table exactly as it will be read back from the cache (JSON text), so a
        // fresh and a cached run are bit-identical.
        let text =
            serde_json::to_string_pretty(&made).map_err(|e| SystemError::Invalid(e.to_string()))?;
        let t: PressureTable =
            serde_json::from_str(&text).map_err(|e| SystemError::Invalid(e.to_string()))?;
        if std::fs::create_dir_all(dir).is_ok() {
            let tmp = path.with_extension(format!("tmp{}", std::process::id()));
            if std::fs::write(&tmp, &text).is_ok() {
                let _ = std::fs::rename(&tmp, &path);
            }
        }
        Ok((t, false))
    }
}
