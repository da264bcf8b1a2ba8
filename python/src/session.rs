//! Closed-loop runs on a simulated robot from Python: [`simulate`] (a whole `spinal sim` run,
//! its report as a dict) and [`SimSession`] (the same run handed back to Python every few
//! ticks, for the Gymnasium environment).
//!
//! A session's simulation runs on a thread of its own, inside `spinal_lab::sim::simulate`:
//! after every `ticks_per_step` ticks its tick hook sends the observation and waits for the
//! next action. The MuJoCo model never leaves that thread; Python talks to it over channels.

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::Compiled;
use spinal_lab::robot_file::{self, RobotFile};
use spinal_lab::sim::{SimRun, simulate as sim_run};
use spinal_runtime::{Circuit, PortInfo, StepError};

use crate::{backend_of, compile_any};

fn read_robot(path: &str) -> PyResult<RobotFile> {
    robot_file::read(std::path::Path::new(path)).map_err(PyValueError::new_err)
}

/// The robot file's `[params]` (the values its mappings assume) overridden by a `set=` dict.
fn with_robot_params(robot: &RobotFile, set: Option<HashMap<String, f64>>) -> HashMap<String, f64> {
    let mut all: HashMap<String, f64> = robot.params.clone().into_iter().collect();
    all.extend(set.unwrap_or_default());
    all
}

/// A `model=` dict (`{"mass": "1.1", "push": "-20@8:0.1"}`; values may be numbers) as
/// `--model KEY=VALUE` arguments, in key order (after the robot file's `[model]`).
pub(crate) fn model_args(model: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut args = Vec::new();
    for (k, v) in model.into_iter().flatten() {
        let key: String = k.extract()?;
        // Python's str of a float is its shortest round-trip form: the same f64 parses back.
        let value: String = v.str()?.extract()?;
        args.push(format!("{key}={value}"));
    }
    args.sort();
    Ok(args)
}

/// The parameter sets of a `set=` dict, by index, checked against the circuit's names.
fn param_sets(c: &dyn Circuit, set: Option<&HashMap<String, f64>>) -> PyResult<Vec<(usize, f64)>> {
    let names: Vec<String> = c.params().iter().map(|p| p.name.clone()).collect();
    let mut out = Vec::new();
    for (name, &v) in set.into_iter().flatten() {
        let i = names.iter().position(|n| n == name).ok_or_else(|| {
            let hint =
                spinal_compiler::suggest::hint(name, "parameters", &names).unwrap_or_default();
            PyKeyError::new_err(format!("no parameter `{name}`; {hint}"))
        })?;
        if !v.is_finite() || (i == 0 && v <= 0.0) {
            return Err(PyValueError::new_err(format!("parameter `{name}` = {v}")));
        }
        out.push((i, v));
    }
    Ok(out)
}

fn instance(
    compiled: &Compiled,
    backend: Backend,
    sets: &[(usize, f64)],
) -> Result<Box<dyn Circuit>, String> {
    let mut c = instantiate(&compiled.sources, &compiled.checked, &[], backend)
        .map_err(|e| e.to_string())?;
    spinal_lab::apply_sets(c.as_mut(), sets, compiled.checked.ir())?;
    c.reset();
    Ok(c)
}

