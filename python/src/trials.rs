//! `spinal.trials`: `spinal trials` from Python, through the same engine
//! (`spinal_lab::trials`): the table as NumPy arrays and the summary as a dict.

use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spinal_lab::robot_file;
use spinal_lab::success::Condition;
use spinal_lab::trials::{self as engine, Campaign, TableRow, Vary};

use crate::{backend_of, compile_any};

/// trials(circuit, robot, trials=20, seed=0, duration=10.0, terrain=None, set=None, model=None,
///        vary=None, success="!fell", compare=None, threads=None, backend="jit", indices=None,
///        grid=None, fixed=None, sensor_faults=None, columns=None)
///        -> (dict[str, numpy.ndarray | list], dict)
///
/// Runs `trials` perturbed robots as `spinal trials` does: `vary` maps keys (model keys such as
/// `"mass"`, or circuit parameters) to `(lo, hi)` drawn uniformly per trial from its seed;
/// `model` maps model keys to values for every trial (`{"sensor_noise": 0}`); `compare` is a
/// dict of parameters for a second, paired arm. Returns the table (one entry per trial and
/// arm: `trial`, `seed`, `arm`, each varied key, `success`, `fell`, `fell_at_s`,
/// `distance_m`, `mean_speed_mps`, `min_torso_height_m`, `fault`, `replay`) and the summary
/// (`spinal trials --json`'s object). `indices` runs only those trials of the campaign (what a
/// Ray task runs): their rows are the whole campaign's rows. `grid` (`[("mass", [0.9, 1.0,
/// 1.1])]`) runs every point of a grid instead of random draws, as `--grid`; `trials` is then
/// a multiple of its points. `fixed` (`[("actuator/belt", -0.15)]`) holds commands the
/// circuit does not drive, as `--fixed` (after the robot file's `[fixed]`); `sensor_faults`
/// (`["piezo_l=4095@10"]`) holds inputs from a time on, as `--sensor-fault`; `columns`
/// (`["roll_std_rad", "phase_L2"]`) adds each expression's value on every run's report as a
/// column named by its text, as `--column`.
#[pyfunction]
#[pyo3(signature = (circuit, robot, trials = 20, seed = 0, duration = 10.0, terrain = None,
    set = None, model = None, vary = None, success = "!fell", compare = None, threads = None,
    backend = "jit", indices = None, grid = None, fixed = None, sensor_faults = None,
    columns = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn trials<'py>(
    py: Python<'py>,
    circuit: &str,
    robot: &str,
    trials: usize,
    seed: u64,
    duration: f64,
    terrain: Option<String>,
    set: Option<Vec<(String, f64)>>,
    model: Option<&Bound<'py, PyDict>>,
    vary: Option<Vec<(String, (f64, f64))>>,
    success: &str,
    compare: Option<Vec<(String, f64)>>,
    threads: Option<usize>,
    backend: &str,
    indices: Option<Vec<usize>>,
    grid: Option<Vec<(String, Vec<f64>)>>,
    fixed: Option<Vec<(String, f64)>>,
    sensor_faults: Option<Vec<String>>,
    columns: Option<Vec<String>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Bound<'py, PyDict>, Py<PyAny>)> {
    if !(duration.is_finite() && duration > 0.0 && duration <= 1e5) {
        return Err(PyValueError::new_err(
            "`duration` must be a positive number of seconds",
        ));
    }
    let compiled = compile_any(circuit, None)?;
    let robot_file =
        robot_file::read(std::path::Path::new(robot)).map_err(PyValueError::new_err)?;
    let success = Condition::parse(success).map_err(PyValueError::new_err)?;
    let columns =
        Condition::columns(&columns.unwrap_or_default()).map_err(PyValueError::new_err)?;
    let model_args = crate::session::model_args(model)?;
    let vary: Vec<Vary> = vary
        .unwrap_or_default()
        .into_iter()
        .map(|(key, (lo, hi))| {
            if lo.is_finite() && hi.is_finite() && lo <= hi {
                Ok(Vary { key, lo, hi })
            } else {
                Err(PyValueError::new_err(format!(
                    "`vary` of `{key}`: expected (lo, hi) with lo <= hi"
                )))
            }
        })
        .collect::<PyResult<_>>()?;
    let backend_v = backend_of(backend)?;
    let campaign = Campaign {
        compiled: &compiled,
        circuit_path: circuit.to_string(),
        circuit_name: None,
        robot: &robot_file,
        robot_path: robot.to_string(),
        terrain: terrain.unwrap_or_else(|| robot_file.terrain.clone()),
        duration_s: duration,
        sets: set.unwrap_or_default(),
        model: model_args,
        fixed: fixed.unwrap_or_default(),
        holds: sensor_faults
            .unwrap_or_default()
            .iter()
            .map(|s| spinal_runtime::run::SensorHold::parse(s))
            .collect::<Result<_, _>>()
            .map_err(PyValueError::new_err)?,
        vary,
        grid: grid
            .unwrap_or_default()
            .into_iter()
            .map(|(name, values)| spinal_lab::sweep::Axis { name, values })
            .collect(),
        trials,
        seed,
        success,
        columns,
        compare: compare.filter(|c| !c.is_empty()),
        threads: threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .clamp(1, 256),
        backend: backend_v,
        backend_name: if backend == "jit" { "jit" } else { "interp" },
        // In this process: the Python package ships no `spinal` executable to run trials in.
    };
    engine::check(&campaign).map_err(PyValueError::new_err)?;
    let indices: Vec<usize> = indices.unwrap_or_else(|| (0..trials).collect());
    if let Some(&bad) = indices.iter().find(|&&k| k >= trials) {
        return Err(PyValueError::new_err(format!(
            "index {bad} is not a trial of a campaign of {trials}"
        )));
    }
    // Counted in trials (a paired trial is both its runs).
    let mut report = crate::progress::Progress::new(progress, indices.len() as f64);
    let results = py.detach(|| {
        engine::run_indices(&campaign, &indices, &mut |done| report.report(done as f64))
    });
    // The callback's exception (or Ctrl-C) is why a stopped campaign stopped.
    report.finish()?;
    let Ok(results) = results else {
        unreachable!("only a failed report stops the trials")
    };
    let rows = engine::table(&results, &campaign.columns);
    let t = PyDict::new(py);
    let ints = |f: &dyn Fn(&TableRow) -> u64| rows.iter().map(f).collect::<Vec<u64>>();
    t.set_item("trial", ints(&|r| r.trial as u64).into_pyarray(py))?;
    t.set_item("seed", ints(&|r| r.seed).into_pyarray(py))?;
    t.set_item("arm", rows.iter().map(|r| r.arm).collect::<Vec<_>>())?;
    for (k, key) in engine::keys(&campaign).iter().enumerate() {
        let col: Vec<f64> = rows.iter().map(|r| r.drawn[k]).collect();
        t.set_item(key, col.into_pyarray(py))?;
    }
    let bools = |f: &dyn Fn(&TableRow) -> bool| rows.iter().map(f).collect::<Vec<bool>>();
    t.set_item("success", bools(&|r| r.success).into_pyarray(py))?;
    t.set_item("fell", bools(&|r| r.fell.unwrap_or(true)).into_pyarray(py))?;
    let floats = |f: &dyn Fn(&TableRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    t.set_item("fell_at_s", floats(&|r| r.fell_at_s).into_pyarray(py))?;
    t.set_item("distance_m", floats(&|r| r.distance_m).into_pyarray(py))?;
    t.set_item(
        "mean_speed_mps",
        floats(&|r| r.mean_speed_mps).into_pyarray(py),
    )?;
    t.set_item(
        "min_torso_height_m",
        floats(&|r| r.min_torso_height_m).into_pyarray(py),
    )?;
    // The `columns`, then `onsets_NAME` of every monitored flag the reports count.
    for (k, name) in engine::per_run_names(&results, &campaign.columns)
        .iter()
        .enumerate()
    {
        t.set_item(name, floats(&|r| r.per_run[k].1).into_pyarray(py))?;
    }
    t.set_item(
        "fault",
        rows.iter().map(|r| r.fault.clone()).collect::<Vec<_>>(),
    )?;
    t.set_item(
        "replay",
        rows.iter().map(|r| r.replay.clone()).collect::<Vec<_>>(),
    )?;
    let summary = engine::summary_json(&campaign, &results).to_string();
    let json = py.import("json")?;
    Ok((t, json.call_method1("loads", (summary,))?.unbind()))
}

