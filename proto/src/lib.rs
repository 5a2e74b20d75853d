//! # proto — the contract of triple-decker
//!
//! Everything two processes must agree on: the case file ([`case`]), the payload types
//! ([`payload`]), the iceoryx2 channels for both ends ([`channel`]), unit maps ([`units`]), the
//! [`Solver`] trait and the [`serve`] loop every solver binary runs, and run cleanup
//! ([`cleanup`]). Any executable that speaks this crate can stand in for a region solver.

pub mod cache;
pub mod case;
pub mod channel;
pub mod checkpoint;
pub mod cleanup;
pub mod error;
pub mod initial_field;
pub mod payload;
pub mod serve;
pub mod side;
pub mod solver;
pub mod units;

pub use case::Case;
pub use error::{ProtoError, Result};
pub use serve::{serve, solver_main, SolverArgs};
pub use side::Side;
pub use solver::{Solver, SolverContext};
