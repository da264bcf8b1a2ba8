//! `spinal-zenoh`: `backend = "zenoh"` (docs/hardware.md). A robot's joint states arrive and
//! its commands leave as ROS 2 `sensor_msgs/msg/JointState` in CDR over Eclipse Zenoh, on key
//! expressions laid out as rmw_zenoh lays out topics ([`topics`]), so a ROS 2 system running
//! rmw_zenoh, or any Zenoh program, can be the robot.
//!
//! The CDR codec and the topic map are always built (and tested); the transport itself,
//! `robot::ZenohRobot`, only with the `zenoh` feature, which pulls in the `zenoh` crate
//! (pinned, TCP transport only) and is kept out of the default build.

pub mod cdr;
pub mod topics;

#[cfg(feature = "zenoh")]
pub mod robot;

use std::time::Duration;

use spinal_runtime::CommandMode;
use spinal_runtime::hal::Resource;

/// One joint of the robot, as the binding manifest declares it.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The joint's name in the JointState messages.
    pub name: String,
    /// Which field of the command message carries its command.
    pub mode: CommandMode,
    pub limit: Option<(f64, f64)>,
}

#[derive(Clone, Debug)]
pub struct Options {
    /// `peer` or `client`.
    pub mode: String,
    pub connect: Vec<String>,
    pub listen: Vec<String>,
    /// ROS_DOMAIN_ID.
    pub domain: u32,
    pub namespace: String,
    pub state_topic: String,
    pub command_topic: String,
    pub diagnostics_topic: String,
    /// How long a tick waits for a new state sample.
    pub timeout: Duration,
    /// How long activation waits for the robot's first state sample.
    pub wait_for_robot: Duration,
}

/// Four resources per joint: the sensors `NAME/position`, `NAME/velocity`, `NAME/effort` and
/// the command `NAME/goal_<mode>`.
pub fn resources(joints: &[Joint]) -> Vec<Resource> {
    joints
        .iter()
        .flat_map(|j| spinal_runtime::joint_resources::joint_resources(&j.name, j.mode, j.limit))
        .collect()
}

/// What a manifest may get wrong, said before anything is opened.
pub fn check(opts: &Options, joints: &[Joint]) -> Result<(), String> {
    if !matches!(opts.mode.as_str(), "peer" | "client") {
        return Err(format!("`mode` is `peer` or `client`, not `{}`", opts.mode));
    }
    if opts.connect.is_empty() && opts.listen.is_empty() {
        return Err(
            "give `connect` or `listen` endpoints (e.g. connect = [\"tcp/127.0.0.1:7447\"])".into(),
        );
    }
    for e in opts.connect.iter().chain(&opts.listen) {
        let allowed = |c: char| c.is_ascii_alphanumeric() || ".:-_[]%".contains(c);
        if !e.starts_with("tcp/") || !e["tcp/".len().min(e.len())..].chars().all(allowed) {
            return Err(format!(
                "endpoint `{e}`: this build speaks TCP only (`tcp/HOST:PORT`)"
            ));
        }
    }
    if opts.domain > 232 {
        return Err(format!(
            "`domain` {} is not a ROS domain ID (0..=232)",
            opts.domain
        ));
    }
    topics::check_name("namespace", &opts.namespace)?;
    for (what, t) in [
        ("state topic", &opts.state_topic),
        ("command topic", &opts.command_topic),
        ("diagnostics topic", &opts.diagnostics_topic),
    ] {
        topics::check_name(what, t)?;
    }
    if joints.is_empty() {
        return Err("the robot needs at least one `[[zenoh.joint]]`".into());
    }
    for (k, j) in joints.iter().enumerate() {
        if j.name.is_empty() || j.name.contains('/') {
            return Err(format!(
                "a joint name must be non-empty and have no `/`, not `{}`",
                j.name
            ));
        }
        if joints[..k].iter().any(|o| o.name == j.name) {
            return Err(format!("two joints are named `{}`", j.name));
        }
        if j.mode == CommandMode::None {
            return Err(format!(
                "joint `{}`: its command is position, velocity or effort",
                j.name
            ));
        }
        if let Some((lo, hi)) = j.limit
            && !(lo.is_finite() && hi.is_finite() && lo < hi)
        {
            return Err(format!(
                "joint `{}`: `limit` must be two finite numbers [lo, hi] with lo < hi",
                j.name
            ));
        }
    }
    Ok(())
}
