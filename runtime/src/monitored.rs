//! Outputs a binding leaves out, recorded but sent nowhere: a [`Hardware`] around another that
//! adds one `monitor/<port>` command resource per such output and keeps their commands to
//! itself (`spinal drive`, as `spinal sim` does for its robots). The wrapped backend sees only
//! the resources it described.

use crate::bind::BindEntry;
use crate::circuit::PortInfo;
use crate::hal::{Hardware, HwError, Resource, ResourceKind};
use crate::port::{CommandMode, SafePolicy, array_of};

pub struct Monitored<'a> {
    inner: &'a mut dyn Hardware,
    resources: Vec<Resource>,
    /// How many of `resources` are the inner backend's (the monitors come after them).
    inner_len: usize,
    /// For each configured command: whether it goes to the inner backend.
    to_inner: Vec<bool>,
    buf: Vec<f64>,
}

/// The outputs no entry names, neither by themselves nor by their array (`torque` names
/// `torque[2]`), that command no actuator mode. Left to the binding's errors ("not bound"),
/// because on a real robot a forgotten motor is more likely than an intended monitor: an
/// output with a `mode` (effort, position, ...), and an array some of whose elements are bound
/// one by one. (`spinal sim` monitors every output its robot file leaves out: a simulated robot
/// has no motor to forget.)
pub fn unbound_outputs(outputs: &[PortInfo], entries: &[BindEntry]) -> Vec<String> {
    let named = |name: &str| entries.iter().any(|e| e.port == name);
    outputs
        .iter()
        .filter(|p| {
            let base = array_of(&p.name);
            let element_bound = base.is_some_and(|b| {
                outputs
                    .iter()
                    .any(|q| array_of(&q.name) == Some(b) && named(&q.name))
            });
            let motor = p.meta.mode != CommandMode::None;
            !crate::bind::names_port(entries, &p.name) && !element_bound && !motor
        })
        .map(|p| p.name.clone())
        .collect()
}

impl<'a> Monitored<'a> {
    /// `inner` with a monitor resource for each of `ports`, and the entries that bind them.
    pub fn new(inner: &'a mut dyn Hardware, ports: &[String]) -> (Monitored<'a>, Vec<BindEntry>) {
        let mut resources = inner.describe().to_vec();
        let inner_len = resources.len();
        let mut entries = Vec::new();
        for p in ports {
            let name = format!("monitor/{p}");
            resources.push(Resource {
                name: name.clone(),
                kind: ResourceKind::Command(CommandMode::None),
                unit: None,
                limit: None,
            });
            entries.push(BindEntry::new(p, &name));
        }
        (
            Monitored {
                inner,
                resources,
                inner_len,
                to_inner: Vec::new(),
                buf: Vec::new(),
            },
            entries,
        )
    }

    /// Keeps the commands for the inner backend in `buf`, in its configured order (no
    /// allocation: `configure` reserved it).
    fn keep_inner(&mut self, commands: &[f64]) {
        self.buf.clear();
        for (&c, &go) in commands.iter().zip(&self.to_inner) {
            if go {
                self.buf.push(c);
            }
        }
    }
}

