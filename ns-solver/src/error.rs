//! The one error type of the crate.

use thiserror::Error;

/// Everything that can go wrong when configuring or running the Navier–Stokes solver.
///
/// Each message says what is wrong, where, and how to fix it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NsError {
    /// A checkpoint could not be written or does not fit this solver.
    #[error("checkpoint: {reason}")]
    Checkpoint { reason: String },
    /// A field of [`crate::NsConfig`] has an unusable value.
    #[error("invalid NsConfig.{field} = {value}: {reason}")]
    InvalidConfig {
        /// Name of the offending field (e.g. `nx`, `sides`).
        field: &'static str,
        /// The value as given.
        value: String,
        /// Why it is rejected and what would be accepted.
        reason: String,
    },
    /// Boundary data were given for a side that cannot take them.
    #[error("boundary data for side {side}: {reason}")]
    InvalidBoundary {
        /// The side (`left`, `right`, `bottom`, `top`).
        side: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A mask of inactive cells cannot be used.
    #[error("invalid mask of inactive cells: {reason}")]
    InvalidMask {
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The velocity or pressure became NaN or infinite.
    #[error(
        "the flow field became non-finite at step {step} (t = {time}): {what}; \
         the advective CFL number was {cfl:.3} at step {cfl_step} (the first step above 1, or this \
         one) with dt = {dt}, and the scheme is stable to about 0.8; reduce dt (e.g. to \
         {suggested_dt:.3e}) or check the boundary data"
    )]
    NonFinite {
        /// Step number (1-based) in which the blow-up was detected.
        step: u64,
        /// Simulation time at the end of that step.
        time: f64,
        /// Which field was found non-finite.
        what: &'static str,
        /// Time step in use.
        dt: f64,
        /// Advective CFL number dt (|u|/hx + |v|/hy) at the start of step `cfl_step`.
        cfl: f64,
        /// The first step whose CFL number exceeded 1, or the failing step if none did.
        cfl_step: u64,
        /// A time step that would give CFL 0.4 for the field of `cfl_step`.
        suggested_dt: f64,
    },
    /// A linear solve (pressure Poisson or velocity Helmholtz) did not converge.
    #[error(
        "{what} solve did not converge at step {step}: relative residual {residual:.3e} after \
         {iterations} iterations (tolerance {tolerance:.1e}); the right-hand side is probably \
         non-finite or inconsistent; reduce dt or check the boundary data"
    )]
    NotConverged {
        /// `pressure Poisson`, `u Helmholtz`, `v Helmholtz`.
        what: &'static str,
        /// Step number (1-based).
        step: u64,
        /// Iterations done.
        iterations: usize,
        /// Final relative residual.
        residual: f64,
        /// Requested relative residual.
        tolerance: f64,
    },
}
