//! The `[zenoh]` table of a binding manifest (`backend = "zenoh"`, docs/hardware.md): how to
//! reach the robot (endpoints, peer or client), its ROS domain, namespace and topics, the tick's
//! wait for a state sample, and one `[[zenoh.joint]]` per joint (name, command mode, limit).

use std::time::Duration;

use serde::Deserialize;
use spinal_runtime::CommandMode;
use spinal_runtime::hal::Hardware;
use spinal_zenoh::{Joint, Options};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZenohOptions {
    #[serde(default = "peer")]
    pub mode: String,
    #[serde(default)]
    pub connect: Vec<String>,
    #[serde(default)]
    pub listen: Vec<String>,
    #[serde(default)]
    pub domain: u32,
    #[serde(default)]
    pub namespace: String,
    #[serde(default = "joint_states")]
    pub state_topic: String,
    #[serde(default = "joint_commands")]
    pub command_topic: String,
    #[serde(default = "diagnostics")]
    pub diagnostics_topic: String,
    #[serde(default = "timeout_us")]
    pub timeout_us: u64,
    #[serde(default = "two")]
    pub wait_for_robot_s: f64,
    #[serde(default)]
    pub joint: Vec<JointLine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLine {
    pub name: String,
    /// `position`, `velocity` or `effort`: the field of the command message.
    pub command: String,
    pub limit: Option<[f64; 2]>,
}

fn peer() -> String {
    "peer".into()
}
fn joint_states() -> String {
    "joint_states".into()
}
fn joint_commands() -> String {
    "joint_commands".into()
}
fn diagnostics() -> String {
    "spinal/diagnostics".into()
}
fn timeout_us() -> u64 {
    900
}
fn two() -> f64 {
    2.0
}

impl ZenohOptions {
    pub fn parts(&self) -> Result<(Options, Vec<Joint>), String> {
        let joints = self
            .joint
            .iter()
            .map(|j| {
                let mode = CommandMode::parse(&j.command).ok_or_else(|| {
                    format!(
                        "joint `{}`: unknown command `{}` (position, velocity, effort)",
                        j.name, j.command
                    )
                })?;
                Ok(Joint {
                    name: j.name.clone(),
                    mode,
                    limit: j.limit.map(|[a, b]| (a, b)),
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        if !(1..=10_000_000).contains(&self.timeout_us) {
            return Err("`timeout_us` must be between 1 and 10000000".into());
        }
        if !(self.wait_for_robot_s.is_finite()
            && self.wait_for_robot_s > 0.0
            && self.wait_for_robot_s <= 600.0)
        {
            return Err("`wait_for_robot_s` must be between 0 and 600 seconds".into());
        }
        let opts = Options {
            mode: self.mode.clone(),
            connect: self.connect.clone(),
            listen: self.listen.clone(),
            domain: self.domain,
            namespace: self.namespace.clone(),
            state_topic: self.state_topic.clone(),
            command_topic: self.command_topic.clone(),
            diagnostics_topic: self.diagnostics_topic.clone(),
            timeout: Duration::from_micros(self.timeout_us),
            wait_for_robot: Duration::from_secs_f64(self.wait_for_robot_s),
        };
        spinal_zenoh::check(&opts, &joints)?;
        Ok((opts, joints))
    }

    /// The backend, if this `spinal` was built with it.
    pub fn open(&self) -> Result<Box<dyn Hardware>, String> {
        let (opts, joints) = self.parts().map_err(|e| format!("[zenoh]: {e}"))?;
        open(opts, joints)
    }
}

#[cfg(feature = "zenoh")]
fn open(opts: Options, joints: Vec<Joint>) -> Result<Box<dyn Hardware>, String> {
    Ok(Box::new(
        spinal_zenoh::robot::ZenohRobot::open(opts, joints).map_err(|e| e.0)?,
    ))
}

#[cfg(not(feature = "zenoh"))]
fn open(_opts: Options, _joints: Vec<Joint>) -> Result<Box<dyn Hardware>, String> {
    Err("this `spinal` was built without the Zenoh transport: build it with `cargo build --release -p spinal-cli --features zenoh` (docs/hardware.md)".into())
}
