//! The error of the shared solver commands.

use thiserror::Error;

/// Why a standalone solver command (`viscosity`, `pressure-force`, `bench`) failed; each
/// message names the flag or fluid concerned and the reason.
#[derive(Debug, Error)]
pub enum CliError {
    /// `--fluid` names no preset.
    #[error("unknown fluid '{name}' (expected {expected})")]
    UnknownFluid { name: String, expected: String },
    /// The fluid after the overrides fails its checks.
    #[error("invalid fluid '{name}': {reason}")]
    InvalidFluid { name: String, reason: String },
    /// A flag is outside its range.
    #[error("{flag} must be {expected}, got {value}")]
    OutOfRange {
        flag: &'static str,
        expected: &'static str,
        value: String,
    },
    /// The run itself failed (building the system, tabulating, ...).
    #[error("{command}: {reason}")]
    Run {
        command: &'static str,
        reason: String,
    },
    /// The result could not be written as JSON.
    #[error("--json: {0}")]
    Json(#[from] serde_json::Error),
}

impl CliError {
    /// The run of `command` failed with `e`.
    pub fn run(command: &'static str, e: impl std::fmt::Display) -> Self {
        CliError::Run {
            command,
            reason: e.to_string(),
        }
    }
}
