//! `spinal sim`: a circuit on a MuJoCo robot in lockstep, with a progress line, a record file
//! and a report of how the body moved ([`SimReport`]; `--json` prints it as one line).
//!
//! The record has one line per tick: `t` (after the tick's physics), the torso pose
//! `torso_x, torso_y, torso_z, roll, pitch, yaw`, `contact_<foot>` (1/0, raw) for every foot of
//! the robot file, then `<foot>_x, <foot>_y, <foot>_z` (the foot's centre, m, world frame) for
//! every foot, then every input as received (port units) and every output as sent; with
//! [`SimRun::record_state`] also MuJoCo's `qpos[k]` and `qvel[k]` (what `spinal replay` draws).

use std::io::Write;
use std::time::Instant;

use spinal_runtime::Circuit;
use spinal_runtime::bind;
use spinal_runtime::run::{Fault, RunConfig, Runner, StartError};
use spinal_sim::gait::{GaitRecorder, GaitReport};
use spinal_sim::{MujocoRobot, SimOptions};

use crate::robot_file::RobotFile;

/// The outcome of a simulated run.
#[derive(Clone, Debug)]
pub struct SimReport {
    pub robot: String,
    pub terrain: String,
    pub gait: GaitReport,
    pub wall_time_s: f64,
    pub ticks: u64,
    pub fault: Option<Fault>,
    pub stopped: bool,
    pub backend: String,
    /// Outputs recorded but bound to nothing.
    pub monitors: Vec<String>,
    /// Onsets of each monitored boolean output (by array name: `stumbling` for
    /// `stumbling[0..4]`): how often an element turned true, summed over the array's elements. An event signal such
    /// as the flexor response of a leg is counted this way (`onsets_stumbling` in the JSON).
    pub onsets: Vec<(String, u64)>,
    /// When each of them first turned on (s; `None`: never), in `onsets`' order
    /// (`first_onset_s_NAME` in the JSON: when the enable unit switched, say).
    pub first_onsets: Vec<Option<f64>>,
    /// Forward distance from the first `--sensor-fault`'s time to the end of the run (m;
    /// `None` without one, or a run that ended before it): whether a robot walks on with a dead
    /// sensor.
    pub distance_after_fault_m: Option<f64>,
    /// Share of the ticks in the second half of the run (the steady gait) in which every bound
    /// output with a `limit` was within 1 % of its larger end of zero: no motor driven (DACBOT's
    /// passive walking, S2-5). `None` when no bound output has a limit.
    pub idle_share: Option<f64>,
    /// The controller's tick (s).
    pub tick_s: f64,
    /// The clip of the run (`--video`), or why there is none; not part of the report.
    pub video: Option<Result<spinal_sim::video::VideoSummary, String>>,
}

impl SimReport {
    pub fn real_time_factor(&self) -> f64 {
        if self.wall_time_s > 0.0 {
            self.gait.sim_time_s / self.wall_time_s
        } else {
            0.0
        }
    }

    /// Gait cycles per 300 controller ticks (DACBOT's unit: 300 steps of 10 ms).
    pub fn cycles_per_300_ticks(&self) -> Option<f64> {
        self.gait.period_s.map(|p| 300.0 * self.tick_s / p)
    }

    pub fn json(&self) -> serde_json::Value {
        let g = &self.gait;
        let map = |v: &[(String, f64)]| {
            serde_json::Value::Object(
                v.iter()
                    .map(|(k, x)| (k.clone(), serde_json::json!(x)))
                    .collect(),
            )
        };
        let mut v = serde_json::json!({
            "robot": self.robot,
            "terrain": self.terrain,
            "distance_m": g.distance_m,
            "lateral_m": g.lateral_m,
            "mean_speed_mps": g.mean_speed_mps,
            "min_torso_height_m": g.min_torso_height_m,
            "max_abs_pitch_rad": g.max_abs_pitch_rad,
            "max_abs_roll_rad": g.max_abs_roll_rad,
            "pitch_std_rad": g.pitch_std_rad,
            "roll_std_rad": g.roll_std_rad,
            "yaw_change_rad": g.yaw_change_rad,
            "fell": g.fell,
            "fell_at_s": g.fell_at_s,
            "distance_at_fall_m": g.distance_at_fall_m,
            "body_contact_s": g.body_contact_s,
            "flight_share": g.flight_share,
            "sim_time_s": g.sim_time_s,
            // Wall-clock figures apart from the results, so two identical runs compare equal
            // once `timing` is left out.
            "timing": {
                "wall_time_s": self.wall_time_s,
                "real_time_factor": self.real_time_factor(),
            },
            "fault": self.fault.as_ref().map(|f| f.to_string()),
            "duty": map(&g.duty),
            "swing_order": g.swing_order,
            "period_s": g.period_s,
            "cycles_per_300_ticks": self.cycles_per_300_ticks(),
            "joint_period_s": g.joint_period_s,
            "joint_cycles_per_300_ticks": g.joint_period_s.map(|p| 300.0 * self.tick_s / p),
            "phase": map(&g.phase),
        });
        for ((name, n), first) in self.onsets.iter().zip(&self.first_onsets) {
            v[format!("onsets_{name}")] = serde_json::json!(n);
            v[format!("first_onset_s_{name}")] = serde_json::json!(first);
        }
        v["distance_after_fault_m"] = serde_json::json!(self.distance_after_fault_m);
        v["idle_share"] = serde_json::json!(self.idle_share);
        v
    }
}

