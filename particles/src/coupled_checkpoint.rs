//! Checkpoint of a coupled particle region ([`CoupledParticles`]): its probe sets and the steps
//! of its current averaging window, then the [`crate::System`] state.

use crate::coupled::{CoupledError, CoupledParticles};
use crate::force::PairForce;
use std::collections::BTreeMap;

type Probes = BTreeMap<u32, Vec<[f64; 2]>>;

fn failed<F: PairForce>(r: &CoupledParticles<F>, e: impl std::fmt::Display) -> CoupledError {
    CoupledError::Exchange {
        region: r.name.clone(),
        reason: format!("checkpoint: {e}"),
    }
}

/// Write the region's state to `out`.
pub(crate) fn save<F: PairForce>(
    r: &CoupledParticles<F>,
    out: &mut dyn std::io::Write,
) -> Result<(), CoupledError> {
    let probes: Probes = r.probes.iter().map(|(k, v)| (*k, v.clone())).collect();
    bincode::serialize_into(&mut *out, &(r.window_steps, probes)).map_err(|e| failed(r, e))?;
    r.sys.save_state(out).map_err(|e| failed(r, e))
}

/// Replace the region's state with one written by [`save`].
pub(crate) fn restore<F: PairForce>(
    r: &mut CoupledParticles<F>,
    input: &mut dyn std::io::Read,
) -> Result<(), CoupledError> {
    let (window_steps, probes): (u64, Probes) =
        bincode::deserialize_from(&mut *input).map_err(|e| failed(r, e))?;
    r.sys.restore_state(input).map_err(|e| failed(r, e))?;
    r.window_steps = window_steps;
    r.probes = probes.into_iter().collect();
    Ok(())
}
