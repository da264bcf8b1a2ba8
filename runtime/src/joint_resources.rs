//! The resources of a servo-like joint, shared by the backends that have them (Dynamixel,
//! Zenoh): the sensors `NAME/position` (rad), `NAME/velocity` (rad/s) and `NAME/effort` (N m),
//! and one command, `NAME/goal_<mode>`, four per joint in that order.

use crate::hal::{HwError, Resource, ResourceKind};
use crate::port::CommandMode;

/// Resources per joint.
pub const PER_JOINT: usize = 4;

/// The four resources of joint `name` commanded in `mode`, within `limit`.
pub fn joint_resources(name: &str, mode: CommandMode, limit: Option<(f64, f64)>) -> [Resource; 4] {
    let sensor = |field: &str, unit: &str| Resource {
        name: format!("{name}/{field}"),
        kind: ResourceKind::Sensor,
        unit: Some(unit.into()),
        limit: None,
    };
    let unit = match mode {
        CommandMode::Position => "rad",
        CommandMode::Velocity => "rad/s",
        _ => "N*m",
    };
    [
        sensor("position", "rad"),
        sensor("velocity", "rad/s"),
        sensor("effort", "N*m"),
        Resource {
            name: format!("{name}/goal_{}", mode.name()),
            kind: ResourceKind::Command(mode),
            unit: Some(unit.into()),
            limit,
        },
    ]
}

/// What `configure` was given, as joints.
pub struct Configured {
    /// Each sensor's (joint, field: 0 position, 1 velocity, 2 effort).
    pub sensors: Vec<(usize, usize)>,
    /// Each command's joint.
    pub commands: Vec<usize>,
}

/// [`Configured`] from `configure`'s resource indices; a command bound as a sensor is an error.
pub fn configured(
    resources: &[Resource],
    sensors: &[usize],
    commands: &[usize],
) -> Result<Configured, HwError> {
    let sensors: Vec<(usize, usize)> = sensors
        .iter()
        .map(|&r| (r / PER_JOINT, r % PER_JOINT))
        .collect();
    if let Some(&(k, _)) = sensors.iter().find(|&&(_, f)| f == PER_JOINT - 1) {
        return Err(HwError(format!(
            "`{}` is a command, not a sensor",
            resources[k * PER_JOINT + PER_JOINT - 1].name
        )));
    }
    Ok(Configured {
        sensors,
        commands: commands.iter().map(|&r| r / PER_JOINT).collect(),
    })
}