impl std::fmt::Display for SimReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let g = &self.gait;
        writeln!(f, "robot        {} on `{}`", self.robot, self.terrain)?;
        writeln!(
            f,
            "simulated    {:.3} s in {:.3} s wall ({:.1}x real time, {} ticks)",
            g.sim_time_s,
            self.wall_time_s,
            self.real_time_factor(),
            self.ticks
        )?;
        writeln!(
            f,
            "distance     {:+.3} m forward, {:+.3} m sideways ({:.3} m/s)",
            g.distance_m, g.lateral_m, g.mean_speed_mps
        )?;
        let roll_yaw = match (g.max_abs_roll_rad, g.roll_std_rad, g.yaw_change_rad) {
            (Some(r), Some(sd), Some(y)) => {
                format!(", |roll| <= {r:.3} rad (sd {sd:.4}), yaw {y:+.3} rad")
            }
            _ => " (planar: no roll or yaw)".to_string(),
        };
        writeln!(
            f,
            "posture      torso height >= {:.3} m, |pitch| <= {:.3} rad (sd {:.4}){roll_yaw}",
            g.min_torso_height_m, g.max_abs_pitch_rad, g.pitch_std_rad,
        )?;
        match (g.fell_at_s, g.distance_at_fall_m) {
            (Some(t), Some(d)) => writeln!(f, "fell         yes, at {t:.3} s, {d:+.3} m")?,
            (Some(t), None) => writeln!(f, "fell         yes, at {t:.3} s")?,
            (None, _) => writeln!(f, "fell         no")?,
        }
        writeln!(
            f,
            "contact      torso or belly touching for {:.3} s; no foot down in {:.1} % of ticks",
            g.body_contact_s,
            100.0 * g.flight_share
        )?;
        let duty: Vec<String> = g.duty.iter().map(|(k, d)| format!("{k} {d:.2}")).collect();
        writeln!(f, "duty         {}", duty.join(", "))?;
        match g.period_s {
            Some(p) => {
                let ph: Vec<String> = g.phase.iter().map(|(k, x)| format!("{k} {x:.2}")).collect();
                let per300 = self.cycles_per_300_ticks().unwrap_or(0.0);
                writeln!(
                    f,
                    "cycle        {p:.3} s ({per300:.2} per 300 ticks); lift-off phase {}",
                    ph.join(", ")
                )?;
                writeln!(f, "swing order  {}", g.swing_order.join(" "))?;
            }
            None => writeln!(
                f,
                "cycle        none (fewer than two cycles in the second half)"
            )?,
        }
        if !self.backend.is_empty() {
            writeln!(f, "backend      {}", self.backend)?;
        }
        if !self.monitors.is_empty() {
            writeln!(
                f,
                "monitored    {} (not bound: recorded only)",
                self.monitors.join(", ")
            )?;
            let counted: Vec<String> = self
                .onsets
                .iter()
                .map(|(name, n)| format!("{name} {n}"))
                .collect();
            if !counted.is_empty() {
                writeln!(
                    f,
                    "onsets       {} (times a monitored flag turned on)",
                    counted.join(", ")
                )?;
            }
        }
        match &self.fault {
            Some(fault) => writeln!(f, "fault        {fault}; safe state latched"),
            None if self.stopped => writeln!(
                f,
                "stopped      early (Ctrl-C, or the viewer closed); safe state sent"
            ),
            None => writeln!(f, "fault        none"),
        }
    }
}

/// Called after every tick with its index and the body after it.
pub type TickHook<'a> = dyn FnMut(u64, &spinal_sim::body::BodySample) + 'a;

