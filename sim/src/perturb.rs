//! Perturbations of a compiled robot model, applied in memory before a run (never to the files):
//! the robot's mass, its feet's friction, its actuators' strength, its joints' damping, its
//! initial attitude and height, and a push on the torso during the run. "The robot" is the
//! kinematic tree of the torso (bodies whose root is the torso's root); terrain, fixtures and
//! a treadmill belt are other trees and never change.

use mujoco_rs::mujoco_c::mjtJoint;
use mujoco_rs::prelude::{MjData, MjModel};

/// A push on the torso: a horizontal force along +x (N, negative pushes backwards) from time
/// `at_s` for `duration_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    pub force_n: f64,
    pub at_s: f64,
    pub duration_s: f64,
}

/// Factors (1 = as modelled) and offsets (0 = as modelled) of one run's robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbation {
    /// Every mass and inertia of the robot's bodies.
    pub mass: f64,
    /// The sliding friction of every contact the robot's feet make.
    pub friction: f64,
    /// Every actuator's gain (a servo's stiffness and damping with it) and force range.
    pub strength: f64,
    /// Every joint's damping.
    pub damping: f64,
    /// Initial torso attitude (rad) and height offset (m).
    pub pitch0: f64,
    pub roll0: f64,
    pub height0: f64,
    pub push: Option<Push>,
    /// Model values (a robot file's `[values]`), set before the factors above.
    pub values: Vec<(crate::model_values::Target, f64)>,
}

impl Default for Perturbation {
    fn default() -> Self {
        Perturbation {
            mass: 1.0,
            friction: 1.0,
            strength: 1.0,
            damping: 1.0,
            pitch0: 0.0,
            roll0: 0.0,
            height0: 0.0,
            push: None,
            values: Vec::new(),
        }
    }
}

impl Perturbation {
    /// Whether this changes nothing (the model runs exactly as compiled).
    pub fn is_none(&self) -> bool {
        *self == Perturbation::default()
    }
}

/// Scales the model's parameters (before its data exists). `robot`: the torso's root body;
/// `feet`: the foot geoms.
pub(crate) fn apply_to_model(
    m: &mut MjModel,
    p: &Perturbation,
    robot: usize,
    feet: &[usize],
) -> Result<(), String> {
    for (name, f) in [
        ("mass", p.mass),
        ("friction", p.friction),
        ("strength", p.strength),
        ("damping", p.damping),
    ] {
        if !(f.is_finite() && f > 0.0) {
            return Err(format!(
                "`--model {name}={f}`: a factor must be a positive finite number"
            ));
        }
    }
    crate::model_values::apply(m, &p.values)?;
    let roots: Vec<usize> = m.body_rootid().iter().map(|&r| r as usize).collect();
    let own_body = |b: usize| b != 0 && roots[b] == robot;
    if p.mass != 1.0 {
        let nbody = roots.len();
        for b in (0..nbody).filter(|&b| own_body(b)) {
            m.body_mass_mut()[b] *= p.mass;
            for k in 0..3 {
                m.body_inertia_mut()[b][k] *= p.mass;
            }
        }
    }
    if p.friction != 1.0 {
        // MuJoCo takes a contact's friction from the geom of higher priority (the larger of the
        // two at equal priority): give the feet the highest priority and, as their friction,
        // the factor times what each of their contacts had (the largest terrain friction, if it
        // exceeded the foot's own).
        let bodies: Vec<usize> = m.geom_bodyid().iter().map(|&b| b as usize).collect();
        let (mut top_priority, mut terrain) = (i32::MIN, 0.0f64);
        for (g, &b) in bodies.iter().enumerate() {
            top_priority = top_priority.max(m.geom_priority()[g]);
            if !own_body(b) {
                terrain = terrain.max(m.geom_friction()[g][0]);
            }
        }
        for &g in feet {
            let base = m.geom_friction()[g][0].max(terrain);
            m.geom_friction_mut()[g][0] = p.friction * base;
            m.geom_priority_mut()[g] = top_priority.saturating_add(1);
        }
    }
    if p.damping != 1.0 {
        let dof_bodies: Vec<usize> = m.dof_bodyid().iter().map(|&b| b as usize).collect();
        for (d, &b) in dof_bodies.iter().enumerate() {
            if own_body(b) {
                m.dof_damping_mut()[d] *= p.damping;
            }
        }
    }
    if p.strength != 1.0 {
        let n = m.actuator_forcerange().len();
        for a in 0..n {
            m.actuator_biasprm_mut()[a][1] *= p.strength;
            m.actuator_biasprm_mut()[a][2] *= p.strength;
            m.actuator_forcerange_mut()[a][0] *= p.strength;
            m.actuator_forcerange_mut()[a][1] *= p.strength;
        }
        crate::unsafe_model::scale_gains(m, p.strength);
    }
    Ok(())
}