/// simulate(circuit, robot, terrain=None, duration=10.0, set=None, backend="jit", model=None,
///          video=None, camera="track", video_size=(480, 360), fps=None) -> dict
///
/// `spinal sim`: runs the circuit (a path or source) on the robot file's simulated robot for
/// `duration` seconds of simulated time and returns the run report (distance, speed, posture,
/// falls, duty factors, swing order, faults) as the dict of `spinal sim --json`. `video`
/// films the run into an .mp4 or .gif as `spinal sim --video` does; the report then has a
/// `video` entry (frames, bytes, render time).
#[pyfunction]
#[pyo3(signature = (circuit, robot, terrain = None, duration = 10.0, set = None, backend = "jit", model = None, video = None, camera = "track", video_size = (480, 360), fps = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    circuit: &str,
    robot: &str,
    terrain: Option<String>,
    duration: f64,
    set: Option<HashMap<String, f64>>,
    backend: &str,
    model: Option<&Bound<'_, PyDict>>,
    video: Option<std::path::PathBuf>,
    camera: &str,
    video_size: (u32, u32),
    fps: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Py<PyAny>> {
    let video = match video {
        None => None,
        Some(path) => {
            let spec = spinal_sim::video::VideoSpec {
                path,
                width: video_size.0,
                height: video_size.1,
                fps,
                camera: camera.parse().map_err(PyValueError::new_err)?,
                from_s: 0.0,
                to_s: None,
                overlay: true,
            };
            spec.check().map_err(PyValueError::new_err)?;
            Some(spec)
        }
    };
    if !(duration.is_finite() && duration > 0.0 && duration <= 1e6) {
        return Err(PyValueError::new_err(
            "`duration` must be a positive number of seconds",
        ));
    }
    let compiled = compile_any(circuit, None)?;
    let backend = backend_of(backend)?;
    let robot_file = read_robot(robot)?;
    let probe = instance(&compiled, backend, &[]).map_err(PyRuntimeError::new_err)?;
    let set = with_robot_params(&robot_file, set);
    let sets = param_sets(probe.as_ref(), Some(&set))?;
    drop(probe);
    let terrain = terrain.unwrap_or_else(|| robot_file.terrain.clone());
    let model = robot_file
        .perturbation(&model_args(model)?)
        .map_err(|e| PyValueError::new_err(format!("{robot}: {e}")))?;
    // Without the GIL; every few hundred ticks the GIL is taken back briefly to look for
    // Ctrl-C, which ends the run at the next tick (the robot's safe stop) with KeyboardInterrupt.
    // `progress(simulated seconds, duration)` is called at the same moments.
    let tick_s = 1.0 / robot_file.control_hz;
    let mut progress = crate::progress::Progress::new(progress, duration);
    let report = py.detach(|| {
        let progress_cell = std::cell::RefCell::new(&mut progress);
        let ticks = Cell::new(0u32);
        let stop = || {
            ticks.set(ticks.get().wrapping_add(1));
            if !ticks.get().is_multiple_of(SIGNAL_EVERY_TICKS) {
                return false;
            }
            // The callback raised, or Ctrl-C: the run ends here, and the call raises it.
            let at = (f64::from(ticks.get()) * tick_s).min(duration);
            progress_cell.borrow_mut().report(at).is_break()
        };
        instance(&compiled, backend, &sets).and_then(|mut c| {
            let run = SimRun {
                robot: &robot_file,
                robot_name: robot.to_string(),
                terrain,
                duration_s: duration,
                holds: Vec::new(),
                inputs: Vec::new(),
                fixed: Vec::new(),
                model: model.clone(),
                on_tick: None,
                stop: Some(&stop),
                physics_thread: true,
                record_state: false,
                video: video.clone(),
            };
            let r = sim_run(c.as_mut(), run, None, &mut std::io::sink())?;
            let mut j = r.json();
            match &r.video {
                Some(Ok(v)) => {
                    j["video"] = serde_json::json!({
                        "path": v.path.display().to_string(),
                        "frames": v.frames,
                        "width": v.width,
                        "height": v.height,
                        "fps": v.fps,
                        "bytes": v.bytes,
                        "render_s": v.render_s,
                        "encode_s": v.encode_s,
                    });
                }
                Some(Err(e)) => return Err(format!("the video: {e}")),
                None => {}
            }
            Ok(j.to_string())
        })
    });
    let text = match report {
        Ok(text) => text,
        Err(e) => {
            progress.finish()?;
            return Err(PyRuntimeError::new_err(format!("{robot}: {e}")));
        }
    };
    let _ = progress.report(duration);
    progress.finish()?;
    let json = py.import("json")?;
    Ok(json.call_method1("loads", (text,))?.unbind())
}

/// Ticks `simulate` runs between two looks for Ctrl-C.
const SIGNAL_EVERY_TICKS: u32 = 500;

/// What Python asks of the simulation thread.
enum Command {
    /// Run the next control period with these parameter pins, input offsets and output
    /// commands (added to the circuit's, or replacing them with `replace`).
    Step {
        params: Vec<(usize, f64)>,
        offsets: Vec<f64>,
        commands: Vec<(usize, f64)>,
        replace: bool,
    },
    Close,
}