/// What a run needs besides the circuit.
pub struct SimRun<'a> {
    pub robot: &'a RobotFile,
    pub robot_name: String,
    pub terrain: String,
    pub duration_s: f64,
    pub holds: Vec<spinal_runtime::run::SensorHold>,
    /// Inputs held at a value for the whole run (`--input PORT=V`), by input index: one the
    /// robot file binds reads the value instead of its sensor (a hold from t = 0, not counted
    /// as a sensor fault); one it does not bind reads it from a constant resource.
    pub inputs: Vec<(usize, f64)>,
    /// `--fixed RESOURCE=V`, applied after (over) the robot file's `[fixed]`.
    pub fixed: Vec<(String, f64)>,
    /// Changes to the robot's model and sensors for this run (`--model`, `[model]`).
    pub model: crate::model_keys::ModelSettings,
    /// Called after every tick with its index and the body's state after it (hot reload polls
    /// its file here; the Python package's Gymnasium environment hands control back to Python).
    pub on_tick: Option<&'a mut TickHook<'a>>,
    /// Ends the run early when it returns true (checked before every tick): the command line's
    /// Ctrl-C, Python's KeyboardInterrupt, a session that closed. The report then says
    /// `stopped`.
    pub stop: Option<&'a (dyn Fn() -> bool + 'a)>,
    /// Step the physics on a supervised thread of its own, so that a MuJoCo error ends the run
    /// as a fault with its report (`true`, the default everywhere but trials). `false`: on this
    /// thread, which must be one [`spinal_sim::run_supervised`] started (a trial; one hand-off
    /// per run instead of one per tick).
    pub physics_thread: bool,
    /// Also record every `qpos[k]` and `qvel[k]` (`--record-state`), so that `spinal replay`
    /// can draw the run again.
    pub record_state: bool,
    /// Film the run (`--video`): frames in lockstep, from a rendering copy of the scene, so the
    /// report and record are those of the run without it.
    pub video: Option<spinal_sim::video::VideoSpec>,
}

