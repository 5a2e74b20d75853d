//! Bookkeeping of particle insertion and deletion at coupled boundaries (the step is
//! [`crate::fix_insertion`]): the per-bin running balance of the normal flux n dt A v_n
//! (stochastic rounding) and a region's own choice of insertion positions. The particle count
//! is kept constant: a deletion moves a particle to where an insertion is due; unmatched
//! requests stay in the balance.

use crate::boundary::FaceBoundary;
use crate::rng::StreamRng;
use crate::simbox::SimBox;
use crate::storage::Particles;
use serde::{Deserialize, Serialize};

/// Where a particle is to be inserted: bin `bin` of `face`, within `layer` of the face plane.
/// `moving` is the index of the particle being moved there (exclude it from any energy).
pub struct InsertionSite<'a> {
    pub bx: &'a SimBox,
    pub p: &'a Particles,
    pub face: &'a FaceBoundary,
    pub bin: usize,
    pub layer: f64,
    pub moving: usize,
}

/// A region's own choice of insertion positions (e.g. USHER in MD) instead of the built-in
/// uniform random position in the layer. `None` means no acceptable position was found: the
/// insertion stays due and the particle is not moved.
pub trait InsertionPlacer: Send + Sync {
    fn place(&mut self, site: &InsertionSite<'_>, rng: &mut StreamRng) -> Option<[f64; 3]>;
    /// Counters of the placements so far (None: the placer keeps none).
    fn stats(&self) -> Option<PlacementStats> {
        None
    }
    /// The placer's state that later placements depend on, for a checkpoint (empty: none).
    fn save_state(&self) -> Vec<u8> {
        Vec::new()
    }
    /// Restore a state from [`InsertionPlacer::save_state`].
    fn restore_state(&mut self, _state: &[u8]) -> Result<(), String> {
        Ok(())
    }
}

/// Counters of a region's own choice of insertion positions (USHER in MD).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlacementStats {
    /// Insertions asked for.
    pub attempts: u64,
    /// Insertions that found no acceptable position.
    pub failures: u64,
    /// Iterations of all walks, failed ones included.
    pub iterations: u64,
    /// Walks restarted from a new random point.
    pub restarts: u64,
    /// Insertions placed at a looser tolerance than the placer's own (USHER's fallback).
    #[serde(default)]
    pub fallbacks: u64,
}

/// Per-bin running balance of due insertions (positive) or deletions (negative).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct FluxBalance {
    /// Indexed `[face slot][bin]`.
    pub due: Vec<Vec<i64>>,
    /// Net particles moved into the box per `[face slot][bin]` (insertions minus deletions).
    pub net_in: Vec<Vec<i64>>,
    /// Totals for diagnostics.
    pub inserted: u64,
    pub deleted: u64,
    /// Deletions undone because the placer found no insertion position.
    pub failed: u64,
    /// Face slots where particles may be inserted (coupled faces; all by default).
    pub open: Vec<bool>,
}

impl FluxBalance {
    /// The balance of a region without coupled faces (no insertion model).
    pub const fn empty() -> Self {
        Self {
            due: Vec::new(),
            net_in: Vec::new(),
            inserted: 0,
            deleted: 0,
            failed: 0,
            open: Vec::new(),
        }
    }

    pub fn new(bins_per_face: &[usize]) -> Self {
        Self {
            due: bins_per_face.iter().map(|&n| vec![0; n]).collect(),
            net_in: bins_per_face.iter().map(|&n| vec![0; n]).collect(),
            inserted: 0,
            deleted: 0,
            failed: 0,
            open: vec![true; bins_per_face.len()],
        }
    }

    /// Stochastic rounding of a real count: floor(q + u), u uniform in [0, 1).
    #[inline]
    pub fn stochastic_round(q: f64, u: f64) -> i64 {
        (q + u).floor() as i64
    }

    /// The (face slot, bin) with the largest due insertion, if any is >= 1.
    pub fn max_insertion(&self) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize, i64)> = None;
        for (f, bins) in self.due.iter().enumerate() {
            for (b, &d) in bins.iter().enumerate() {
                if d >= 1 && best.is_none_or(|(_, _, m)| d > m) {
                    best = Some((f, b, d));
                }
            }
        }
        best.map(|(f, b, _)| (f, b))
    }

    /// The (face slot, bin) with the largest due deletion, if any is <= -1.
    pub fn max_deletion(&self) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize, i64)> = None;
        for (f, bins) in self.due.iter().enumerate() {
            for (b, &d) in bins.iter().enumerate() {
                if d <= -1 && best.is_none_or(|(_, _, m)| d < m) {
                    best = Some((f, b, d));
                }
            }
        }
        best.map(|(f, b, _)| (f, b))
    }

    /// The bin of an open face where an insertion is most due (even if < 1), for particles
    /// that left the box.
    pub fn best_insertion(&self) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize, i64)> = None;
        for (f, bins) in self.due.iter().enumerate() {
            if !self.open.get(f).copied().unwrap_or(true) {
                continue;
            }
            for (b, &d) in bins.iter().enumerate() {
                if best.is_none_or(|(_, _, m)| d > m) {
                    best = Some((f, b, d));
                }
            }
        }
        best.map(|(f, b, _)| (f, b))
    }
}
