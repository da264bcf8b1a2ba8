//! The hardware boundary. A backend (mock, replay, UDP robot, simulator) describes its
//! resources, is configured with the ones a binding uses, and is read and written once per tick.
//! All safety logic lives in [`crate::run::Runner`], not in backends.

use crate::port::{CommandMode, SafePolicy};

/// Something a robot can sense or actuate, named `joint/interface` or `sensor/field`.
#[derive(Clone, Debug, PartialEq)]
pub struct Resource {
    pub name: String,
    pub kind: ResourceKind,
    pub unit: Option<String>,
    /// The actuator's own limit (commands) or measuring range (sensors).
    pub limit: Option<(f64, f64)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResourceKind {
    Sensor,
    Command(CommandMode),
}

#[derive(Clone, Debug, PartialEq)]
pub struct HwError(pub String);

impl std::fmt::Display for HwError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A robot or simulator. Lifecycle: `describe` → `configure` → `activate` → (`read`, `write`)*
/// → `safe_stop` (on a fault) → `deactivate`.
pub trait Hardware {
    fn describe(&self) -> &[Resource];
    /// The resources the binding uses (indices into `describe()`), sensors and commands in the
    /// order `read` and `write` use them.
    fn configure(&mut self, sensors: &[usize], commands: &[usize]) -> Result<(), HwError>;
    /// The safe policy of each configured command (same order), before `activate`: a backend
    /// whose actuators have a safe state of their own (a servo's torque off) can use it in
    /// `safe_stop`. The default ignores it: `safe_stop`'s values already follow the policies.
    fn safe_policies(&mut self, policies: &[SafePolicy]) {
        let _ = policies;
    }
    fn activate(&mut self) -> Result<(), HwError> {
        Ok(())
    }
    /// Reads the configured sensors at time `t` (seconds since activation). `fresh[i]` says
    /// whether sensor `i` delivered a new sample since the last read.
    fn read(&mut self, t: f64, values: &mut [f64], fresh: &mut [bool]) -> Result<(), HwError>;
    /// Sends the configured commands.
    fn write(&mut self, t: f64, commands: &[f64]) -> Result<(), HwError>;
    /// Sends safe commands after a fault; best effort, never blocks for long.
    fn safe_stop(&mut self, commands: &[f64]);
    fn deactivate(&mut self) {}
    /// What the backend expects to go wrong at a control rate (say, a bus too slow for it),
    /// after `activate`: printed as warnings before the first tick; the run goes on.
    fn warnings(&self, rate_hz: f64) -> Vec<String> {
        let _ = rate_hz;
        Vec::new()
    }
    /// The run's report (as printed), once at the end: a backend with a diagnostics channel
    /// publishes it there.
    fn report(&mut self, text: &str) {
        let _ = text;
    }
    /// Backend counters for the run report (e.g. frames sent, lost, rejected).
    fn status(&self) -> String {
        String::new()
    }
    /// Lockstep backends (simulators) advance their clock by `dt` here; real robots ignore it.
    fn advance(&mut self, dt: f64) {
        let _ = dt;
    }
}