/// The robot's root joints that carry its attitude and height: a free joint, or a planar
/// robot's slide along z and hinge about y (pitch) or x (roll).
struct RootJoints {
    free: Option<usize>,
    slide_z: Option<usize>,
    hinge_pitch: Option<usize>,
    hinge_roll: Option<usize>,
}

fn root_joints(m: &MjModel, robot: usize) -> RootJoints {
    let mut r = RootJoints {
        free: None,
        slide_z: None,
        hinge_pitch: None,
        hinge_roll: None,
    };
    // The root body and the dof-less chain of bodies a planar robot's root joints sit on.
    let parents: Vec<usize> = m.body_parentid().iter().map(|&p| p as usize).collect();
    for j in 0..m.jnt_type().len() {
        let b = m.jnt_bodyid()[j] as usize;
        // Only joints on the root body or bodies between it and the first real link.
        let mut depth = 0;
        let mut at = b;
        while at != robot && at != 0 && depth < 4 {
            at = parents[at];
            depth += 1;
        }
        if at != robot || depth > 2 {
            continue;
        }
        let axis = m.jnt_axis()[j];
        let along = |k: usize| (axis[k].abs() - 1.0).abs() < 1e-9;
        match m.jnt_type()[j] {
            mjtJoint::mjJNT_FREE => r.free = r.free.or(Some(j)),
            mjtJoint::mjJNT_SLIDE if along(2) => r.slide_z = r.slide_z.or(Some(j)),
            mjtJoint::mjJNT_HINGE if along(1) => r.hinge_pitch = r.hinge_pitch.or(Some(j)),
            mjtJoint::mjJNT_HINGE if along(0) => r.hinge_roll = r.hinge_roll.or(Some(j)),
            _ => {}
        }
    }
    r
}

/// Sets the initial attitude and height offsets into the state (before the first step).
pub(crate) fn apply_to_state(
    d: &mut MjData<Box<MjModel>>,
    p: &Perturbation,
    robot: usize,
) -> Result<(), String> {
    for (name, v) in [
        ("pitch0", p.pitch0),
        ("roll0", p.roll0),
        ("height0", p.height0),
    ] {
        if !v.is_finite() {
            return Err(format!("`--model {name}={v}` is not a finite number"));
        }
    }
    if p.pitch0 == 0.0 && p.roll0 == 0.0 && p.height0 == 0.0 {
        return Ok(());
    }
    let j = root_joints(d.model(), robot);
    let adrs: Vec<usize> = d
        .model()
        .jnt_qposadr()
        .iter()
        .map(|&a| a as usize)
        .collect();
    let adr = |j: usize| adrs[j];
    if let Some(f) = j.free {
        let a = adr(f);
        let q = d.qpos_mut();
        q[a + 2] += p.height0;
        // Turn the body's orientation by roll about x, then pitch about y (world axes).
        // The pinned math: the same start pose on every machine.
        use spinal_runtime::math::{cos, sin};
        let (sr, cr) = (sin(p.roll0 / 2.0), cos(p.roll0 / 2.0));
        let (sp, cp) = (sin(p.pitch0 / 2.0), cos(p.pitch0 / 2.0));
        let turn = quat_mul([cp, 0.0, sp, 0.0], [cr, sr, 0.0, 0.0]);
        let now = [q[a + 3], q[a + 4], q[a + 5], q[a + 6]];
        let new = quat_mul(turn, now);
        q[a + 3..a + 7].copy_from_slice(&new);
        return Ok(());
    }
    // A planar robot: each offset goes to the root joint that carries it.
    for (key, offset, joint, lacks) in [
        (
            "roll0",
            p.roll0,
            j.hinge_roll,
            "cannot roll (no hinge about x at its root)",
        ),
        (
            "pitch0",
            p.pitch0,
            j.hinge_pitch,
            "cannot pitch (no hinge about y at its root)",
        ),
        (
            "height0",
            p.height0,
            j.slide_z,
            "has no slide along z at its root",
        ),
    ] {
        if offset == 0.0 {
            continue;
        }
        let Some(joint) = joint else {
            return Err(format!(
                "`--model {key}`: a planar robot (no free joint at its root) that {lacks}"
            ));
        };
        let a = adr(joint);
        d.qpos_mut()[a] += offset;
    }
    Ok(())
}

fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}
