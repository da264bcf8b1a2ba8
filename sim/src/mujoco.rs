//! The MuJoCo backend: a compiled scene, its resources, and lockstep stepping with instability
//! detection. MuJoCo's own answer to an unstable simulation is a warning and a silent reset of
//! the state; here any new warning, or a non-finite position or velocity, is a hardware fault
//! that the runner latches (safe state), and the simulation stops advancing.

use mujoco_rs::mujoco_c::{
    _mjtObjBase as MjtObj, mjtBias, mjtJoint, mjtSensor, mjtTrn, mjtWarning,
};
use mujoco_rs::prelude::{MjData, MjModel};
use spinal_runtime::CommandMode;
use spinal_runtime::hal::{Hardware, HwError, Resource, ResourceKind};

use crate::body::{BodyProbe, BodySample};
use crate::physics::{Job, Mail, Physics};
use crate::physics_thread::Supervised;

/// How a scene is run and observed.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Physics time step (s); replaces the MJCF's `timestep`.
    pub physics_dt: f64,
    /// Physics steps per controller tick.
    pub steps_per_tick: u32,
    /// The body whose pose the report follows.
    pub torso: String,
    /// Foot geoms, in report order.
    pub feet: Vec<String>,
    /// Changes to the robot for this run (mass, friction, ...; default: none).
    pub perturbation: crate::Perturbation,
    /// A joint whose oscillation gives the stepping rate (`None`: contacts only).
    pub rhythm_joint: Option<String>,
    /// Start from this MJCF keyframe (`<key name=…>`: its qpos, qvel, act and ctrl) instead of
    /// qpos0; the start-pose perturbations (pitch0, roll0, height0) apply after it.
    pub start_key: Option<String>,
    /// Step the physics on a supervised thread of its own (the default), so that a MuJoCo
    /// error is a fault of this robot. Off: on the caller's thread, which must then be one that
    /// [`crate::run_supervised`] started (a MuJoCo error elsewhere ends the process).
    pub physics_thread: bool,
}

/// Where a resource's value comes from, or where a command goes.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Source {
    Qpos(usize),
    Qvel(usize),
    /// Actuator force on a joint's degree of freedom.
    Qfrc(usize),
    Sensor(usize),
    /// A `framequat` sensor at this address, as roll (0), pitch (1) or yaw (2).
    Quat(usize, usize),
    Ctrl(usize),
    /// An output that is recorded but drives nothing ([`MujocoRobot::add_monitor`]).
    Monitor,
    /// An input held at a value for the whole run ([`MujocoRobot::add_constant`]).
    Constant(f64),
}

/// A simulated robot. Until [`Hardware::activate`] its physics is here (names are resolved,
/// commands fixed, geometry checked); from then on it is owned by a supervised thread
/// ([`crate::physics_thread`]) that steps it once per tick and hands back what the sensors and
/// the report need, so that a MuJoCo error becomes a fault of this robot, not the end of the
/// process.
pub struct MujocoRobot {
    resources: Vec<Resource>,
    sources: Vec<Source>,
    probe: BodyProbe,
    planar: bool,
    stage: Stage,
    /// What goes to the physics thread (commands) and comes back (sensors, body, fault).
    mail: Mail,
    own_thread: bool,
    fault: Option<String>,
    /// Simulated time and physics steps after the last tick that finished.
    time: f64,
    physics_steps: u64,
}

enum Stage {
    /// Not started: the physics is here.
    Ready(Box<Physics>),
    /// Stepping on its thread.
    Running(Supervised<Mail>),
    /// Stepping on the caller's thread ([`SimOptions::physics_thread`] off).
    Inline(Box<Physics>),
    /// The physics thread did not start (the reason is the fault).
    Gone,
}

fn name_of(model: &MjModel, ty: MjtObj, id: usize) -> Option<String> {
    model.id_to_name(ty, id).map(str::to_string)
}

