//! The coupler's error type.

use std::path::PathBuf;

/// What can stop a coupled run.
#[derive(Debug, thiserror::Error)]
pub enum CouplerError {
    /// Case or protocol layer error.
    #[error(transparent)]
    Proto(#[from] proto::ProtoError),
    /// A solver binary could not be found or started.
    #[error("region `{region}`: cannot start `{binary}`: {reason}")]
    Launch {
        region: String,
        binary: String,
        reason: String,
    },
    /// A region's solver binary cannot be found (a case or argument error).
    #[error("region `{region}`: solver binary `{binary}`: {reason}")]
    Binary {
        region: String,
        binary: String,
        reason: String,
    },
    /// A region's binary refused the region's own keys (`validate`, docs/protocol.md).
    #[error("region `{region}`: {errors} (from `{binary} validate`, {status})")]
    RegionRejected {
        region: String,
        binary: String,
        status: String,
        errors: String,
    },
    /// A region's binary announced another model than the region's `solver`.
    #[error("region `{region}`: its binary {binary} runs `{announced}` ({describe}), but the case says solver = \"{expected}\": give the region a {expected} solver binary (region.binary or --region {region}.binary=PATH)")]
    WrongSolver {
        region: String,
        binary: String,
        announced: String,
        describe: String,
        expected: String,
    },
    /// The run folder is in use or holds an earlier run's files.
    #[error("run folder {0}")]
    RunFolder(String),
    /// A solver failed during the run.
    #[error("region `{region}` failed: {reason}")]
    SolverFailed { region: String, reason: String },
    /// A sampled speed far above the case's velocity scale: the coupled iteration diverges.
    #[error("the coupled iteration diverges at iteration {iteration} (phase `{phase}`): region `{region}` sampled a speed of {speed:.3e} = {ratio:.1} × the case's velocity_scale {scale} at {point:?}, and no flow of the case can reach {limit} × it; lower schedule.relaxation (or schedule.interface_gain), turn schedule.acceleration off, widen the overlap, or check velocity_scale")]
    Diverged {
        region: String,
        phase: String,
        iteration: u64,
        speed: f64,
        ratio: f64,
        scale: f64,
        point: [f64; 2],
        limit: f64,
    },
    /// A particle region's health is outside the case's `[health]` bounds (docs/health.md).
    #[error("region `{region}` is unhealthy at iteration {iteration}: {quantity} = {value:.4}, bound {bound}; {cause}, or widen [health] in the case")]
    Unhealthy {
        region: String,
        quantity: String,
        value: f64,
        bound: String,
        iteration: u64,
        /// The usual causes for this region, with the keys that change them.
        cause: String,
    },
    /// A phase's health verdict of a particle region is `fail` and the case says
    /// `health.stop = true`.
    #[error("region `{region}` is unhealthy over phase `{phase}` (ended at iteration {iteration}): {reason}; {cause}, or widen [health] in the case")]
    UnhealthyPhase {
        region: String,
        phase: String,
        reason: String,
        iteration: u64,
        /// The usual causes for this region, with the keys that change them.
        cause: String,
    },
    /// File output failed.
    #[error("cannot write {path}: {reason}")]
    Output { path: PathBuf, reason: String },
    /// The warm start (`schedule.warm_start`) cannot be made for this case.
    #[error("warm start (schedule.warm_start): {reason}")]
    WarmStart { reason: String },
    /// A reference solution could not be read or computed.
    #[error("reference for cut `{cut}`: {reason}")]
    Reference { cut: String, reason: String },
    /// A checkpoint could not be written or read.
    #[error("checkpoint {path}: {reason}")]
    Checkpoint { path: PathBuf, reason: String },
    /// `coupler resume` refuses a checkpoint that does not fit (format, build, case, `--set`).
    #[error("cannot resume from {path}: {reason}")]
    ResumeRefused { path: PathBuf, reason: String },
    /// The probe run of `coupler check --predict` did not measure the case.
    #[error("predicting the wall time (coupler check --predict): {reason}")]
    Probe { reason: String },
    /// Bad command-line input.
    #[error("{0}")]
    Usage(String),
    /// The user interrupted the run.
    #[error(
        "interrupted by {}: the solvers were stopped",
        crate::interrupt::signal_name()
    )]
    Interrupted,
}

/// Shorthand.
pub type Result<T> = std::result::Result<T, CouplerError>;