/// What the simulation thread answers.
enum Answer {
    Observation(Observation),
    /// The run ended (duration reached or stopped); the report or why it failed.
    Finished(Result<String, String>),
}

struct Observation {
    t: f64,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    pos: [f64; 3],
    rpy: [f64; 3],
    contact: Vec<bool>,
    feet: Vec<[f64; 3]>,
    torso_contact: bool,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    vel: [f64; 3],
}

/// Between the runner and the circuit: applies Python's parameter pins before a step, adds
/// its input offsets, and keeps the last inputs (as the circuit saw them) and outputs as the
/// observation. An offset input is clamped to its port's `range`: the runner's guard already
/// refused implausible readings, and an offset (an agent's action) must not hand the circuit a
/// value its port declares implausible either.
struct Steered {
    inner: Box<dyn Circuit>,
    shared: Rc<RefCell<Steering>>,
    buf: Vec<f64>,
    /// Each input port's plausible range, `(-inf, inf)` where it states none.
    ranges: Vec<(f64, f64)>,
}

#[derive(Default)]
struct Steering {
    pins: Vec<(usize, f64)>,
    offsets: Vec<f64>,
    /// Output commands for this period: added to the circuit's outputs, or (`replace`)
    /// instead of them; the runner's guards see the result.
    commands: Vec<(usize, f64)>,
    replace: bool,
    last_inputs: Vec<f64>,
    last_outputs: Vec<f64>,
}

impl Circuit for Steered {
    fn inputs(&self) -> &[PortInfo] {
        self.inner.inputs()
    }
    fn outputs(&self) -> &[PortInfo] {
        self.inner.outputs()
    }
    fn params(&self) -> &[PortInfo] {
        self.inner.params()
    }
    fn param_values(&self) -> &[f64] {
        self.inner.param_values()
    }
    fn set_param(&mut self, index: usize, value: f64) {
        self.inner.set_param(index, value);
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        let mut s = self.shared.borrow_mut();
        for (i, v) in std::mem::take(&mut s.pins) {
            self.inner.set_param(i, v);
        }
        self.buf.clear();
        self.buf.extend_from_slice(inputs);
        for ((b, o), &(lo, hi)) in self.buf.iter_mut().zip(&s.offsets).zip(&self.ranges) {
            if *o != 0.0 {
                *b = (*b + o).clamp(lo, hi);
            }
        }
        self.inner.step(&self.buf, outputs);
        for &(k, v) in &s.commands {
            outputs[k] = if s.replace { v } else { outputs[k] + v };
        }
        s.last_inputs.clear();
        s.last_inputs.extend_from_slice(&self.buf);
        s.last_outputs.clear();
        s.last_outputs.extend_from_slice(outputs);
    }
    fn check_finite(&self) -> Result<(), StepError> {
        self.inner.check_finite()
    }
    fn state_names(&self) -> &spinal_runtime::SlotNames {
        self.inner.state_names()
    }
    fn state_values(&self) -> &[f64] {
        self.inner.state_values()
    }
    fn set_state_value(&mut self, slot: usize, value: f64) {
        self.inner.set_state_value(slot, value);
    }
}

struct Episode {
    compiled: Arc<Compiled>,
    backend: Backend,
    sets: Vec<(usize, f64)>,
    robot: RobotFile,
    robot_name: String,
    terrain: String,
    duration: f64,
    every: u64,
    model: spinal_lab::model_keys::ModelSettings,
}