impl MujocoRobot {
    /// Compiles `xml` (a whole scene) and resolves every name once.
    pub fn new(xml: &str, opts: &SimOptions) -> Result<MujocoRobot, String> {
        if !(opts.physics_dt.is_finite() && opts.physics_dt > 0.0) || opts.steps_per_tick == 0 {
            return Err(
                "the physics step must be positive, with at least one step per tick".into(),
            );
        }
        crate::warnings::install();
        let mut model = MjModel::from_xml_string(xml).map_err(|e| format!("MuJoCo: {e}"))?;
        model.opt_mut().timestep = opts.physics_dt;
        let mut model = Box::new(model);
        let torso_body = model
            .name_to_id(MjtObj::mjOBJ_BODY, &opts.torso)
            .ok_or_else(|| {
                format!(
                    "the model has no body `{}` (the robot file's `torso`)",
                    opts.torso
                )
            })?;
        if torso_body == 0 {
            return Err(
                "the robot file's `torso` must be a body of the robot, not the world".into(),
            );
        }
        let mut foot_geoms = Vec::new();
        for f in &opts.feet {
            let g = model
                .name_to_id(MjtObj::mjOBJ_GEOM, f)
                .ok_or_else(|| format!("the model has no geom `{f}` (a foot in the robot file)"))?;
            foot_geoms.push(g);
        }
        let rhythm = match &opts.rhythm_joint {
            None => None,
            Some(j) => {
                let id = model.name_to_id(MjtObj::mjOBJ_JOINT, j).ok_or_else(|| {
                    format!("the model has no joint `{j}` (the robot file's `rhythm_joint`)")
                })?;
                Some(model.jnt_qposadr()[id] as usize)
            }
        };
        let robot = model.body_rootid()[torso_body] as usize;
        let p = &opts.perturbation;
        crate::perturb::apply_to_model(&mut model, p, robot, &foot_geoms)?;
        let (resources, sources) = describe(&model)?;
        let mut data = MjData::try_new(model).map_err(|e| format!("MuJoCo: {e}"))?;
        if p.mass != 1.0 {
            // Masses changed: the constants MuJoCo derives from them (subtree masses, inverse
            // weights at qpos0). Before the start pose is perturbed: `mj_setConst` leaves the
            // data at qpos0. (On this thread: a trial's is supervised, a single run's is not.)
            data.set_const();
        }
        if let Some(key) = &opts.start_key {
            let k = data
                .model()
                .name_to_id(MjtObj::mjOBJ_KEY, key)
                .ok_or_else(|| {
                    format!("the model has no keyframe `{key}` (the robot file's `start`)")
                })?;
            data.reset_keyframe(k)
                .map_err(|e| format!("keyframe `{key}`: {e}"))?;
        }
        crate::perturb::apply_to_state(&mut data, p, robot)?;
        if let Some(push) = p.push
            && !(push.force_n.is_finite()
                && push.at_s.is_finite()
                && push.at_s >= 0.0
                && push.duration_s.is_finite()
                && push.duration_s > 0.0)
        {
            return Err(format!(
                "`--model push`: force, time and duration must be finite, the time >= 0 and the duration > 0 ({push:?})"
            ));
        }
        let planar = is_planar(data.model(), torso_body);
        Ok(MujocoRobot {
            resources,
            sources,
            probe: BodyProbe::default(),
            planar,
            stage: Stage::Ready(Box::new(Physics {
                data,
                sensors: Vec::new(),
                commands: Vec::new(),
                steps_per_tick: opts.steps_per_tick,
                torso_body,
                foot_geoms,
                sample: BodySample::default(),
                warnings: [0; mjtWarning::mjNWARNING as usize],
                fault: None,
                physics_steps: 0,
                fixed: Vec::new(),
                push: p.push,
                rhythm,
            })),
            mail: Mail::default(),
            own_thread: opts.physics_thread,
            fault: None,
            time: 0.0,
            physics_steps: 0,
        })
    }

    /// The physics before the run starts.
    fn ready(&mut self, what: &str) -> Result<&mut Physics, String> {
        match &mut self.stage {
            Stage::Ready(p) => Ok(p),
            _ => Err(format!("{what}: the simulation has started already")),
        }
    }

