//! Wall time spent in each stage of a run, seconds (`summary.json` → `timers`).

use std::time::{Duration, Instant};

/// Accumulated wall time of one stage.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timer {
    total: Duration,
    started: Option<Instant>,
}

impl Timer {
    /// Start (or restart) timing.
    pub fn start(&mut self) {
        self.started = Some(Instant::now());
    }

    /// Stop timing and add the time since [`Timer::start`].
    pub fn stop(&mut self) {
        if let Some(t) = self.started.take() {
            self.total += t.elapsed();
        }
    }

    /// Accumulated time, seconds.
    pub fn seconds(&self) -> f64 {
        self.total.as_secs_f64()
    }
}

/// One timer per stage of a run in this process (a resumed run counts from the resume).
#[derive(Debug, Clone, Copy, Default)]
pub struct Timers {
    /// Launch and handshake until every solver is ready (its wait also counts in
    /// `transport_wait`).
    pub startup: Timer,
    /// Waiting for, draining and validating solver messages.
    pub transport_wait: Timer,
    /// Publishing commands and boundary messages.
    pub transport_send: Timer,
    /// Unit maps, relaxation, acceleration, mass-flux correction and interface stress.
    pub schwarz_update: Timer,
    /// Residual, noise, statistics trackers and the steadiness test of every exchange.
    pub judgement: Timer,
    /// Writing checkpoints.
    pub checkpoint: Timer,
    /// Final sampling: cuts, maps, errors and statistics.
    pub report: Timer,
}

/// [`Timers`] as written to `summary.json`, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct TimersReport {
    /// [`Timers::startup`].
    pub startup_s: f64,
    /// [`Timers::transport_wait`].
    pub transport_wait_s: f64,
    /// [`Timers::transport_send`].
    pub transport_send_s: f64,
    /// [`Timers::schwarz_update`].
    pub schwarz_update_s: f64,
    /// [`Timers::judgement`].
    pub judgement_s: f64,
    /// [`Timers::checkpoint`].
    pub checkpoint_s: f64,
    /// [`Timers::report`].
    pub report_s: f64,
}

impl Timers {
    /// The seconds of every stage.
    pub fn report(&self) -> TimersReport {
        TimersReport {
            startup_s: self.startup.seconds(),
            transport_wait_s: self.transport_wait.seconds(),
            transport_send_s: self.transport_send.seconds(),
            schwarz_update_s: self.schwarz_update.seconds(),
            judgement_s: self.judgement.seconds(),
            checkpoint_s: self.checkpoint.seconds(),
            report_s: self.report.seconds(),
        }
    }
}

impl TimersReport {
    /// One line of the text report.
    pub fn line(&self) -> String {
        format!(
            "stages: startup {:.2} s, wait {:.2} s, send {:.3} s, schwarz update {:.3} s, judgement {:.3} s, checkpoint {:.2} s, report {:.3} s",
            self.startup_s,
            self.transport_wait_s,
            self.transport_send_s,
            self.schwarz_update_s,
            self.judgement_s,
            self.checkpoint_s,
            self.report_s
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_timer_adds_only_the_started_intervals() {
        let mut t = Timer::default();
        t.stop(); // not started: nothing added
        assert_eq!(t.seconds(), 0.0);
        t.start();
        std::thread::sleep(Duration::from_millis(20));
        t.stop();
        let once = t.seconds();
        assert!(once >= 0.02, "{once}");
        std::thread::sleep(Duration::from_millis(20)); // stopped: not counted
        t.stop();
        assert_eq!(t.seconds(), once);
    }
}
