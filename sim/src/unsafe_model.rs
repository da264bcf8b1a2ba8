//! The one model edit mujoco-rs marks `unsafe`: actuator gain parameters (a plugin actuator may
//! read its own meaning into them). Kept apart so the tidy rule can name this file.

use mujoco_rs::mujoco_c::mjtGain;
use mujoco_rs::prelude::MjModel;

/// Scales the first gain parameter of every actuator with a fixed gain (a motor's force per
/// unit of control, a position servo's stiffness); other gain types keep theirs.
pub(crate) fn scale_gains(m: &mut MjModel, factor: f64) {
    let types: Vec<mjtGain> = m.actuator_gaintype().to_vec();
    // SAFETY: the gain parameters are plain finite numbers MuJoCo reads when it computes
    // actuator forces; only actuators of the built-in fixed gain type are changed (no plugin
    // interprets them), no pointer or index is written, and no data of this model exists yet.
    let gains = unsafe { m.actuator_gainprm_mut() };
    for (a, t) in types.iter().enumerate() {
        if *t == mjtGain::mjGAIN_FIXED {
            gains[a][0] *= factor;
        }
    }
}

/// Sets actuator `a`'s first gain parameter (a position servo's stiffness; the caller has
/// checked that it is a built-in fixed-gain actuator).
pub(crate) fn set_gain(m: &mut MjModel, a: usize, value: f64) {
    // SAFETY: as in `scale_gains`: one finite number of a fixed-gain actuator, before any data
    // of this model exists; no pointer or index is written.
    let gains = unsafe { m.actuator_gainprm_mut() };
    gains[a][0] = value;
}