    /// Offers `monitor/<port>`: a command that goes nowhere, for an output that is only
    /// recorded. Returns the resource name.
    pub fn add_monitor(&mut self, port: &str) -> String {
        let name = format!("monitor/{port}");
        self.resources.push(Resource {
            name: name.clone(),
            kind: ResourceKind::Command(CommandMode::None),
            unit: None,
            limit: None,
        });
        self.sources.push(Source::Monitor);
        name
    }

    /// A sensor that reads `value` on every tick, for input `port` the robot file does not
    /// bind (`spinal sim --input PORT=VALUE`); returns its resource name.
    pub fn add_constant(&mut self, port: &str, value: f64) -> String {
        let name = format!("constant/{port}");
        self.resources.push(Resource {
            name: name.clone(),
            kind: ResourceKind::Sensor,
            unit: None,
            limit: None,
        });
        self.sources.push(Source::Constant(value));
        name
    }

    /// Holds the command `resource` at `value` for the whole run (the robot file's `[fixed]`),
    /// inside the actuator's limit. A fixed command cannot also be bound to a port. Returns
    /// whether it replaced a value fixed earlier for the same actuator (under either name).
    pub fn fix(&mut self, resource: &str, value: f64) -> Result<bool, String> {
        let found = self
            .resources
            .iter()
            .zip(&self.sources)
            .find(|(r, _)| r.name == resource && r.kind != ResourceKind::Sensor);
        let Some((r, &Source::Ctrl(a))) = found else {
            let names: Vec<&str> = self
                .resources
                .iter()
                .filter(|r| r.kind != ResourceKind::Sensor && !r.name.starts_with("monitor/"))
                .map(|r| r.name.as_str())
                .collect();
            return Err(format!(
                "fixed command `{resource}`: no such command; commands: {}",
                names.join(", ")
            ));
        };
        if !value.is_finite() || r.limit.is_some_and(|(lo, hi)| value < lo || value > hi) {
            let (lo, hi) = r.limit.unwrap_or((f64::NAN, f64::NAN));
            return Err(format!(
                "fixed command `{resource}` = {value}: outside its limit {lo}..{hi}"
            ));
        }
        let fixed = &mut self.ready("a fixed command")?.fixed;
        let before = fixed.len();
        fixed.retain(|&(b, _)| b != a);
        let replaced = fixed.len() < before;
        fixed.push((a, value));
        Ok(replaced)
    }

    /// Forward kinematics only (no dynamics, no time passes): with the named hinge or slide
    /// joints at `angles` (the others where they are), the centre of `geom` in the frame of
    /// `body`. For checking a model against the geometry its controller was fitted to. The
    /// robot's joint positions are restored afterwards (a run can follow).
    pub fn geom_in_body(
        &mut self,
        angles: &[(&str, f64)],
        geom: &str,
        body: &str,
    ) -> Result<[f64; 3], String> {
        let physics = self.ready("checking the geometry")?;
        let m = physics.data.model();
        let find = |ty: MjtObj, name: &str, what: &str| {
            if name.contains('\0') {
                return Err(format!("a {what} name cannot contain NUL: {name:?}"));
            }
            m.name_to_id(ty, name)
                .ok_or_else(|| format!("the model has no {what} `{name}`"))
        };
        let g = find(MjtObj::mjOBJ_GEOM, geom, "geom")?;
        let b = find(MjtObj::mjOBJ_BODY, body, "body")?;
        let mut at = Vec::with_capacity(angles.len());
        for &(joint, q) in angles {
            if !q.is_finite() {
                return Err(format!("joint `{joint}`: the angle {q} is not finite"));
            }
            let j = find(MjtObj::mjOBJ_JOINT, joint, "joint")?;
            let ty = m.jnt_type()[j];
            if ty != mjtJoint::mjJNT_HINGE && ty != mjtJoint::mjJNT_SLIDE {
                return Err(format!("joint `{joint}` is not a hinge or a slide"));
            }
            at.push((m.jnt_qposadr()[j] as usize, q));
        }
        let saved = physics.data.qpos().to_vec();
        let qpos = physics.data.qpos_mut();
        for (a, q) in at {
            qpos[a] = q;
        }
        physics.data.kinematics();
        let d = &physics.data;
        let (p, o, r) = (d.geom_xpos()[g], d.xpos()[b], d.xmat()[b]);
        let v = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
        // xmat is row-major body-to-world; its transpose maps world to body.
        let local = std::array::from_fn(|k| r[k] * v[0] + r[3 + k] * v[1] + r[6 + k] * v[2]);
        physics.data.qpos_mut().copy_from_slice(&saved);
        physics.data.kinematics();
        Ok(local)
    }

