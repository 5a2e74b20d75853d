//! The stages of a coupled run (ARCHITECTURE.md §2, §5): [`transport`] (channels, waiting,
//! message checks), [`schwarz`] (the boundary-value update), `phases.rs` (the phase loop) and
//! `collect.rs` (the final sampling), which are `impl crate::session::Session` in modules of
//! `crate::session`, [`report`] (the run folder's files) and one [`timers::Timer`] per stage.

pub mod report;
pub mod schwarz;
pub mod timers;
pub mod transport;
