//! Wall time per stage of the particle step (one typed timer per stage, as rapier's counters):
//! where a region's time goes, reported in its `<region>-faces.json` and the run's summary.

use std::time::{Duration, Instant};

/// The stages of one step ([`crate::system::System::step_once`]), in step order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// First half kick and drift with reflection, deletion at open sides.
    Drift,
    /// The models' `pre_force` hooks: insertion at open sides.
    Insertion,
    /// The neighbour list's check and, when due, its rebuild with the cell sort.
    Neighbours,
    /// The pair forces (filter, batched forces, sums into the slab buffers).
    PairForces,
    /// The slab buffers summed per particle, the wall and body forces, the second half kick.
    Finish,
    /// The models' `end_of_step` hooks (the adaptive shear estimate).
    Models,
    /// The sampling grid.
    Sampling,
}

impl Stage {
    /// Every stage, in step order.
    pub const ALL: [Stage; 7] = [
        Stage::Drift,
        Stage::Insertion,
        Stage::Neighbours,
        Stage::PairForces,
        Stage::Finish,
        Stage::Models,
        Stage::Sampling,
    ];

    /// The stage's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Drift => "drift",
            Stage::Insertion => "insertion",
            Stage::Neighbours => "neighbours",
            Stage::PairForces => "pair_forces",
            Stage::Finish => "finish",
            Stage::Models => "models",
            Stage::Sampling => "sampling",
        }
    }
}

/// Accumulated wall time of each [`Stage`].
#[derive(Clone, Debug, Default)]
pub struct StageTimers {
    spent: [Duration; Stage::ALL.len()],
}

impl StageTimers {
    /// Run `f`, adding its wall time to `stage`.
    #[inline]
    pub fn time<R>(&mut self, stage: Stage, f: impl FnOnce() -> R) -> R {
        let t = Instant::now();
        let r = f();
        self.spent[stage as usize] += t.elapsed();
        r
    }

    /// Add a measured wall time to `stage`.
    #[inline]
    pub fn add(&mut self, stage: Stage, spent: Duration) {
        self.spent[stage as usize] += spent;
    }

    /// Seconds spent in `stage` so far.
    pub fn seconds(&self, stage: Stage) -> f64 {
        self.spent[stage as usize].as_secs_f64()
    }

    /// `{stage: seconds}` for every stage, keyed by the stage names.
    pub fn report(&self) -> serde_json::Map<String, serde_json::Value> {
        Stage::ALL
            .iter()
            .map(|&s| (s.name().to_string(), serde_json::json!(self.seconds(s))))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A timed closure's result is returned and its time lands in its own stage only.
    #[test]
    fn time_goes_to_the_stage_it_was_spent_in() {
        let mut t = StageTimers::default();
        let r = t.time(Stage::Sampling, || {
            std::thread::sleep(Duration::from_millis(20));
            7
        });
        assert_eq!(r, 7);
        assert!(t.seconds(Stage::Sampling) >= 0.02);
        for s in Stage::ALL.into_iter().filter(|&s| s != Stage::Sampling) {
            assert_eq!(t.seconds(s), 0.0, "{s:?}");
        }
        let rep = t.report();
        assert_eq!(rep.len(), Stage::ALL.len());
        assert!(rep["sampling"].as_f64().is_some_and(|x| x >= 0.02));
    }
}
