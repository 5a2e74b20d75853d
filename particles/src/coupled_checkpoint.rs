//! Checkpoint of a coupled particle region ([`CoupledParticles`]): its probe sets, the steps
//! of its current averaging window and its mass-flux correction state, then the
//! [`crate::System`] state.

use crate::coupled::{CoupledError, CoupledParticles};
use crate::force::PairForce;
use std::collections::BTreeMap;

type Probes = BTreeMap<u32, Vec<[f64; 2]>>;
/// Pending correction, count, last and largest correction, N at the start.
type FluxState = (bool, u64, f64, f64, u64);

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
    let flux: FluxState = (
        r.flux_dirty,
        r.flux_corrections,
        r.last_flux_correction,
        r.max_flux_correction,
        r.initial_particles,
    );
    bincode::serialize_into(&mut *out, &(r.window_steps, probes, flux))
        .map_err(|e| failed(r, e))?;
    r.sys.save_state(out).map_err(|e| failed(r, e))
}

/// Replace the region's state with one written by [`save`].
pub(crate) fn restore<F: PairForce>(
    r: &mut CoupledParticles<F>,
    input: &mut dyn std::io::Read,
) -> Result<(), CoupledError> {
    let (window_steps, probes, flux): (u64, Probes, FluxState) =
        bincode::deserialize_from(&mut *input).map_err(|e| failed(r, e))?;
    r.sys.restore_state(input).map_err(|e| failed(r, e))?;
    r.window_steps = window_steps;
    r.probes = probes.into_iter().collect();
    (
        r.flux_dirty,
        r.flux_corrections,
        r.last_flux_correction,
        r.max_flux_correction,
        r.initial_particles,
    ) = flux;
    Ok(())
}