    /// Whether the robot is planar: no free joint in its kinematic tree (it can have neither roll
    /// nor yaw unless hinges give them).
    pub fn is_planar(&self) -> bool {
        self.planar
    }

    /// The body's state after each tick, readable while a runner drives this robot.
    pub fn probe(&self) -> BodyProbe {
        self.probe.clone()
    }
}

fn is_planar(m: &MjModel, torso_body: usize) -> bool {
    let robot = m.body_rootid()[torso_body];
    (0..m.jnt_type().len()).all(|j| {
        let b = m.jnt_bodyid()[j] as usize;
        m.jnt_type()[j] != mjtJoint::mjJNT_FREE || m.body_rootid()[b] != robot
    })
}

/// The command interface of actuator `a`: a `motor` (no bias) takes an effort, a `position`
/// servo (bias `-kp * length`, gain `kp`) a position, a `velocity` servo (bias `-kv *
/// velocity`, gain `kv`) a velocity; anything else (a DC-motor model driven by a voltage, say)
/// a command of its own (`CommandMode::None`).
fn actuator_mode(m: &MjModel, a: usize, hinge: bool) -> (CommandMode, &'static str) {
    let gain = m.actuator_gainprm()[a][0];
    let bias = m.actuator_biasprm()[a];
    let pick = |r: &'static str, s: &'static str| if hinge { r } else { s };
    match m.actuator_biastype()[a] {
        mjtBias::mjBIAS_NONE => (CommandMode::Effort, pick("N*m", "N")),
        mjtBias::mjBIAS_AFFINE if bias[1] != 0.0 && bias[1] == -gain && bias[2] <= 0.0 => {
            (CommandMode::Position, pick("rad", "m"))
        }
        mjtBias::mjBIAS_AFFINE if bias[1] == 0.0 && bias[2] != 0.0 && bias[2] == -gain => {
            (CommandMode::Velocity, pick("rad/s", "m/s"))
        }
        _ => (CommandMode::None, "1"),
    }
}

/// The resources being described, each with its source.
#[derive(Default)]
struct Table {
    res: Vec<Resource>,
    src: Vec<Source>,
}

impl Table {
    fn sensor(&mut self, name: String, unit: &str, s: Source) {
        self.res.push(Resource {
            name,
            kind: ResourceKind::Sensor,
            unit: Some(unit.to_string()),
            limit: None,
        });
        self.src.push(s);
    }

    fn command(
        &mut self,
        name: String,
        mode: CommandMode,
        unit: Option<String>,
        limit: Option<(f64, f64)>,
        a: usize,
    ) {
        self.res.push(Resource {
            name,
            kind: ResourceKind::Command(mode),
            unit,
            limit,
        });
        self.src.push(Source::Ctrl(a));
    }
}

