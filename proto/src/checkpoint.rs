//! Checkpoint files of a coupled run (`coupler run --checkpoint-every`, `coupler resume`).
//!
//! A checkpoint of exchange `N` lives in `RUN/checkpoint/`: one state file per region
//! (`<region>-N.state`, written by the solver on [`crate::payload::CommandKind::Checkpoint`]),
//! the coupler's own state, and the coupler's manifest, written last, which names `N`. Every
//! file is written to a temporary name, flushed to disk (fsync), renamed into place and the
//! folder synced, and ends in a trailer (magic, length, hash of the content): a file cut short
//! or damaged is refused, and a checkpoint whose manifest was not renamed is never read.

use crate::error::{ProtoError, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Version of the checkpoint format (region header, coupler state, manifest). A resume refuses
/// files of another version. 2: a particle region's neighbour list keeps the particles an
/// insertion moved since its build.
pub const FORMAT_VERSION: u32 = 2;

/// Sub-folder of the run folder that holds the checkpoint files.
pub const DIR: &str = "checkpoint";

/// Last bytes of every checkpoint file: this magic, the content length and its hash.
const MAGIC: &[u8; 8] = b"tdckpt\x00\x01";
const TRAILER: usize = 24;

/// The checkpoint folder of a run folder.
pub fn dir(out: &Path) -> PathBuf {
    out.join(DIR)
}

/// State file of `region` at the checkpoint of exchange `iteration`.
pub fn region_file(out: &Path, region: &str, iteration: u64) -> PathBuf {
    dir(out).join(format!("{region}-{iteration}.state"))
}

/// A 64-bit hash of `bytes` (SplitMix64 finaliser over 8-byte words; not cryptographic: it
/// detects damaged or mixed-up files).
pub fn content_hash(bytes: &[u8]) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    let mut h = 0x9e37_79b9_7f4a_7c15u64 ^ bytes.len() as u64;
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        let mut a = [0u8; 8];
        a.copy_from_slice(w);
        h = mix(h ^ u64::from_le_bytes(a)).wrapping_add(0x9e37_79b9_7f4a_7c15);
    }
    let mut a = [0u8; 8];
    let rest = words.remainder();
    a[..rest.len()].copy_from_slice(rest);
    mix(h ^ u64::from_le_bytes(a) ^ ((rest.len() as u64) << 56))
}

fn io_err(path: &Path, what: &str, e: impl std::fmt::Display) -> ProtoError {
    ProtoError::Checkpoint {
        path: path.to_path_buf(),
        reason: format!("{what}: {e}"),
    }
}

/// Write `content` (and its trailer) to `path` atomically: a temporary file in the same folder,
/// fsync, rename over `path`, fsync of the folder. Creates the folder if needed.
pub fn write_atomic(path: &Path, content: &[u8]) -> Result<()> {
    write_file(path, content, true)
}

/// As [`write_atomic`], without the trailer (text files: the manifest, the case copy).
pub fn write_plain_atomic(path: &Path, content: &[u8]) -> Result<()> {
    write_file(path, content, false)
}

fn write_file(path: &Path, content: &[u8], trailer: bool) -> Result<()> {
    let folder = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(folder).map_err(|e| io_err(folder, "cannot create the folder", e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = folder.join(format!(".{name}.tmp{}", std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(content)?;
        if trailer {
            f.write_all(MAGIC)?;
            f.write_all(&(content.len() as u64).to_le_bytes())?;
            f.write_all(&content_hash(content).to_le_bytes())?;
        }
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        std::fs::File::open(folder)?.sync_all()
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path, "cannot write", e)
    })
}

/// Read a file written by [`write_atomic`] and return its content, after checking that it is
/// complete and undamaged.
pub fn read_verified(path: &Path) -> Result<Vec<u8>> {
    let mut bytes = std::fs::read(path).map_err(|e| io_err(path, "cannot read", e))?;
    let bad = |why: &str| {
        ProtoError::Checkpoint {
        path: path.to_path_buf(),
        reason: format!("{why}: the file is not a complete checkpoint file (torn or damaged); resume from an intact checkpoint or start the run again"),
    }
    };
    if bytes.len() < TRAILER {
        return Err(bad("too short"));
    }
    let n = bytes.len() - TRAILER;
    let word = |k: usize| {
        let mut a = [0u8; 8];
        a.copy_from_slice(&bytes[n + 8 + 8 * k..n + 16 + 8 * k]);
        u64::from_le_bytes(a)
    };
    if &bytes[n..n + 8] != MAGIC {
        return Err(bad("no checkpoint trailer"));
    }
    if word(0) != n as u64 {
        return Err(bad("length in the trailer differs from the file's"));
    }
    if word(1) != content_hash(&bytes[..n]) {
        return Err(bad("content hash mismatch"));
    }
    bytes.truncate(n);
    Ok(bytes)
}

/// What the serve loop records in a region's state file before the solver's own state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionHeader {
    /// [`FORMAT_VERSION`].
    pub format: u32,
    /// Region name.
    pub region: String,
    /// Exchange of the checkpoint.
    pub iteration: u64,
    /// Steps the solver had taken.
    pub steps: u64,
    /// Its compute time so far, seconds.
    pub compute_s: f64,
    /// The solver's `describe()`.
    pub solver: String,
}