impl Hardware for Monitored<'_> {
    fn describe(&self) -> &[Resource] {
        &self.resources
    }
    fn configure(&mut self, sensors: &[usize], commands: &[usize]) -> Result<(), HwError> {
        if let Some(&s) = sensors.iter().find(|&&s| s >= self.inner_len) {
            return Err(HwError(format!(
                "`{}` records an output; it is not a sensor",
                self.resources[s].name
            )));
        }
        self.to_inner = commands.iter().map(|&c| c < self.inner_len).collect();
        let inner: Vec<usize> = commands
            .iter()
            .copied()
            .filter(|&c| c < self.inner_len)
            .collect();
        self.buf = Vec::with_capacity(inner.len());
        self.inner.configure(sensors, &inner)
    }
    fn safe_policies(&mut self, policies: &[SafePolicy]) {
        let kept: Vec<SafePolicy> = policies
            .iter()
            .zip(&self.to_inner)
            .filter(|&(_, &go)| go)
            .map(|(p, _)| *p)
            .collect();
        self.inner.safe_policies(&kept);
    }
    fn activate(&mut self) -> Result<(), HwError> {
        self.inner.activate()
    }
    fn read(&mut self, t: f64, values: &mut [f64], fresh: &mut [bool]) -> Result<(), HwError> {
        self.inner.read(t, values, fresh)
    }
    fn write(&mut self, t: f64, commands: &[f64]) -> Result<(), HwError> {
        self.keep_inner(commands);
        self.inner.write(t, &self.buf)
    }
    fn safe_stop(&mut self, commands: &[f64]) {
        self.keep_inner(commands);
        self.inner.safe_stop(&self.buf);
    }
    fn deactivate(&mut self) {
        self.inner.deactivate()
    }
    fn warnings(&self, rate_hz: f64) -> Vec<String> {
        self.inner.warnings(rate_hz)
    }
    fn report(&mut self, text: &str) {
        self.inner.report(text)
    }
    fn status(&self) -> String {
        self.inner.status()
    }
    fn advance(&mut self, dt: f64) {
        self.inner.advance(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PortKind;

    fn out(name: &str) -> PortInfo {
        PortInfo {
            name: name.into(),
            kind: PortKind::Num,
            default: 0.0,
            meta: Default::default(),
        }
    }

    #[test]
    fn only_outputs_no_entry_names_are_monitored() {
        let outs: Vec<PortInfo> = ["torque[0]", "torque[1]", "knee[0]", "knee[1]", "phase", "y"]
            .into_iter()
            .map(out)
            .collect();
        let entries = [
            BindEntry::new("torque[0]", "j0/effort"),
            BindEntry::array("knee", &["j1/position", "j2/position"]),
            BindEntry::new("y", "j3/effort"),
        ];
        // `torque[1]` is a forgotten element (left to the binding's error), `phase` a monitor.
        assert_eq!(unbound_outputs(&outs, &entries), ["phase"]);
        // An unbound output that commands a motor is a binding error, not a monitor.
        let mut motor = out("hip_torque");
        motor.meta.mode = CommandMode::Effort;
        assert!(unbound_outputs(&[motor], &[]).is_empty());
    }

    /// A backend that keeps what it was configured with and sent.
    #[derive(Default)]
    struct Recording {
        resources: Vec<Resource>,
        configured: Vec<usize>,
        written: Vec<Vec<f64>>,
        stopped: Vec<Vec<f64>>,
        policies: Vec<SafePolicy>,
    }

    impl Hardware for Recording {
        fn describe(&self) -> &[Resource] {
            &self.resources
        }
        fn configure(&mut self, _sensors: &[usize], commands: &[usize]) -> Result<(), HwError> {
            self.configured = commands.to_vec();
            Ok(())
        }
        fn safe_policies(&mut self, policies: &[SafePolicy]) {
            self.policies = policies.to_vec();
        }
        fn read(&mut self, _t: f64, _v: &mut [f64], _f: &mut [bool]) -> Result<(), HwError> {
            Ok(())
        }
        fn write(&mut self, _t: f64, commands: &[f64]) -> Result<(), HwError> {
            self.written.push(commands.to_vec());
            Ok(())
        }
        fn safe_stop(&mut self, commands: &[f64]) {
            self.stopped.push(commands.to_vec());
        }
    }

    #[test]
    fn monitored_commands_never_reach_the_backend() {
        let motor = |name: &str| Resource {
            name: name.into(),
            kind: ResourceKind::Command(CommandMode::Effort),
            unit: None,
            limit: None,
        };
        let mut inner = Recording {
            resources: vec![motor("j0/effort"), motor("j1/effort")],
            ..Default::default()
        };
        let (mut hw, entries) = Monitored::new(&mut inner, &["phase".to_string()]);
        assert_eq!(entries[0].port, "phase");
        assert_eq!(hw.describe().len(), 3);
        assert_eq!(hw.describe()[2].name, "monitor/phase");
        // Configured order: j1, the monitor, j0.
        hw.configure(&[], &[1, 2, 0]).unwrap();
        hw.safe_policies(&[SafePolicy::Limp, SafePolicy::Hold, SafePolicy::Limp]);
        hw.write(0.0, &[1.5, 99.0, -2.0]).unwrap();
        hw.safe_stop(&[0.0, 99.0, 0.25]);
        assert!(
            hw.configure(&[2], &[]).is_err(),
            "a monitor is not a sensor"
        );
        drop(hw);
        assert_eq!(inner.configured, [1, 0]);
        assert_eq!(inner.policies, [SafePolicy::Limp, SafePolicy::Limp]);
        assert_eq!(inner.written, [vec![1.5, -2.0]]);
        assert_eq!(inner.stopped, [vec![0.0, 0.25]]);
    }
}
