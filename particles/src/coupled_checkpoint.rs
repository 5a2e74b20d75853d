//! Checkpoint of a coupled particle region: the coupling state of the region (its probe sets,
//! the steps of its current averaging window, its mass-flux correction state), then the
//! [`crate::System`] state.

use crate::force::PairForce;
use crate::system::System;
use std::collections::BTreeMap;

/// The coupling state a checkpoint holds besides the system.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct CouplingState {
    /// Steps of the current averaging window.
    pub window_steps: u64,
    /// Probe sets by id (case coordinates).
    pub probes: BTreeMap<u32, Vec<[f64; 2]>>,
    /// Pending mass-flux correction, corrections applied, last and largest correction, N at
    /// the start.
    pub flux: (bool, u64, f64, f64, u64),
}

/// Write `state`, then the system, to `out`.
pub(crate) fn save<F: PairForce>(
    state: &CouplingState,
    sys: &System<F>,
    out: &mut dyn std::io::Write,
) -> Result<(), String> {
    bincode::serialize_into(&mut *out, state).map_err(|e| e.to_string())?;
    sys.save_state(out).map_err(|e| e.to_string())
}

/// Read what [`save`] wrote: the system is restored in place, the coupling state returned.
pub(crate) fn restore<F: PairForce>(
    sys: &mut System<F>,
    input: &mut dyn std::io::Read,
) -> Result<CouplingState, String> {
    let state: CouplingState = bincode::deserialize_from(&mut *input).map_err(|e| e.to_string())?;
    sys.restore_state(input).map_err(|e| e.to_string())?;
    Ok(state)
}
