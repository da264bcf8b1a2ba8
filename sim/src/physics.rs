//! The simulation a [`crate::MujocoRobot`] runs: MuJoCo's model and data and what stepping them
//! needs, owned by the physics thread once the run starts ([`crate::physics_thread`]). Once per
//! call it applies the commands, runs a tick's physics steps with instability detection, and
//! hands back the sensors' values, the body and any fault ([`Mail`]).

use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::{MjData, MjModel};

use crate::body::{BodySample, quat_to_rpy};
use crate::mujoco::Source;

/// What is exchanged with the physics thread once per call.
#[derive(Default)]
pub(crate) struct Mail {
    pub(crate) job: Job,
    /// The commands as last written, one per configured command.
    pub(crate) commands: Vec<f64>,
    /// The configured sensors' values after the job.
    pub(crate) sensors: Vec<f64>,
    /// The body after the job (contacts: during its physics steps).
    pub(crate) sample: BodySample,
    /// Why the physics stopped advancing (a warning, a non-finite state), if it did.
    pub(crate) fault: Option<String>,
    pub(crate) time: f64,
    pub(crate) physics_steps: u64,
}

#[derive(Clone, Copy, Default, PartialEq)]
pub(crate) enum Job {
    /// The initial state's sensors and contacts.
    Activate,
    /// One controller tick: the commands, then the tick's physics steps.
    #[default]
    Tick,
}

/// The simulation itself: MuJoCo's model and data and what the stepping needs.
pub(crate) struct Physics {
    // `data` holds the model (boxed, so its address is stable).
    pub(crate) data: MjData<Box<MjModel>>,
    pub(crate) sensors: Vec<Source>,
    /// Per configured command: the control it sets (`None`: a monitor).
    pub(crate) commands: Vec<Option<usize>>,
    pub(crate) steps_per_tick: u32,
    pub(crate) torso_body: usize,
    pub(crate) foot_geoms: Vec<usize>,
    pub(crate) sample: BodySample,
    pub(crate) warnings: [i32; mjtWarning::mjNWARNING as usize],
    pub(crate) fault: Option<String>,
    pub(crate) physics_steps: u64,
    /// Controls held at a value the circuit does not drive (a treadmill's belt speed).
    pub(crate) fixed: Vec<(usize, f64)>,
    pub(crate) push: Option<crate::Push>,
    /// `qpos` address of the rhythm joint.
    pub(crate) rhythm: Option<usize>,
}

impl Physics {
    fn value(&self, s: Source) -> f64 {
        let d = &self.data;
        match s {
            Source::Qpos(i) => d.qpos()[i],
            Source::Qvel(i) => d.qvel()[i],
            Source::Qfrc(i) => d.qfrc_actuator()[i],
            Source::Sensor(i) => d.sensordata()[i],
            Source::Quat(a, k) => {
                let q = &d.sensordata()[a..a + 4];
                quat_to_rpy([q[0], q[1], q[2], q[3]])[k]
            }
            Source::Ctrl(i) => d.ctrl()[i],
            Source::Monitor => f64::NAN,
            Source::Constant(v) => v,
        }
    }

    /// The torso pose now, and the contacts seen during the tick (`touch` after each physics
    /// step ORs them in; `observe` starts the next tick's afresh).
    fn observe(&mut self) {
        let d = &self.data;
        let s = &mut self.sample;
        s.t = d.time();
        s.pos = d.xpos()[self.torso_body];
        s.rpy = quat_to_rpy(d.xquat()[self.torso_body]);
        let centres = d.geom_xpos();
        s.feet.clear();
        s.feet.extend(self.foot_geoms.iter().map(|&g| centres[g]));
        s.rhythm = self.rhythm.map(|a| d.qpos()[a]);
        s.qpos.clear();
        s.qpos.extend_from_slice(d.qpos());
        s.qvel.clear();
        s.qvel.extend_from_slice(d.qvel());
    }

    /// Hands the tick's results to `mail` and starts the next tick's contacts afresh.
    fn report(&mut self, mail: &mut Mail) {
        mail.sensors.resize(self.sensors.len(), 0.0);
        for (k, &s) in self.sensors.iter().enumerate() {
            mail.sensors[k] = self.value(s);
        }
        mail.sample.clone_from(&self.sample);
        mail.fault.clone_from(&self.fault);
        mail.time = self.data.time();
        mail.physics_steps = self.physics_steps;
        self.sample.contact.iter_mut().for_each(|c| *c = false);
        self.sample.torso_contact = false;
    }