/// Write a region's state file: `header`, then `body` (the solver's own state).
pub fn save_region(out: &Path, header: &RegionHeader, body: &[u8]) -> Result<PathBuf> {
    let path = region_file(out, &header.region, header.iteration);
    let mut content =
        bincode::serialize(header).map_err(|e| io_err(&path, "cannot encode the header", e))?;
    content.extend_from_slice(body);
    write_atomic(&path, &content)?;
    Ok(path)
}

/// Read the state file of `region` at exchange `iteration`: its header (checked against the
/// region, the exchange and the format) and the solver's state bytes.
pub fn load_region(out: &Path, region: &str, iteration: u64) -> Result<(RegionHeader, Vec<u8>)> {
    let path = region_file(out, region, iteration);
    let bytes = read_verified(&path)?;
    let mut rest: &[u8] = &bytes;
    let h: RegionHeader = bincode::deserialize_from(&mut rest)
        .map_err(|e| io_err(&path, "cannot decode the header", e))?;
    if h.format != FORMAT_VERSION || h.region != region || h.iteration != iteration {
        return Err(ProtoError::Checkpoint {
            path,
            reason: format!(
                "written for region `{}` at exchange {} in format {}, expected region `{region}` at exchange {iteration} in format {FORMAT_VERSION}",
                h.region, h.iteration, h.format
            ),
        });
    }
    let body = rest.to_vec();
    Ok((h, body))
}

/// The serve loop's counters that a checkpoint carries.
pub(crate) struct Counters {
    pub steps: u64,
    pub compute: std::time::Duration,
}

/// Execute a `Checkpoint` or `Restore` command in the serve loop.
pub(crate) fn serve_command<S: crate::Solver>(
    solver: &mut S,
    ctx: &crate::SolverContext,
    kind: crate::payload::CommandKind,
    iteration: u64,
    c: &mut Counters,
) -> std::result::Result<(), String> {
    use crate::payload::CommandKind;
    let out = ctx.out_dir.as_deref().ok_or_else(|| {
        "asked to checkpoint or restore, but started without --out (no run folder)".to_string()
    })?;
    let cannot = |solver: &S| {
        format!(
            "{} cannot checkpoint (its Solver implementation has no save_state / restore_state); run without --checkpoint-every",
            solver.describe()
        )
    };
    if kind == CommandKind::Checkpoint {
        let mut body = Vec::new();
        match solver.save_state(&mut body) {
            None => return Err(cannot(solver)),
            Some(r) => r.map_err(|e| format!("saving the state failed: {e}"))?,
        }
        let header = RegionHeader {
            format: FORMAT_VERSION,
            region: ctx.instance.clone(),
            iteration,
            steps: c.steps,
            compute_s: c.compute.as_secs_f64(),
            solver: solver.describe(),
        };
        save_region(out, &header, &body).map_err(|e| e.to_string())?;
    } else {
        let (h, body) = load_region(out, &ctx.instance, iteration).map_err(|e| e.to_string())?;
        match solver.restore_state(&mut &body[..]) {
            None => return Err(cannot(solver)),
            Some(r) => r.map_err(|e| {
                format!(
                    "restoring {}: {e}",
                    region_file(out, &ctx.instance, iteration).display()
                )
            })?,
        }
        c.steps = h.steps;
        c.compute = std::time::Duration::from_secs_f64(h.compute_s.max(0.0));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_damage_is_refused() {
        let d = std::env::temp_dir().join(format!("td-ckpt-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let h = RegionHeader {
            format: FORMAT_VERSION,
            region: "md".into(),
            iteration: 7,
            steps: 700,
            compute_s: 1.5,
            solver: "test".into(),
        };
        let body: Vec<u8> = (0..1001u32).map(|i| (i * 7 % 251) as u8).collect();
        let p = save_region(&d, &h, &body).expect("save");
        let (h2, b2) = load_region(&d, "md", 7).expect("load");
        assert_eq!(h2, h);
        assert_eq!(b2, body);
        // asked for another exchange or region: refused
        assert!(load_region(&d, "md", 8).is_err());
        // a flipped byte, a cut-off file: refused
        let mut raw = std::fs::read(&p).expect("read");
        raw[100] ^= 1;
        std::fs::write(&p, &raw).expect("write");
        assert!(load_region(&d, "md", 7).is_err());
        raw[100] ^= 1;
        std::fs::write(&p, &raw[..raw.len() - 5]).expect("write");
        assert!(load_region(&d, "md", 7).is_err());
        // no temporary file is left behind
        let left: Vec<_> = std::fs::read_dir(dir(&d))
            .expect("dir")
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(left.is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }
}