/// Runs `circuit` on the robot; `record` gets every tick, `status` the progress line.
pub fn simulate(
    circuit: &mut dyn Circuit,
    run: SimRun<'_>,
    mut record: Option<&mut crate::record::Record<'_>>,
    status: &mut dyn Write,
) -> Result<SimReport, String> {
    let r = run.robot;
    let steps = r.steps_per_tick()?;
    let dt = circuit.param_values().first().copied().unwrap_or(0.0);
    let tick_s = 1.0 / r.control_hz;
    if (dt - tick_s).abs() > 1e-12 * tick_s.max(dt) {
        return Err(format!(
            "the circuit steps dt = {dt} s but the robot's controller runs at {} Hz \
             (dt = {tick_s} s); set `dt = {tick_s}` in the circuit (or `--set dt={tick_s}`)",
            r.control_hz
        ));
    }
    let xml = r.scene(&run.terrain, run.model.seed)?;
    let opts = SimOptions {
        physics_dt: 1.0 / r.physics_hz,
        steps_per_tick: steps,
        torso: r.torso.clone(),
        feet: r.feet.clone(),
        perturbation: run.model.physics.clone(),
        rhythm_joint: r.rhythm_joint.clone(),
        start_key: r.start.clone(),
        physics_thread: run.physics_thread,
    };
    let mut hw = MujocoRobot::new(&xml, &opts)?;
    // The camera and the output are opened before any physics: a missing EGL or ffmpeg is an
    // error now, not after the run.
    let mut film = match &run.video {
        Some(spec) => {
            // The clip ends with the run at the latest: frames due before its end.
            let mut spec = spec.clone();
            spec.to_s = Some(spec.to_s.map_or(run.duration_s, |t| t.min(run.duration_s)));
            if spec.from_s >= run.duration_s {
                return Err(format!(
                    "`--video-from {}`: the run ends at {} s",
                    spec.from_s, run.duration_s
                ));
            }
            Some(spinal_sim::video::VideoRecorder::start(
                &xml, &r.torso, &r.feet, &spec,
            )?)
        }
        None => None,
    };
    // The robot file's fixed commands, then the command line's, which override them.
    for (res, &v) in r.fixed.iter() {
        if hw.fix(res, v)? {
            return Err(format!(
                "`[fixed]` names the actuator of `{res}` twice (under its two names)"
            ));
        }
    }
    for (res, v) in &run.fixed {
        hw.fix(res, *v)?;
    }
    let probe = hw.probe();
    let planar = hw.is_planar();
    let mut entries = crate::bind_lines::entries_of(&r.bind);
    // Outputs the robot file does not bind are monitored: recorded, never sent.
    let mut monitors = Vec::new();
    for p in circuit.outputs() {
        if !bind::names_port(&entries, &p.name) {
            let res = hw.add_monitor(&p.name);
            entries.push(bind::BindEntry::new(&p.name, &res));
            monitors.push(p.name.clone());
        }
    }
    // `--input`: a bound input is held from the start, an unbound one gets a constant sensor.
    let mut holds = run.holds.clone();
    for &(i, v) in &run.inputs {
        let p = &circuit.inputs()[i];
        if bind::names_port(&entries, &p.name) {
            holds.push(spinal_runtime::run::SensorHold {
                port: p.name.clone(),
                value: v,
                from_s: 0.0,
            });
        } else {
            let res = hw.add_constant(&p.name, v);
            entries.push(bind::BindEntry::new(&p.name, &res));
        }
    }
    let binding = bind::bind(
        circuit.inputs(),
        circuit.outputs(),
        hw_describe(&hw),
        &entries,
    )
    .map_err(binding_error)?;
    let in_names: Vec<String> = circuit.inputs().iter().map(|p| p.name.clone()).collect();
    let out_names: Vec<String> = circuit.outputs().iter().map(|p| p.name.clone()).collect();
    let mut onsets = Onsets::new(circuit.outputs(), &monitors);
    // The first sensor fault's time, and the torso's x there and at the end.
    let fault_from = run.holds.iter().map(|h| h.from_s).reduce(f64::min);
    let mut x_at_fault: Option<f64> = None;
    let mut x_last = 0.0;
    // The bound outputs with a limit, and how close to zero counts as idle.
    let idle_watch: Vec<(usize, f64)> = circuit
        .outputs()
        .iter()
        .enumerate()
        .filter(|(_, p)| !monitors.contains(&p.name))
        .filter_map(|(k, p)| {
            p.meta
                .limit
                .map(|(lo, hi)| (k, 0.01 * lo.abs().max(hi.abs())))
        })
        .collect();
    let (mut idle_ticks, mut counted_ticks) = (0u64, 0u64);
    let second_half_s = 0.5 * run.duration_s;
    let cfg = RunConfig {
        rate_hz: r.control_hz,
        max_ticks: Some((run.duration_s * r.control_hz).round().max(1.0) as u64),
        lockstep: true,
        soft_start_s: r.soft_start,
        holds,
        sensors: r
            .sensors
            .iter()
            .map(|(port, s)| (port.clone(), s.model().scaled(run.model.sensor_noise)))
            .filter(|(_, m)| *m != spinal_runtime::sensor_model::SensorModel::default())
            .collect(),
        seed: run.model.seed,
        ..Default::default()
    };
    let start = Instant::now();
    let mut runner = Runner::new(circuit, &mut hw, binding, cfg).map_err(|e| match e {
        StartError::Binding(errors) => binding_error(errors),
        e => format!("the simulation did not start: {e}"),
    })?;
    if let Some(w) = record.as_mut() {
        let mut header = String::from("t,torso_x,torso_y,torso_z,torso_roll,torso_pitch,torso_yaw");
        for f in &r.feet {
            header.push_str(&format!(",contact_{f}"));
        }
        for f in &r.feet {
            header.push_str(&format!(",{f}_x,{f}_y,{f}_z"));
        }
        for n in in_names.iter().chain(&out_names) {
            header.push(',');
            header.push_str(n);
        }
        if run.record_state {
            let first = probe.get();
            for k in 0..first.qpos.len() {
                header.push_str(&format!(",qpos[{k}]"));
            }
            for k in 0..first.qvel.len() {
                header.push_str(&format!(",qvel[{k}]"));
            }
        }
        w.line(&header);
    }
    let record_state = run.record_state;
    let mut gait = GaitRecorder::new(&r.feet, r.fall_height, r.contact_debounce_s)
        .planar(planar)
        .fall_tilt(r.fall_tilt_rad);
    gait.push(&probe.get());
    let every = (r.control_hz.round() as u64).max(1);
    let n_out = out_names.len();
    let mut line = String::new();
    let mut on_tick = run.on_tick;
    let stop_early = run.stop;
    let report = runner.run(
        &|| stop_early.is_some_and(|f| f()),
        &mut |tick, _t, received, sent| {
            let body = probe.get();
            if let Some(f) = on_tick.as_mut() {
                f(tick, &body);
            }
            gait.push(&body);
            if let Some(sent) = sent {
                onsets.observe(sent, body.t);
                if !idle_watch.is_empty() && body.t >= second_half_s - 1e-9 {
                    counted_ticks += 1;
                    if idle_watch.iter().all(|&(k, tol)| sent[k].abs() <= tol) {
                        idle_ticks += 1;
                    }
                }
            }
            x_last = body.pos[0];
            if x_at_fault.is_none() && fault_from.is_some_and(|t0| body.t >= t0 - 1e-9) {
                x_at_fault = Some(body.pos[0]);
            }
            if let Some(f) = film.as_mut() {
                f.observe(&body);
            }
            if let Some(w) = record.as_mut() {
                use std::fmt::Write as _;
                line.clear();
                let [x, y, z] = body.pos;
                let [a, b, c] = body.rpy;
                let _ = write!(line, "{:?},{x:?},{y:?},{z:?},{a:?},{b:?},{c:?}", body.t);
                for &k in &body.contact {
                    line.push_str(if k { ",1" } else { ",0" });
                }
                for [fx, fy, fz] in &body.feet {
                    let _ = write!(line, ",{fx:?},{fy:?},{fz:?}");
                }
                for v in received {
                    let _ = write!(line, ",{v:?}");
                }
                match sent {
                    Some(sent) => sent.iter().for_each(|v| {
                        let _ = write!(line, ",{v:?}");
                    }),
                    None => line.extend(std::iter::repeat_n(',', n_out)),
                }
                if record_state {
                    for v in body.qpos.iter().chain(&body.qvel) {
                        let _ = write!(line, ",{v:?}");
                    }
                }
                w.line(&line);
            }
            if tick % every == every - 1 {
                let _ = write!(status, "\rsim t {:.1} / {:.1} s", body.t, run.duration_s);
                let _ = status.flush();
            }
        },
    );
    let wall = start.elapsed().as_secs_f64();
    let _ = writeln!(status);
    Ok(SimReport {
        robot: run.robot_name,
        terrain: run.terrain,
        gait: gait.finish(),
        wall_time_s: wall,
        ticks: report.ticks,
        fault: report.fault,
        stopped: report.stopped.is_some(),
        backend: report.backend,
        monitors,
        first_onsets: onsets.first.clone(),
        onsets: onsets.counts(),
        distance_after_fault_m: x_at_fault.map(|x0| x_last - x0),
        idle_share: (counted_ticks > 0).then(|| idle_ticks as f64 / counted_ticks as f64),
        tick_s,
        video: film.map(spinal_sim::video::VideoRecorder::finish),
    })
}

