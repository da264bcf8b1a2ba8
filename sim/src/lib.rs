//! Simulated robots for Spinal. [`MujocoRobot`] is a [`spinal_runtime::hal::Hardware`] over
//! MuJoCo 3.17 in lockstep: the runner reads, steps the circuit, writes, then
//! [`Hardware::advance`](spinal_runtime::hal::Hardware::advance) runs a fixed number of
//! physics steps. [`scene`] puts a robot on a terrain; [`gait`] turns the torso and foot record
//! into the numbers of a run report.
//!
//! Resources, resolved by name once at start-up:
//! * every hinge or slide joint `j`: sensors `j/position`, `j/velocity` (rad, rad/s or m, m/s)
//!   and `j/effort` (the actuator force on the joint); a command `j/effort` (a `motor`
//!   actuator), `j/position` (a `position` actuator) or `j/velocity` (a `velocity` actuator),
//!   limited by the actuator's `ctrlrange`; every named actuator also as `actuator/<name>`
//!   (a voltage-driven `general` actuator only so); `monitor/<port>` for recorded outputs;
//! * every MJCF sensor `s`: `sensor/s` if it has one value; `sensor/s/x|y|z` for three
//!   (force, gyro, accelerometer, ...); `sensor/s/roll|pitch|yaw` for a `framequat`.

pub mod body;
pub mod gait;
pub mod model_values;
mod mujoco;
#[cfg(feature = "render")]
mod overlay;
pub mod perturb;
mod physics;
pub mod physics_thread;
#[cfg(feature = "render")]
pub mod render;
pub mod scene;
pub mod terrain_gen;
mod unsafe_model;
#[cfg(feature = "render")]
pub mod video;
#[cfg(feature = "viewer")]
pub mod viewer;
mod warnings;

pub use body::{BodyProbe, BodySample};
pub use mujoco::{MujocoRobot, SimOptions};
pub use perturb::{Perturbation, Push};
pub use physics_thread::run_supervised;
