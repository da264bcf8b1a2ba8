//! A mock robot: first-order joints for tests and demos, with fault-injection knobs.
//!
//! Joint `jN` offers `jN/position` and `jN/velocity` (sensors, rad and rad/s) and `jN/effort`
//! (command, N·m, limit ±`max_effort`). Dynamics per read, semi-implicit Euler over the time
//! since the last read: `v += (u - damping*v)/inertia * dt`, `q += v*dt`.

use crate::hal::{Hardware, HwError, Resource, ResourceKind};
use crate::port::CommandMode;

#[derive(Clone, Debug, Default)]
pub struct Joint {
    pub q: f64,
    pub v: f64,
    pub u: f64,
}

/// Fault injection for tests.
#[derive(Clone, Debug, Default)]
pub struct MockFaults {
    /// Sensor reads stop being fresh after this many reads.
    pub stale_after: Option<u64>,
    /// This sensor value is returned as NaN from this read on.
    pub nan_after: Option<u64>,
    /// Each read takes this long (to provoke overruns).
    pub read_delay: Option<std::time::Duration>,
}

pub struct MockRobot {
    resources: Vec<Resource>,
    pub joints: Vec<Joint>,
    pub inertia: f64,
    pub damping: f64,
    sensors: Vec<usize>,
    commands: Vec<usize>,
    last_t: f64,
    reads: u64,
    pub faults: MockFaults,
    /// With `keep_history`: every command written (tick order). Safe stops are always kept.
    pub keep_history: bool,
    pub written: Vec<Vec<f64>>,
    pub safe_stops: Vec<Vec<f64>>,
    pub active: bool,
}

impl MockRobot {
    pub fn new(n_joints: usize, max_effort: f64) -> MockRobot {
        let mut resources = Vec::new();
        for j in 0..n_joints {
            resources.push(Resource {
                name: format!("j{j}/position"),
                kind: ResourceKind::Sensor,
                unit: Some("rad".into()),
                limit: None,
            });
            resources.push(Resource {
                name: format!("j{j}/velocity"),
                kind: ResourceKind::Sensor,
                unit: Some("rad/s".into()),
                limit: None,
            });
            resources.push(Resource {
                name: format!("j{j}/effort"),
                kind: ResourceKind::Command(CommandMode::Effort),
                unit: Some("N*m".into()),
                limit: Some((-max_effort, max_effort)),
            });
        }
        MockRobot {
            resources,
            joints: vec![Joint::default(); n_joints],
            inertia: 0.05,
            damping: 0.5,
            sensors: Vec::new(),
            commands: Vec::new(),
            last_t: 0.0,
            reads: 0,
            faults: MockFaults::default(),
            keep_history: false,
            written: Vec::new(),
            safe_stops: Vec::new(),
            active: false,
        }
    }
}

impl Hardware for MockRobot {
    fn describe(&self) -> &[Resource] {
        &self.resources
    }
    fn configure(&mut self, sensors: &[usize], commands: &[usize]) -> Result<(), HwError> {
        if let Some(&bad) = sensors
            .iter()
            .chain(commands)
            .find(|&&r| r >= self.resources.len())
        {
            return Err(HwError(format!("no resource {bad}")));
        }
        self.sensors = sensors.to_vec();
        self.commands = commands.to_vec();
        Ok(())
    }
    fn activate(&mut self) -> Result<(), HwError> {
        self.active = true;
        Ok(())
    }
    fn read(&mut self, t: f64, values: &mut [f64], fresh: &mut [bool]) -> Result<(), HwError> {
        if let Some(d) = self.faults.read_delay {
            std::thread::sleep(d);
        }
        let dt = (t - self.last_t).max(0.0);
        self.last_t = t;
        for j in &mut self.joints {
            j.v += (j.u - self.damping * j.v) / self.inertia * dt;
            j.q += j.v * dt;
        }
        self.reads += 1;
        let is_fresh = self.faults.stale_after.is_none_or(|n| self.reads <= n);
        for (k, &r) in self.sensors.iter().enumerate() {
            let joint = &self.joints[r / 3];
            values[k] = if r % 3 == 0 { joint.q } else { joint.v };
            if self.faults.nan_after.is_some_and(|n| self.reads > n) {
                values[k] = f64::NAN;
            }
            fresh[k] = is_fresh;
        }
        Ok(())
    }
    fn write(&mut self, _t: f64, commands: &[f64]) -> Result<(), HwError> {
        for (k, &r) in self.commands.iter().enumerate() {
            self.joints[r / 3].u = commands[k];
        }
        if self.keep_history {
            self.written.push(commands.to_vec());
        }
        Ok(())
    }
    fn safe_stop(&mut self, commands: &[f64]) {
        for (k, &r) in self.commands.iter().enumerate() {
            self.joints[r / 3].u = commands[k];
        }
        self.safe_stops.push(commands.to_vec());
    }
    fn deactivate(&mut self) {
        self.active = false;
    }
}