/// Counts the rises of the monitored boolean outputs, by array.
struct Onsets {
    /// (output index, group index)
    watched: Vec<(usize, usize)>,
    groups: Vec<(String, u64)>,
    /// When each group first turned on.
    first: Vec<Option<f64>>,
    high: Vec<bool>,
}

impl Onsets {
    fn new(outputs: &[spinal_runtime::circuit::PortInfo], monitors: &[String]) -> Onsets {
        let mut groups: Vec<(String, u64)> = Vec::new();
        let mut watched = Vec::new();
        for (k, p) in outputs.iter().enumerate() {
            let name = &p.name;
            if !monitors.contains(name) || p.kind != spinal_runtime::PortKind::Bool {
                continue;
            }
            let base = spinal_runtime::port::array_of(name).unwrap_or(name);
            let g = match groups.iter().position(|(n, _)| n == base) {
                Some(g) => g,
                None => {
                    groups.push((base.to_string(), 0));
                    groups.len() - 1
                }
            };
            watched.push((k, g));
        }
        let high = vec![false; watched.len()];
        Onsets {
            watched,
            first: vec![None; groups.len()],
            groups,
            high,
        }
    }

    fn observe(&mut self, sent: &[f64], t: f64) {
        for (w, &(k, g)) in self.watched.iter().enumerate() {
            let now = sent[k] > 0.5;
            if now && !self.high[w] {
                self.groups[g].1 += 1;
                self.first[g].get_or_insert(t);
            }
            self.high[w] = now;
        }
    }

    fn counts(self) -> Vec<(String, u64)> {
        self.groups
    }
}

fn hw_describe(hw: &MujocoRobot) -> &[spinal_runtime::hal::Resource] {
    spinal_runtime::hal::Hardware::describe(hw)
}

fn binding_error(errors: Vec<String>) -> String {
    let mut s =
        String::from("the robot file's binding does not fit the circuit; nothing was started:");
    let unbound_input = errors
        .iter()
        .any(|e| e.contains("is not bound to any resource"));
    for e in errors {
        s.push_str("\n  - ");
        s.push_str(&e);
    }
    if unbound_input {
        s.push_str(
            "\n  help: bind an input in the robot file's `[bind]`, or hold it at a value for the \
             run with `--input NAME=VALUE`",
        );
    }
    s
}
