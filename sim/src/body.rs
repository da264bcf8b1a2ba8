//! What the simulator knows about the body that the controller does not: the torso's pose and
//! which feet touch the ground, sampled after every controller tick for the report and record.

use std::cell::RefCell;
use std::rc::Rc;

/// The body after a tick's physics steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BodySample {
    /// Simulated time (s).
    pub t: f64,
    /// Torso position (m), world frame.
    pub pos: [f64; 3],
    /// Torso roll, pitch, yaw (rad; Z-Y-X Euler angles of the world orientation).
    pub rpy: [f64; 3],
    /// Per foot (in the robot file's order): touched the terrain during the tick's physics steps (the world's geoms or a body
    /// outside the robot, such as a treadmill belt).
    pub contact: Vec<bool>,
    /// Per foot (the robot file's order): the centre of the foot geom (m), world frame, after the
    /// tick's physics steps.
    pub feet: Vec<[f64; 3]>,
    /// A torso geom touches the terrain (anything outside the robot's kinematic tree).
    pub torso_contact: bool,
    /// The angle of the robot file's `rhythm_joint` (rad or m), if it names one: the gait's
    /// stepping rate is measured from its oscillation.
    pub rhythm: Option<f64>,
    /// Every joint position of the model (MuJoCo's `qpos`): the pose a picture is drawn in.
    pub qpos: Vec<f64>,
    /// Every joint velocity of the model (MuJoCo's `qvel`).
    pub qvel: Vec<f64>,
    /// The torso's velocity (m/s, world frame): its displacement over the last tick divided by
    /// the tick's duration (0 in the initial state).
    pub vel: [f64; 3],
}

/// A shared view of the latest [`BodySample`], readable while the runner owns the robot.
#[derive(Clone, Debug, Default)]
pub struct BodyProbe(Rc<RefCell<BodySample>>);

impl BodyProbe {
    pub fn get(&self) -> BodySample {
        self.0.borrow().clone()
    }
    pub(crate) fn set(&self, s: &BodySample) {
        self.0.borrow_mut().clone_from(s);
    }
}

/// Roll, pitch, yaw of a unit quaternion `[w, x, y, z]` (Z-Y-X convention).
pub fn quat_to_rpy(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let roll = f64::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let s = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0);
    let pitch = s.asin();
    let yaw = f64::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}
