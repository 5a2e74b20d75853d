//! Where every process of a run caches what it computed once (pressure-force tables, the
//! throughput probes of `coupler check --predict`): `$TD_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/triple-decker`, else `$HOME/.cache/triple-decker`, else `target/td-cache`.

use std::path::PathBuf;

/// The cache directory (not created here).
pub fn dir() -> PathBuf {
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
