//! What a machine can hold, for the checks of the case and of the solvers: its memory and
//! cores, and the most points of one side or cut. A region's own size (cells, particles) is
//! its solver's to check (`SOLVER validate`), the regions' total the coupler's.

/// Most exchange points along one side and most points of one cut.
pub const MAX_POINTS: usize = 100_000;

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

/// Bytes as GiB with three decimals, as the memory messages print them.
pub fn gib(b: f64) -> String {
    format!("{:.3} GiB", b / (1u64 << 30) as f64)
}
