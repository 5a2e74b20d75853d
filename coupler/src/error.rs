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
    /// A solver failed during the run.
    #[error("region `{region}` failed: {reason}")]
    SolverFailed { region: String, reason: String },
    /// File output failed.
    #[error("cannot write {path}: {reason}")]
    Output { path: PathBuf, reason: String },
    /// A reference solution could not be read or computed.
    #[error("reference for cut `{cut}`: {reason}")]
    Reference { cut: String, reason: String },
    /// A checkpoint could not be written or read.
    #[error("checkpoint {path}: {reason}")]
    Checkpoint { path: PathBuf, reason: String },
    /// `coupler resume` refuses a checkpoint that does not fit (format, build, case, `--set`).
    #[error("cannot resume from {path}: {reason}")]
    ResumeRefused { path: PathBuf, reason: String },
    /// Bad command-line input.
    #[error("{0}")]
    Usage(String),
    /// The user interrupted the run.
    #[error("interrupted")]
    Interrupted,
}

/// Shorthand.
pub type Result<T> = std::result::Result<T, CouplerError>;
