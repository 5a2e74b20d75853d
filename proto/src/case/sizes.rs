//! What a machine can hold: every region's memory estimated from its size, the regions'
//! total (they run at once) against the machine's memory, and thread counts against its cores.
//! Checked at load, so that a case that cannot run is refused with its key instead of failing
//! in an allocation.

use super::{Case, SolverKind};
use crate::error::Result;

/// Bytes per NS cell: the MAC fields (u, v, p and their right-hand sides, work arrays, about 16
/// values of 8 bytes) and the multigrid hierarchy over them (a third more); rounded up.
const NS_BYTES_PER_CELL: f64 = 256.0;
/// Bytes per particle: position, velocity, force and their copies (about 15 values of 8
/// bytes), tags and cell index, and its share of the half Verlet list (up to ~60 neighbours of
/// 4 bytes at the presets' densities); rounded up.
const BYTES_PER_PARTICLE: f64 = 512.0;
/// Largest number density (particles per unit volume, region units) of the fluid presets
/// (Tables 1 and 2: n = 3).
const MAX_DENSITY: f64 = 3.0;
/// Most exchange points along one side and most points of one cut.
pub const MAX_POINTS: usize = 100_000;

/// Estimated memory of a region's solver process, bytes; with what it counts.
pub fn region_bytes(case: &Case, index: usize) -> (f64, String) {
    let r = &case.regions[index];
    match (r.solver.known(), &r.ns, &r.particles) {
        (Some(SolverKind::Ns), Some(ns), _) => {
            let cells = ns.nx as f64 * ns.ny as f64;
            (
                cells * NS_BYTES_PER_CELL,
                format!("{} × {} = {cells:.3e} cells", ns.nx, ns.ny),
            )
        }
        (_, _, Some(p)) => {
            let l = crate::units::UnitMap::between(case.units, r.units_or(case.units)).length;
            let volume = (r.x[1] - r.x[0]) * l * (r.y[1] - r.y[0]) * l * p.depth;
            let n = MAX_DENSITY * volume;
            (
                n * BYTES_PER_PARTICLE,
                format!("about {n:.3e} particles (volume {volume:.3e} at density {MAX_DENSITY})"),
            )
        }
        _ => (0.0, String::new()),
    }
}

/// Total memory of the machine in bytes (`MemTotal` of /proc/meminfo), if known.
pub fn machine_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Cores available to this process.
pub fn machine_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn gib(b: f64) -> String {
    format!("{:.3} GiB", b / (1u64 << 30) as f64)
}

/// Refuse regions that cannot fit the machine, and thread counts above its cores.
pub(super) fn check(case: &Case) -> Result<()> {
    let cores = machine_cores();
    for (ri, r) in case.regions.iter().enumerate() {
        if let Some(p) = &r.particles {
            // bins per face: each has its own target velocity and adaptive force
            let l = crate::units::UnitMap::between(case.units, r.units_or(case.units)).length;
            let longest = (r.x[1] - r.x[0]).max(r.y[1] - r.y[0]) * l;
            let bins = longest / p.bin_width;
            if bins.is_nan() || bins > MAX_POINTS as f64 {
                return Err(case.invalid(
                    format!("region[{ri}] ({}).particles.bin_width", r.name),
                    format!(
                        "{} makes {bins:.3e} bins along a side of length {longest}: at most {MAX_POINTS}",
                        p.bin_width
                    ),
                ));
            }
            if p.threads > cores {
                return Err(case.invalid(
                    format!("region[{ri}] ({}).particles.threads", r.name),
                    format!(
                        "{} threads on a machine with {cores} cores: use at most {cores} (0 = all)",
                        p.threads
                    ),
                ));
            }
        }
    }
    let Some(mem) = machine_memory() else {
        return Ok(());
    };
    let mut total = 0.0;
    for (ri, r) in case.regions.iter().enumerate() {
        let (bytes, what) = region_bytes(case, ri);
        if bytes.is_nan() || bytes > mem {
            let key = match r.solver.known() {
                Some(SolverKind::Ns) => "ns",
                _ => "particles.depth",
            };
            return Err(case.invalid(
                format!("region[{ri}] ({}).{key}", r.name),
                format!(
                    "{what} need about {} of memory, more than this machine's {}: make the region smaller",
                    gib(bytes),
                    gib(mem)
                ),
            ));
        }
        total += bytes;
    }
    if total > mem {
        return Err(case.invalid(
            "region",
            format!(
                "the regions together need about {} of memory, more than this machine's {}: make them smaller",
                gib(total),
                gib(mem)
            ),
        ));
    }
    Ok(())
}
