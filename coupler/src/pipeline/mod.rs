//! The stages of a coupled run (ARCHITECTURE.md §2, §5): [`transport`] (channels, waiting,
//! message checks), [`schwarz`] (the boundary-value update), the phase loop in
//! `crate::session`, [`report`] (the typed `summary.json`) and a [`timers::Timers`] field per
//! stage.

pub mod report;
pub mod schwarz;
pub mod timers;
pub mod transport;