/// param_values(circuit, robot, names, set=None) -> list[float]
///
/// The values the runs of `spinal.trials(circuit, robot, set=set)` give the named parameters:
/// the circuit's defaults, then the robot file's `[params]`, then `set` (where `spinal.tune`
/// starts its search, as `spinal tune` does).
#[pyfunction]
#[pyo3(signature = (circuit, robot, names, set = None))]
pub fn param_values(
    circuit: &str,
    robot: &str,
    names: Vec<String>,
    set: Option<Vec<(String, f64)>>,
) -> PyResult<Vec<f64>> {
    let compiled = compile_any(circuit, None)?;
    let robot_file =
        robot_file::read(std::path::Path::new(robot)).map_err(PyValueError::new_err)?;
    let campaign = Campaign {
        compiled: &compiled,
        circuit_path: circuit.to_string(),
        circuit_name: None,
        robot: &robot_file,
        robot_path: robot.to_string(),
        terrain: robot_file.terrain.clone(),
        duration_s: 1.0,
        sets: set.unwrap_or_default(),
        model: Vec::new(),
        fixed: Vec::new(),
        holds: Vec::new(),
        vary: Vec::new(),
        grid: Vec::new(),
        trials: 1,
        seed: 0,
        success: Condition::parse("!fell").map_err(PyValueError::new_err)?,
        columns: Vec::new(),
        compare: None,
        threads: 1,
        backend: backend_of("interp")?,
        backend_name: "interp",
    };
    engine::param_values(&campaign, &names).map_err(PyValueError::new_err)
}

/// The robot file's model values (`[values.NAME]`): each name's `default`, `range` and `set`
/// targets and `source`. `spinal.trials(model={NAME: V})` sets one; `spinal.tune` tunes them
/// beside circuit parameters.
#[pyfunction]
pub fn model_values<'py>(py: Python<'py>, robot: &str) -> PyResult<Bound<'py, PyDict>> {
    let robot_file =
        robot_file::read(std::path::Path::new(robot)).map_err(PyValueError::new_err)?;
    let out = PyDict::new(py);
    for (name, line) in &robot_file.values {
        let d = PyDict::new(py);
        d.set_item("default", line.default)?;
        d.set_item("range", (line.range[0], line.range[1]))?;
        d.set_item("set", line.set.clone())?;
        d.set_item("source", line.source.clone())?;
        out.set_item(name, d)?;
    }
    Ok(out)
}