/// Every resource of a compiled model, with where its value lives.
fn describe(m: &MjModel) -> Result<(Vec<Resource>, Vec<Source>), String> {
    let mut t = Table::default();
    let types = m.jnt_type();
    for (j, ty) in types.iter().enumerate() {
        let (pos_unit, vel_unit, frc_unit) = match ty {
            mjtJoint::mjJNT_HINGE => ("rad", "rad/s", "N*m"),
            mjtJoint::mjJNT_SLIDE => ("m", "m/s", "N"),
            _ => continue,
        };
        let Some(name) = name_of(m, MjtObj::mjOBJ_JOINT, j) else {
            continue;
        };
        let (qa, va) = (m.jnt_qposadr()[j] as usize, m.jnt_dofadr()[j] as usize);
        t.sensor(format!("{name}/position"), pos_unit, Source::Qpos(qa));
        t.sensor(format!("{name}/velocity"), vel_unit, Source::Qvel(va));
        t.sensor(format!("{name}/effort"), frc_unit, Source::Qfrc(va));
    }
    let trn = m.actuator_trntype();
    for (a, tr) in trn.iter().enumerate() {
        let joint = (*tr == mjtTrn::mjTRN_JOINT)
            .then(|| m.actuator_trnid()[a][0] as usize)
            .and_then(|j| Some((j, name_of(m, MjtObj::mjOBJ_JOINT, j)?)));
        let hinge = joint
            .as_ref()
            .is_some_and(|(j, _)| types[*j] == mjtJoint::mjJNT_HINGE);
        let (mode, unit) = actuator_mode(m, a, hinge);
        let limit = m.actuator_ctrllimited()[a].then(|| {
            let r = m.actuator_ctrlrange()[a];
            (r[0], r[1])
        });
        let unit = if joint.is_some() { unit } else { "1" };
        if let Some(name) = name_of(m, MjtObj::mjOBJ_ACTUATOR, a) {
            let u = if mode == CommandMode::None {
                None
            } else {
                Some(unit.to_string())
            };
            t.command(format!("actuator/{name}"), mode, u, limit, a);
        }
        let iface = match mode {
            CommandMode::Effort => "effort",
            CommandMode::Position => "position",
            CommandMode::Velocity => "velocity",
            CommandMode::None => continue,
        };
        if let Some((_, joint)) = joint {
            let name = format!("{joint}/{iface}");
            t.command(name, mode, Some(unit.to_string()), limit, a);
        }
    }
    let stypes = m.sensor_type();
    for (s, &ty) in stypes.iter().enumerate() {
        let Some(name) = name_of(m, MjtObj::mjOBJ_SENSOR, s) else {
            continue;
        };
        let adr = m.sensor_adr()[s] as usize;
        let dim = m.sensor_dim()[s] as usize;
        use mjtSensor::*;
        let unit = match ty {
            mjSENS_TOUCH | mjSENS_FORCE => "N",
            mjSENS_TORQUE => "N*m",
            mjSENS_GYRO | mjSENS_FRAMEANGVEL => "rad/s",
            mjSENS_ACCELEROMETER | mjSENS_FRAMELINACC => "m/s^2",
            mjSENS_VELOCIMETER | mjSENS_FRAMELINVEL => "m/s",
            mjSENS_RANGEFINDER | mjSENS_FRAMEPOS => "m",
            mjSENS_JOINTPOS | mjSENS_FRAMEQUAT => "rad",
            mjSENS_JOINTVEL => "rad/s",
            _ => "1",
        };
        if ty == mjSENS_FRAMEQUAT {
            for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
                t.sensor(format!("sensor/{name}/{axis}"), unit, Source::Quat(adr, k));
            }
        } else if dim == 1 {
            t.sensor(format!("sensor/{name}"), unit, Source::Sensor(adr));
        } else if dim == 3 {
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                t.sensor(
                    format!("sensor/{name}/{axis}"),
                    unit,
                    Source::Sensor(adr + k),
                );
            }
            if ty == mjSENS_GYRO {
                // A rate gyro's axes by what they measure (in the sensor site's frame).
                for (k, axis) in ["roll_rate", "pitch_rate", "yaw_rate"].iter().enumerate() {
                    t.sensor(
                        format!("sensor/{name}/{axis}"),
                        unit,
                        Source::Sensor(adr + k),
                    );
                }
            }
        } else {
            for k in 0..dim {
                t.sensor(format!("sensor/{name}/{k}"), unit, Source::Sensor(adr + k));
            }
        }
    }
    Ok((t.res, t.src))
}

impl MujocoRobot {
    /// Runs `job` on the physics thread and takes in what it hands back.
    fn call(&mut self, job: Job) {
        self.mail.job = job;
        let done = match &mut self.stage {
            Stage::Running(physics) => physics.call(&mut self.mail),
            Stage::Inline(physics) => {
                physics.serve(&mut self.mail);
                Ok(())
            }
            _ => return,
        };
        match done {
            Ok(()) => {
                self.probe.set(&self.mail.sample);
                self.time = self.mail.time;
                self.physics_steps = self.mail.physics_steps;
                if self.fault.is_none() {
                    self.fault.clone_from(&self.mail.fault);
                }
            }
            Err(why) => {
                self.fault = Some(format!(
                    "MuJoCo stopped the simulation: {why} (in the physics steps after t = {:.4} s; \
                     a model's `<size memory=...>` that is too small is the usual cause)",
                    self.time
                ));
            }
        }
    }
}

