//! Boundary pressure force, Eq. (7): a particle at distance h < r_c from a face gets a normal
//! force F_p(h) standing in for the particles missing beyond the face. F_p(h) is tabulated
//! from an equilibrium periodic run with fictitious planes: the mean normal conservative force
//! that a particle at distance h from a plane receives from the particles beyond it
//! ([`crate::pressure_tabulation`]). Tables are cached as JSON files keyed by a hash of the fluid parameters.

use crate::error::SystemError;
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

    /// Default cache directory ([`proto::cache::dir`]).
    pub fn default_cache_dir() -> PathBuf {
        proto::cache::dir()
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