    /// One call from the robot: runs the job on this (the physics) thread.
    pub(crate) fn serve(&mut self, mail: &mut Mail) {
        match mail.job {
            Job::Activate => self.activate(),
            Job::Tick => {
                let ctrl = self.data.ctrl_mut();
                for (k, a) in self.commands.iter().enumerate() {
                    if let (Some(a), Some(&v)) = (*a, mail.commands.get(k)) {
                        ctrl[a] = v;
                    }
                }
                self.advance();
            }
        }
        self.report(mail);
    }

    fn activate(&mut self) {
        let ctrl = self.data.ctrl_mut();
        for &(a, v) in &self.fixed {
            ctrl[a] = v;
        }
        // Sensors and contacts of the initial state; a warning MuJoCo gives here is a fault too.
        crate::warnings::take();
        self.warnings = std::array::from_fn(|k| self.data.warning()[k].number);
        self.data.forward();
        if let Some(why) = self.instability() {
            self.fault = Some(why);
        }
        self.touch();
        self.observe();
    }

    fn advance(&mut self) {
        if self.fault.is_some() {
            return;
        }
        let (p0, t0) = (self.sample.pos, self.sample.t);
        for _ in 0..self.steps_per_tick {
            if let Some(push) = self.push {
                let t = self.data.time();
                let on = t >= push.at_s && t < push.at_s + push.duration_s;
                self.data.xfrc_applied_mut()[self.torso_body][0] =
                    if on { push.force_n } else { 0.0 };
            }
            self.data.step();
            self.physics_steps += 1;
            if let Some(why) = self.instability() {
                self.fault = Some(why);
                break;
            }
            self.touch();
        }
        self.observe();
        let s = &mut self.sample;
        let dt = s.t - t0;
        if dt > 0.0 {
            s.vel = std::array::from_fn(|k| (s.pos[k] - p0[k]) / dt);
        }
    }

    /// Marks the feet (and the torso) touching the terrain right now. The terrain is anything
    /// outside the robot's kinematic tree: the world body's geoms and other bodies (a treadmill
    /// belt).
    fn touch(&mut self) {
        let d = &self.data;
        let m = d.model();
        let s = &mut self.sample;
        s.contact.resize(self.foot_geoms.len(), false);
        let bodies = m.geom_bodyid();
        let roots = m.body_rootid();
        let robot = roots[self.torso_body];
        for c in d.contact() {
            let (g1, g2) = (c.geom[0] as usize, c.geom[1] as usize);
            let (r1, r2) = (roots[bodies[g1] as usize], roots[bodies[g2] as usize]);
            let own = match (r1 == robot, r2 == robot) {
                (true, false) => g1,
                (false, true) => g2,
                _ => continue,
            };
            if let Some(k) = self.foot_geoms.iter().position(|&f| f == own) {
                s.contact[k] = true;
            }
            if bodies[own] as usize == self.torso_body {
                s.torso_contact = true;
            }
        }
    }

    /// A new MuJoCo warning or a non-finite state: the reason, if any.
    fn instability(&mut self) -> Option<String> {
        let d = &self.data;
        for (k, w) in d.warning().iter().enumerate() {
            if w.number > self.warnings[k] {
                self.warnings[k] = w.number;
                let said = crate::warnings::take()
                    .map(|m| format!(": \"{m}\""))
                    .unwrap_or_default();
                return Some(format!(
                    "MuJoCo became unstable at t = {:.4} s: warning {}{said} ({} in total; \
                     MuJoCo would reset the simulation)",
                    d.time(),
                    warning_name(k),
                    w.number
                ));
            }
        }
        let bad = |xs: &[f64]| xs.iter().position(|x| !x.is_finite());
        if let Some(i) = bad(d.qpos()) {
            return Some(format!(
                "MuJoCo state is not finite at t = {:.4} s (qpos[{i}])",
                d.time()
            ));
        }
        if let Some(i) = bad(d.qvel()) {
            return Some(format!(
                "MuJoCo state is not finite at t = {:.4} s (qvel[{i}])",
                d.time()
            ));
        }
        None
    }
}

fn warning_name(k: usize) -> &'static str {
    [
        "INERTIA (inertia matrix too close to singular)",
        "CONTACTFULL (too many contacts)",
        "CNSTRFULL (too many constraints)",
        "BADQPOS (bad position)",
        "BADQVEL (bad velocity)",
        "BADQACC (bad acceleration)",
        "BADCTRL (bad control)",
    ]
    .get(k)
    .copied()
    .unwrap_or("unknown")
}
