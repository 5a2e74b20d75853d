//! The one error type of the `proto` crate.

use std::path::PathBuf;

/// Everything that can go wrong in the contract layer: reading a case, talking over iceoryx2,
/// or a peer misbehaving. Messages say what, where and how to fix.
#[derive(Debug, thiserror::Error)]
pub enum ProtoError {
    /// The case file could not be read.
    #[error("cannot read case file {path}: {source}")]
    CaseRead {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A field file (a region's `initial.file`) cannot be used.
    #[error("{path}: {reason}")]
    FieldFile { path: PathBuf, reason: String },
    /// The case file is not valid TOML or does not match the schema.
    #[error("{path}: {message}")]
    CaseParse { path: PathBuf, message: String },
    /// The case file parsed but a value is invalid.
    #[error("{path}: key `{key}`: {reason}")]
    CaseInvalid {
        path: PathBuf,
        key: String,
        reason: String,
    },
    /// An iceoryx2 operation failed.
    #[error("iceoryx2 {what} failed for `{service}`: {detail}")]
    Ipc {
        what: &'static str,
        service: String,
        detail: String,
    },
    /// No message arrived before the deadline.
    #[error("timed out after {seconds:.1} s waiting for {what}")]
    Timeout { what: String, seconds: f64 },
    /// The peer process went away.
    #[error("peer gone: {0}")]
    PeerGone(String),
    /// A message violated the protocol.
    #[error("protocol violation: {0}")]
    Protocol(String),
    /// A solver reported a failure.
    #[error("solver error: {0}")]
    Solver(String),
    /// A checkpoint file could not be written or read, or does not belong to this run.
    #[error("checkpoint {path}: {reason}")]
    Checkpoint { path: PathBuf, reason: String },
    /// Command line arguments of a solver binary are wrong.
    #[error("{0}")]
    Usage(String),
}

/// Shorthand result type of this crate.
pub type Result<T> = std::result::Result<T, ProtoError>;

impl ProtoError {
    pub(crate) fn ipc(what: &'static str, service: &str, detail: impl std::fmt::Debug) -> Self {
        ProtoError::Ipc {
            what,
            service: service.to_string(),
            detail: format!("{detail:?}"),
        }
    }
}