fn run_episode(e: Episode, commands: Receiver<Command>, answers: Sender<Answer>) {
    let circuit = match instance(&e.compiled, e.backend, &e.sets) {
        Ok(c) => c,
        Err(err) => {
            let _ = answers.send(Answer::Finished(Err(err)));
            return;
        }
    };
    let n_in = circuit.inputs().len();
    let shared = Rc::new(RefCell::new(Steering {
        offsets: vec![0.0; n_in],
        ..Default::default()
    }));
    let ranges = circuit
        .inputs()
        .iter()
        .map(|p| p.meta.range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY)))
        .collect();
    let mut steered = Steered {
        inner: circuit,
        shared: Rc::clone(&shared),
        buf: Vec::with_capacity(n_in),
        ranges,
    };
    let stop = Cell::new(false);
    // The first control period runs before any command: reset's observation.
    let mut hook = |tick: u64, body: &spinal_sim::BodySample| {
        if stop.get() || !(tick + 1).is_multiple_of(e.every) {
            return;
        }
        let obs = {
            let s = shared.borrow();
            Observation {
                t: body.t,
                inputs: s.last_inputs.clone(),
                outputs: s.last_outputs.clone(),
                pos: body.pos,
                rpy: body.rpy,
                contact: body.contact.clone(),
                feet: body.feet.clone(),
                torso_contact: body.torso_contact,
                qpos: body.qpos.clone(),
                qvel: body.qvel.clone(),
                vel: body.vel,
            }
        };
        if answers.send(Answer::Observation(obs)).is_err() {
            stop.set(true);
            return;
        }
        match commands.recv() {
            Ok(Command::Step {
                params,
                offsets,
                commands,
                replace,
            }) => {
                let mut s = shared.borrow_mut();
                s.pins = params;
                s.offsets = offsets;
                s.commands = commands;
                s.replace = replace;
            }
            Ok(Command::Close) | Err(_) => stop.set(true),
        }
    };
    let stop_fn = || stop.get();
    let run = SimRun {
        robot: &e.robot,
        robot_name: e.robot_name.clone(),
        terrain: e.terrain.clone(),
        duration_s: e.duration,
        holds: Vec::new(),
        inputs: Vec::new(),
        fixed: Vec::new(),
        model: e.model.clone(),
        on_tick: Some(&mut hook),
        stop: Some(&stop_fn),
        physics_thread: true,
        record_state: false,
        video: None,
    };
    let result = sim_run(&mut steered, run, None, &mut std::io::sink());
    let _ = answers.send(Answer::Finished(result.map(|r| r.json().to_string())));
}

/// SimSession(circuit, robot, terrain=None, duration=10.0, set=None, backend="jit",
///            ticks_per_step=10)
///
/// A closed-loop run on a simulated robot that hands control back to Python every
/// `ticks_per_step` controller ticks (the Gymnasium environment's step). Starts at once and
/// runs the first control period; `observe()` returns its observation, `advance(params,
/// offsets)` runs the next period with parameters pinned (`{name: value}`, they stay pinned)
/// and offsets added to the circuit's inputs (`{input: offset}` for this period; inputs not
/// named get none). The run ends after `duration` seconds, at a fault (the report says which),
/// or at `close()`. Ctrl-C is left to Python (KeyboardInterrupt between periods).
#[pyclass(module = "spinal._spinal", unsendable)]
pub struct SimSession {
    commands: Sender<Command>,
    /// In a mutex only so that Python's thread state can be released while waiting.
    answers: std::sync::Mutex<Receiver<Answer>>,
    thread: Option<JoinHandle<()>>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    /// Which outputs are booleans (no command may be added to one).
    bool_outputs: Vec<bool>,
    params: Vec<String>,
    feet: Vec<String>,
    tick_s: f64,
    last: Option<Py<PyDict>>,
    report: Option<String>,
}

impl SimSession {
    fn receive(&mut self, py: Python<'_>) -> PyResult<Option<Py<PyDict>>> {
        let answers = &self.answers;
        let answer = py.detach(|| match answers.lock() {
            Ok(rx) => rx.recv().map_err(|_| ()),
            Err(_) => Err(()),
        });
        match answer {
            Ok(Answer::Observation(o)) => {
                let d = PyDict::new(py);
                d.set_item("t", o.t)?;
                d.set_item("inputs", numpy::PyArray1::from_vec(py, o.inputs))?;
                d.set_item("outputs", numpy::PyArray1::from_vec(py, o.outputs))?;
                d.set_item("position", o.pos.to_vec())?;
                d.set_item("rpy", o.rpy.to_vec())?;
                d.set_item("contact", o.contact)?;
                let feet: Vec<Vec<f64>> = o.feet.iter().map(|f| f.to_vec()).collect();
                d.set_item("feet", feet)?;
                d.set_item("torso_contact", o.torso_contact)?;
                d.set_item("qpos", numpy::PyArray1::from_vec(py, o.qpos))?;
                d.set_item("qvel", numpy::PyArray1::from_vec(py, o.qvel))?;
                d.set_item("velocity", o.vel.to_vec())?;
                let d = d.unbind();
                self.last = Some(d.clone_ref(py));
                Ok(Some(d))
            }
            Ok(Answer::Finished(Ok(report))) => {
                self.report = Some(report);
                self.join();
                Ok(None)
            }
            Ok(Answer::Finished(Err(e))) => {
                self.join();
                Err(PyRuntimeError::new_err(e))
            }
            // The thread ended without a word: it panicked.
            Err(_) => {
                self.join();
                Err(PyRuntimeError::new_err(
                    "the simulation thread stopped unexpectedly (an internal error)",
                ))
            }
        }
    }

