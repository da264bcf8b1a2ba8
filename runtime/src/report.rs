//! The run report: what a [`crate::run::Runner`] run did, for people (its `Display`) and for
//! tools (its fields).

use std::time::Duration;

use crate::run::Fault;

#[derive(Clone, Debug)]
pub struct Report {
    pub ticks: u64,
    /// Lockstep: simulated seconds (`ticks / rate`); real time: wall-clock seconds.
    pub seconds: f64,
    pub lockstep: bool,
    pub overruns: u64,
    /// Periods no tick ran in (real time): an overrun skips to the next period boundary, one
    /// period or, when the process was held up, several.
    pub skipped_periods: u64,
    /// Wall-clock time of the run, in both modes.
    pub elapsed: Duration,
    pub achieved_hz: f64,
    pub p99_loop: Duration,
    pub max_loop: Duration,
    pub input_defaults: u64,
    /// Ticks before every input had delivered a fresh sample.
    pub waiting: u64,
    pub fault: Option<Fault>,
    /// Set when the run ended because `stop()` asked (no fault): who asked, e.g. `signal`.
    pub stopped: Option<&'static str>,
    /// The backend's own counters.
    pub backend: String,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "ticks        {} ({:.3} s {})",
            self.ticks,
            self.seconds,
            if self.lockstep {
                "simulated"
            } else {
                "wall clock"
            }
        )?;
        writeln!(f, "elapsed      {:.3} s", self.elapsed.as_secs_f64())?;
        writeln!(f, "rate         {:.1} Hz achieved", self.achieved_hz)?;
        if self.skipped_periods > 0 {
            writeln!(
                f,
                "overruns     {} ({} period{} skipped)",
                self.overruns,
                self.skipped_periods,
                if self.skipped_periods == 1 { "" } else { "s" }
            )?;
        } else {
            writeln!(f, "overruns     {}", self.overruns)?;
        }
        writeln!(
            f,
            "loop time    p99 {} us, max {} us",
            self.p99_loop.as_micros(),
            self.max_loop.as_micros()
        )?;
        if self.waiting > 0 {
            writeln!(
                f,
                "waiting      {} ticks before every input had a fresh sample (nothing sent)",
                self.waiting
            )?;
        }
        if self.input_defaults > 0 {
            writeln!(
                f,
                "defaults     {} invalid input readings replaced by their default",
                self.input_defaults
            )?;
        }
        if !self.backend.is_empty() {
            writeln!(f, "{}", self.backend)?;
        }
        match (&self.fault, self.stopped) {
            (Some(fault), _) => writeln!(f, "fault        {fault}; safe state latched"),
            (None, Some(by)) => writeln!(f, "stopped by {by}"),
            (None, None) => writeln!(f, "fault        none"),
        }
    }
}
