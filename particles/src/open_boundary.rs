//! Open coupled faces: the mass-flux correction of the boundary velocities (paper §3.2: zero net
//! flux into a closed particle region) and the counters of insertion and deletion a region
//! reports.

use crate::boundary::{FaceBoundary, FaceKind};
use crate::insertion::{FluxBalance, PlacementStats};
use crate::simbox::SimBox;
use serde::{Deserialize, Serialize};

/// Inward volume flux Q = Σ_b A_b v_in,b over the bins of the coupled faces (volume per time,
/// region units) and their total area Σ_b A_b. Walls carry no normal flux.
pub fn coupled_flux(faces: &[FaceBoundary], bx: &SimBox) -> (f64, f64) {
    let (mut q, mut area) = (0.0, 0.0);
    for fb in faces.iter().filter(|f| f.spec.kind == FaceKind::Coupled) {
        let a = fb.bin_area(bx);
        for b in 0..fb.nbins() {
            q += a * fb.inward_velocity(b);
            area += a;
        }
    }
    (q, area)
}

/// Remove the net inward flux by a uniform normal velocity on the coupled faces:
/// v_in,b ← v_in,b − Q / Σ A_b, so that Σ_b A_b v_in,b = 0. Returns the inward velocity
/// Q / Σ A_b that was removed (0 without coupled faces).
pub fn correct_mass_flux(faces: &mut [FaceBoundary], bx: &SimBox) -> f64 {
    let (q, area) = coupled_flux(faces, bx);
    if area <= 0.0 || q == 0.0 {
        return 0.0;
    }
    let dv = q / area;
    for fb in faces
        .iter_mut()
        .filter(|f| f.spec.kind == FaceKind::Coupled)
    {
        let (a, s) = (fb.face().axis(), fb.face().inward());
        for v in fb.velocity.iter_mut() {
            v[a] -= dv * s;
        }
    }
    dv
}

/// Insertion and deletion at the open faces since the region was built.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OpenBoundaryReport {
    /// Particles now and when the region was filled (insertion moves a deleted particle, so
    /// they are equal unless particles were added or removed by hand).
    pub particles: u64,
    pub initial_particles: u64,
    pub inserted: u64,
    pub deleted: u64,
    /// Deletions undone because no insertion position was found (the particle stays).
    pub failed_insertions: u64,
    /// Σ over bins of the running balance: insertions (+) or deletions (−) the normal flux
    /// has asked for that are not done yet. The drift of the count the flux asks for; N itself
    /// cannot drift.
    pub pending: i64,
    /// Net particles moved in through each face slot (insertions − deletions).
    pub net_in: Vec<i64>,
    /// Mass-flux corrections applied so far and the last one (inward velocity removed from
    /// every coupled bin, region units), with the largest in magnitude.
    pub flux_corrections: u64,
    pub last_flux_correction: f64,
    pub max_flux_correction: f64,
    /// USHER (or another placer) counters, if the region has one.
    pub placement: Option<PlacementStats>,
}

impl OpenBoundaryReport {
    /// The flux counters of `flux`; the caller fills the rest.
    pub fn from_flux(flux: &FluxBalance) -> Self {
        Self {
            inserted: flux.inserted,
            deleted: flux.deleted,
            failed_insertions: flux.failed,
            pending: flux.due.iter().flatten().sum(),
            net_in: flux.net_in.iter().map(|b| b.iter().sum()).collect(),
            ..Self::default()
        }
    }
}