    fn join(&mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[pymethods]
impl SimSession {
    #[new]
    #[pyo3(signature = (circuit, robot, terrain = None, duration = 10.0, set = None, backend = "jit", ticks_per_step = 10, model = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        circuit: &str,
        robot: &str,
        terrain: Option<String>,
        duration: f64,
        set: Option<HashMap<String, f64>>,
        backend: &str,
        ticks_per_step: u64,
        model: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<SimSession> {
        if !(duration.is_finite() && duration > 0.0 && duration <= 1e6) {
            return Err(PyValueError::new_err(
                "`duration` must be a positive number of seconds",
            ));
        }
        if ticks_per_step == 0 {
            return Err(PyValueError::new_err("`ticks_per_step` must be at least 1"));
        }
        let compiled = Arc::new(compile_any(circuit, None)?);
        let backend_v = backend_of(backend)?;
        let robot_file = read_robot(robot)?;
        let probe = instance(&compiled, backend_v, &[]).map_err(PyRuntimeError::new_err)?;
        let set = with_robot_params(&robot_file, set);
        let sets = param_sets(probe.as_ref(), Some(&set))?;
        let names = |ports: &[PortInfo]| ports.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
        let (inputs, outputs, params) = (
            names(probe.inputs()),
            names(probe.outputs()),
            names(probe.params()),
        );
        let bool_outputs: Vec<bool> = probe
            .outputs()
            .iter()
            .map(|p| p.kind == spinal_runtime::PortKind::Bool)
            .collect();
        drop(probe);
        let (ctx, crx) = channel();
        let (atx, arx) = channel();
        let feet = robot_file.feet.clone();
        let tick_s = 1.0 / robot_file.control_hz;
        let model = robot_file
            .perturbation(&model_args(model)?)
            .map_err(|e| PyValueError::new_err(format!("{robot}: {e}")))?;
        let episode = Episode {
            model,
            compiled,
            backend: backend_v,
            sets,
            terrain: terrain.unwrap_or_else(|| robot_file.terrain.clone()),
            robot_name: robot.to_string(),
            robot: robot_file,
            duration,
            every: ticks_per_step,
        };
        let thread = std::thread::Builder::new()
            .name("spinal-sim-session".into())
            .spawn(move || run_episode(episode, crx, atx))
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the simulation: {e}")))?;
        let mut session = SimSession {
            commands: ctx,
            answers: std::sync::Mutex::new(arx),
            thread: Some(thread),
            inputs,
            outputs,
            bool_outputs,
            params,
            feet,
            tick_s,
            last: None,
            report: None,
        };
        if session.receive(py)?.is_none() {
            return Err(PyRuntimeError::new_err(
                "the simulation ended before its first control period",
            ));
        }
        Ok(session)
    }

    /// The observation after the latest control period: a dict with `t`, `inputs` (the
    /// circuit's inputs as it saw them: the sensors' values plus offsets, clamped to their
    /// ranges), `outputs` (the commands handed to the runner, residuals or replacements
    /// included, before its guards: limit, slew, finiteness), `position`,
    /// `rpy`, `velocity` (the torso's, m/s, world frame, over the last tick), `contact` (per
    /// foot), `feet` (per foot: its centre [x, y, z] in m, world frame), `torso_contact`,
    /// `qpos` and `qvel` (MuJoCo's). None once the run has ended.
    fn observe(&self, py: Python<'_>) -> Option<Py<PyDict>> {
        self.last.as_ref().map(|d| d.clone_ref(py))
    }

    /// advance(params=None, offsets=None, commands=None, replace=False) -> dict | None
    ///
    /// Runs the next control period: `params` pins parameters (`{name: value}`; derived ones
    /// follow), `offsets` are added to inputs (`{input: offset}`, replacing the previous
    /// offsets; inputs not named get 0; an offset input is clamped to its port's range),
    /// `commands` are added to the circuit's outputs (`{output: value}` for this period;
    /// `replace=True`: instead of them); the runner's guards (limit, slew, finiteness) act on
    /// the result, as on any command. Returns
    /// the new observation (its inputs as the circuit saw them), or None when the run has ended
    /// (then `report()` has the run report).
    #[pyo3(signature = (params = None, offsets = None, commands = None, replace = false))]
    fn advance(
        &mut self,
        py: Python<'_>,
        params: Option<HashMap<String, f64>>,
        offsets: Option<HashMap<String, f64>>,
        commands: Option<HashMap<String, f64>>,
        replace: bool,
    ) -> PyResult<Option<Py<PyDict>>> {
        if self.thread.is_none() {
            self.last = None;
            return Ok(None);
        }
        let mut pins = Vec::new();
        for (name, v) in params.into_iter().flatten() {
            let i = self
                .params
                .iter()
                .position(|p| *p == name)
                .ok_or_else(|| PyKeyError::new_err(format!("no parameter `{name}`")))?;
            if !v.is_finite() || (i == 0) {
                return Err(PyValueError::new_err(format!(
                    "parameter `{name}` = {v}: must be finite (and `dt` cannot change)"
                )));
            }
            pins.push((i, v));
        }
        let mut offs = vec![0.0; self.inputs.len()];
        for (name, v) in offsets.into_iter().flatten() {
            let i = self
                .inputs
                .iter()
                .position(|p| *p == name)
                .ok_or_else(|| PyKeyError::new_err(format!("no input `{name}`")))?;
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!("offset of `{name}` = {v}")));
            }
            offs[i] = v;
        }
        let mut cmds = Vec::new();
        for (name, v) in commands.into_iter().flatten() {
            let k = self
                .outputs
                .iter()
                .position(|p| *p == name)
                .ok_or_else(|| PyKeyError::new_err(format!("no output `{name}`")))?;
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!("command of `{name}` = {v}")));
            }
            if self.bool_outputs[k] {
                return Err(PyValueError::new_err(format!(
                    "`{name}` is a boolean output: it takes no joint command"
                )));
            }
            cmds.push((k, v));
        }
        cmds.sort_by_key(|c| c.0);
        if self
            .commands
            .send(Command::Step {
                params: pins,
                offsets: offs,
                commands: cmds,
                replace,
            })
            .is_err()
        {
            self.last = None;
            return self.receive(py).map(|_| None);
        }
        let r = self.receive(py)?;
        if r.is_none() {
            self.last = None;
        }
        Ok(r)
    }

    /// Ends the run (the report is then available).
    fn close(&mut self, py: Python<'_>) -> PyResult<()> {
        if self.thread.is_some() {
            let _ = self.commands.send(Command::Close);
            while self.thread.is_some() {
                self.receive(py)?;
            }
        }
        self.last = None;
        Ok(())
    }

    /// The run report (the dict of `spinal sim --json`) once the run has ended, else None.
    fn report(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        match &self.report {
            None => Ok(None),
            Some(text) => {
                let json = py.import("json")?;
                Ok(Some(json.call_method1("loads", (text.as_str(),))?.unbind()))
            }
        }
    }

    /// Names of the circuit's inputs, outputs and parameters, and the robot's feet.
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.inputs.clone()
    }
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.outputs.clone()
    }
    #[getter]
    fn param_names(&self) -> Vec<String> {
        self.params.clone()
    }
    #[getter]
    fn feet(&self) -> Vec<String> {
        self.feet.clone()
    }
    /// Seconds per controller tick.
    #[getter]
    fn tick_s(&self) -> f64 {
        self.tick_s
    }
}

impl Drop for SimSession {
    fn drop(&mut self) {
        let _ = self.commands.send(Command::Close);
        // Drain the thread's answers so that it can finish; it stops at its next tick.
        let rx = match self.answers.get_mut() {
            Ok(rx) => rx,
            Err(_) => return,
        };
        while let Ok(a) = rx.recv() {
            if matches!(a, Answer::Finished(_)) {
                break;
            }
            let _ = self.commands.send(Command::Close);
        }
        self.join();
    }
}