impl Hardware for MujocoRobot {
    fn describe(&self) -> &[Resource] {
        &self.resources
    }

    fn configure(&mut self, sensors: &[usize], commands: &[usize]) -> Result<(), HwError> {
        let sources = &self.sources;
        let resources = &self.resources;
        let Stage::Ready(physics) = &mut self.stage else {
            return Err(HwError("the simulation has started already".into()));
        };
        physics.sensors = sensors.iter().map(|&r| sources[r]).collect();
        physics.commands = Vec::with_capacity(commands.len());
        for &r in commands {
            match sources[r] {
                Source::Ctrl(a) if physics.fixed.iter().any(|&(b, _)| b == a) => {
                    return Err(HwError(format!(
                        "`{}` is held by a fixed command (`[fixed]` or `--fixed`); it cannot also \
                         be bound",
                        resources[r].name
                    )));
                }
                Source::Ctrl(a) if physics.commands.contains(&Some(a)) => {
                    // The same actuator under its two names (`j/effort` and `actuator/<name>`).
                    let other = commands
                        .iter()
                        .find(|&&o| matches!(sources[o], Source::Ctrl(b) if b == a))
                        .map_or("", |&o| resources[o].name.as_str());
                    return Err(HwError(format!(
                        "`{}` and `{other}` are the same actuator: bind it to one output only",
                        resources[r].name
                    )));
                }
                Source::Ctrl(a) => physics.commands.push(Some(a)),
                Source::Monitor => physics.commands.push(None),
                _ => {
                    return Err(HwError(format!(
                        "`{}` is a sensor, not a command",
                        resources[r].name
                    )));
                }
            }
        }
        // The commands start as the model's controls (what a sensor of a command reads).
        self.mail.commands = physics
            .commands
            .iter()
            .map(|a| a.map_or(f64::NAN, |a| physics.data.ctrl()[a]))
            .collect();
        Ok(())
    }

    fn activate(&mut self) -> Result<(), HwError> {
        let Stage::Ready(_) = &self.stage else {
            return Err(HwError("the simulation has started already".into()));
        };
        let Stage::Ready(mut physics) = std::mem::replace(&mut self.stage, Stage::Gone) else {
            unreachable!("checked above")
        };
        if self.own_thread {
            let worker =
                Supervised::spawn("spinal-physics", move |mail: &mut Mail| physics.serve(mail))
                    .map_err(|e| HwError(format!("cannot start the physics thread: {e}")))?;
            self.stage = Stage::Running(worker);
        } else {
            self.stage = Stage::Inline(physics);
        }
        self.call(Job::Activate);
        Ok(())
    }

    fn read(&mut self, _t: f64, values: &mut [f64], fresh: &mut [bool]) -> Result<(), HwError> {
        if let Some(f) = &self.fault {
            return Err(HwError(f.clone()));
        }
        values.copy_from_slice(&self.mail.sensors[..values.len()]);
        fresh.iter_mut().for_each(|f| *f = true);
        Ok(())
    }

    fn write(&mut self, _t: f64, commands: &[f64]) -> Result<(), HwError> {
        // Sent to the physics with the next tick's steps.
        self.mail.commands.clear();
        self.mail.commands.extend_from_slice(commands);
        Ok(())
    }

    fn safe_stop(&mut self, commands: &[f64]) {
        let _ = self.write(0.0, commands);
    }

    fn status(&self) -> String {
        format!(
            "MuJoCo {} physics steps, t = {:.3} s",
            self.physics_steps, self.time
        )
    }

    fn advance(&mut self, _dt: f64) {
        if self.fault.is_none() {
            self.call(Job::Tick);
        }
    }
}
