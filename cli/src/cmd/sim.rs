//! `spinal sim CIRCUIT --robot ROBOT.toml`: a circuit on a simulated robot; see [`crate::sim`].
use std::io::Write;

use spinal_compiler::sources::Loader;

use crate::args::*;
#[cfg(feature = "viewer")]
use crate::cmd::view::ViewLink;

/// Without the viewer there is no window to link to.
#[cfg(not(feature = "viewer"))]
pub(crate) enum ViewLink {}

#[cfg(not(feature = "viewer"))]
impl ViewLink {
    fn scene(&self, _xml: String, _torso: String) {
        match *self {}
    }
    fn stopped(&self) -> bool {
        match *self {}
    }
    fn after_tick(&self, _body: &spinal_sim::BodySample) {
        match *self {}
    }
}
use crate::{ParamMiss, param_index, param_sets, usage};

pub fn sim_cmd(
    a: SimArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    sim_cmd_with(a, loader, stdout, stderr, None)
}

/// `spinal sim`, or with `view` the simulation of `spinal view` (paced to real time, its poses
/// handed to the window, ended when the window closes).
pub(crate) fn sim_cmd_with(
    a: SimArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
    view: Option<&ViewLink>,
) -> i32 {
    if !(a.run.duration.is_finite() && a.run.duration > 0.0 && a.run.duration <= 1e6) {
        return usage(stderr, "`--duration` must be a positive number of seconds");
    }
    let holds = match a.run.sensor_holds() {
        Ok(h) => h,
        Err(e) => return usage(stderr, &e),
    };
    let video = match video_spec(&a.video) {
        Ok(v) => v,
        Err(e) => return usage(stderr, &e),
    };
    let Some((robot, terrain, compiled)) = crate::load_robot_run(&a.run, loader, stderr) else {
        return 1;
    };
    let fixed = match a.run.fixed_commands() {
        Ok(f) => f,
        Err(e) => return usage(stderr, &e),
    };
    let model = match robot.perturbation(&a.run.model) {
        Ok(m) => m,
        Err(e) => return usage(stderr, &e),
    };
    let backend = backend_of(a.backend, OptArg::Speed);
    let Some(mut circuit) = crate::instantiate_or_report(&compiled, backend, stderr) else {
        return 1;
    };
    let swaps = match crate::reload::parse_swaps(&a.reload.swap_to) {
        Ok(s) => s,
        Err(e) => return usage(stderr, &e),
    };
    for h in &holds {
        if !circuit.inputs().iter().any(|p| p.name == h.port) {
            let inputs: Vec<String> = circuit.inputs().iter().map(|p| p.name.clone()).collect();
            let hint =
                spinal_compiler::suggest::hint(&h.port, "inputs", &inputs).unwrap_or_default();
            return usage(
                stderr,
                &format!(
                    "`--sensor-fault`: the circuit has no input `{}`; {hint}",
                    h.port
                ),
            );
        }
    }
    let names: Vec<String> = circuit.params().iter().map(|p| p.name.clone()).collect();
    // The robot file's `[params]` first, so that `--set` overrides them.
    let mut from_robot = Vec::new();
    for (name, &v) in &robot.params {
        let why = match param_index(name, v, &names) {
            Ok(i) => {
                from_robot.push((i, v));
                continue;
            }
            Err(ParamMiss::NonPositiveDt) => "`dt` must be a positive number of seconds".into(),
            Err(ParamMiss::Unknown { hint }) => {
                format!("the circuit has no such parameter; {hint}")
            }
        };
        let _ = writeln!(
            stderr,
            "error: `{}`: `[params]` sets `{name} = {v}`: {why}",
            a.run.robot.display()
        );
        return 1;
    }
    if !robot.params.is_empty() {
        let listed: Vec<String> = robot
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        let _ = writeln!(stderr, "note: the robot file sets {}", listed.join(", "));
    }
    let sets = match param_sets(&a.run.sets, &names) {
        Ok(sets) => from_robot.into_iter().chain(sets).collect::<Vec<_>>(),
        Err(e) => return usage(stderr, &e),
    };
    let named_sets: Vec<(String, f64)> = sets.iter().map(|&(i, v)| (names[i].clone(), v)).collect();
    if let Err(e) = crate::apply_sets(circuit.as_mut(), &sets, compiled.checked.ir()) {
        return usage(stderr, &e);
    }
    circuit.reset();
    // `--input`: one value per input (a later flag wins), inside the port's plausible range
    // (outside it the runner would fault on it, or swap in the default).
    let mut inputs: Vec<(usize, f64)> = Vec::new();
    for s in &a.input_values {
        match crate::cmd::run::input_assignment(s, circuit.inputs()) {
            Ok(set) => {
                for (i, v) in set {
                    let p = &circuit.inputs()[i];
                    if let Some((lo, hi)) = p.meta.range
                        && !(lo..=hi).contains(&v)
                    {
                        return usage(
                            stderr,
                            &format!(
                                "`--input {s}`: {} = {v} is outside its range {lo}..{hi}",
                                p.name
                            ),
                        );
                    }
                    inputs.retain(|&(j, _)| j != i);
                    inputs.push((i, v));
                }
            }
            Err(e) => return usage(stderr, &e),
        }
    }
    // Hot reload: the runner drives a `Reloadable`, the session swaps in new instances.
    let reloading = a.reload.watch || !swaps.is_empty();
    let (mut reloadable, mut session, mut plain) = if reloading {
        let (r, mut w) =
            crate::reload::Watcher::new(a.run.file.clone(), circuit, backend, named_sets);
        w.set_circuit(a.run.circuit.clone());
        (
            Some(r),
            Some(crate::reload::Session::new(w, swaps, a.reload.watch)),
            None,
        )
    } else {
        (None, None, Some(circuit))
    };
    let mut hook = |tick: u64, body: &spinal_sim::body::BodySample| {
        if let Some(s) = session.as_mut() {
            s.after_tick(tick, loader);
        }
        if let Some(v) = view {
            v.after_tick(body);
        }
    };
    if let Some(v) = view {
        match robot.scene(&terrain, model.seed) {
            Ok(xml) => v.scene(xml, robot.torso.clone()),
            Err(e) => {
                let _ = writeln!(stderr, "error: {}: {e}", a.run.robot.display());
                return 1;
            }
        }
    }
    let Ok(mut file) = crate::record_file(a.record.as_deref(), stderr) else {
        return 1;
    };
    // Ctrl-C ends the run at the next tick, with its report (the safe state sent).
    let signals = crate::drive::signal_count();
    let baseline = signals.load(std::sync::atomic::Ordering::SeqCst);
    let interrupted = || {
        signals.load(std::sync::atomic::Ordering::SeqCst) != baseline
            || view.is_some_and(|v| v.stopped())
    };
    let run = crate::sim::SimRun {
        robot: &robot,
        robot_name: a.run.robot.display().to_string(),
        terrain,
        duration_s: a.run.duration,
        holds,
        inputs,
        fixed,
        model,
        on_tick: if reloading || view.is_some() {
            Some(&mut hook)
        } else {
            None
        },
        stop: Some(&interrupted),
        physics_thread: true,
        record_state: a.record_state,
        video,
    };
    let mut record = file.as_mut().map(|f| crate::record::Record::new(f));
    // The progress line rewrites itself with `\r`: only on a terminal.
    let mut quiet = std::io::sink();
    let status: &mut dyn Write = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        &mut *stderr
    } else {
        &mut quiet
    };
    let running: &mut dyn spinal_runtime::Circuit = match (reloadable.as_mut(), plain.as_mut()) {
        (Some(r), _) => r,
        (None, Some(c)) => c.as_mut(),
        (None, None) => unreachable!("one of the two is set"),
    };
    let result = crate::sim::simulate(running, run, record.as_mut(), status);
    let ticks = result.as_ref().ok().map(|r| r.ticks);
    let log: &mut dyn Write = if a.json { &mut *stderr } else { &mut *stdout };
    crate::reload::Session::print_log(session.as_ref(), ticks, log);
    let finished = record.map(crate::record::Record::finish);
    let recorded = crate::record_closed(finished, file.as_ref(), a.record.as_deref());
    match result {
        Ok(report) => {
            // With `--json`, stdout is the JSON line alone (the human report goes to stderr).
            if a.json {
                let _ = write!(stderr, "{report}");
                let _ = writeln!(stdout, "{}", report.json());
            } else {
                let _ = write!(stdout, "{report}");
            }
            let mut code = match (&report.fault, report.stopped) {
                (Some(_), _) => 1,
                (None, true) => 130,
                (None, false) => 0,
            };
            // On stderr: stdout is the report, the same with and without a video.
            match &report.video {
                Some(Ok(v)) => {
                    let _ = writeln!(stderr, "video: {v}");
                }
                Some(Err(e)) => {
                    let _ = writeln!(stderr, "error: the video: {e}");
                    code = code.max(1);
                }
                None => {}
            }
            crate::record_outcome(recorded, code, stderr)
        }
        Err(e) => {
            let _ = writeln!(stderr, "error: {}: {e}", a.run.robot.display());
            1
        }
    }
}

/// The clip `--video` asks for, checked (its file's type, size, rate and times).
pub(crate) fn video_spec(a: &VideoArgs) -> Result<Option<spinal_sim::video::VideoSpec>, String> {
    let Some(path) = &a.video else {
        return Ok(None);
    };
    let (width, height) = spinal_sim::video::parse_size(&a.video_size)?;
    let spec = spinal_sim::video::VideoSpec {
        path: path.clone(),
        width,
        height,
        fps: a.fps,
        camera: a.camera.parse().map_err(|e| format!("`--camera`: {e}"))?,
        from_s: a.video_from,
        to_s: a.video_to,
        overlay: !a.no_overlay,
    };
    spec.check()?;
    Ok(Some(spec))
}
