//! `spinal.sweep`: `spinal_lab::sweep` from Python.

use std::collections::HashMap;

use numpy::IntoPyArray;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spinal_lab::sweep::{self as cli_sweep, Axis, Metric};
use spinal_lab::sweep_engine::{self, Refused, Request};

use crate::backend_of;
use crate::circuit::Circuit;

/// Serves the files a circuit was compiled from out of its source map (source text given to
/// `compile` has no file), anything else from the file system.
struct SourcesFirst {
    files: HashMap<std::path::PathBuf, String>,
    fs: spinal_lab::FsLoader,
}

impl spinal_compiler::sources::Loader for SourcesFirst {
    fn load(&mut self, path: &std::path::Path) -> std::io::Result<Vec<u8>> {
        match self.files.get(path) {
            Some(t) => Ok(t.clone().into_bytes()),
            None => self.fs.load(path),
        }
    }
    fn resolve_import(&mut self, from: &std::path::Path, target: &str) -> std::path::PathBuf {
        self.fs.resolve_import(from, target)
    }
}

/// sweep(circuit, params, steps, metrics, threads=None, lanes=16) -> dict[str, numpy.ndarray]
///
/// Runs `circuit` (a `Circuit`, on its backend) once for every parameter set of the Cartesian
/// product of `params` (a dict from parameter names to sequences of values; the first varies
/// slowest), `steps` steps each, on `threads` threads (default: every core), and measures each
/// run with `metrics` — the measures of `expect` in a test block: `"period(y)"`,
/// `"amplitude(torque) from 20000"`, `"correlation(a, b)"`, ... on outputs or any probe path.
/// Returns one array per swept parameter and per metric (NaN where a metric could not be
/// measured), and `"errors"`: for each metric, the first reason it could not be (or None).
/// Parameters not swept follow their defaults; inputs keep theirs. `lanes` parameter sets run
/// as the lanes of one compiled kernel (as `spinal sweep --lanes`; the same numbers as one
/// instance per kernel, `lanes=1`).
#[pyfunction]
#[pyo3(signature = (circuit, params, steps, metrics, threads = None, lanes = 16, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    circuit: &Circuit,
    params: &Bound<'py, PyDict>,
    steps: u64,
    metrics: Vec<String>,
    threads: Option<usize>,
    lanes: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let metrics: Vec<Metric> = metrics
        .iter()
        .map(|m| cli_sweep::metric(m))
        .collect::<Result<_, _>>()
        .map_err(PyValueError::new_err)?;
    let mut axes = Vec::new();
    for (k, v) in params.iter() {
        axes.push(Axis {
            name: k.extract()?,
            values: v.extract::<Vec<f64>>()?,
        });
    }
    let compiled = &circuit.compiled;
    // Names that are not there are KeyErrors; everything else the engine checks.
    cli_sweep::signals(&compiled.checked, &metrics).map_err(PyKeyError::new_err)?;
    for ax in &axes {
        circuit.param_index(&ax.name)?;
    }
    let root = compiled.sources.files[0].path.clone();
    let req = Request {
        compiled,
        root: &root,
        axes: &axes,
        metrics: &metrics,
        steps,
        threads,
        lanes,
        backend: backend_of(&circuit.backend)?,
    };
    // The batched kernel is compiled from the circuit's own sources (kept in memory).
    let mut loader = SourcesFirst {
        files: compiled
            .sources
            .files
            .iter()
            .map(|f| (f.path.clone(), f.text.clone()))
            .collect(),
        fs: spinal_lab::FsLoader::from_env(),
    };
    let refused = |e: Refused| match e {
        Refused::Memory(m) => pyo3::exceptions::PyMemoryError::new_err(m),
        other => PyValueError::new_err(other.to_string()),
    };
    let plan = sweep_engine::plan(&req, &mut loader).map_err(refused)?;
    if let Some(note) = &plan.note {
        // As the CLI's note: the sweep still runs, one instance per kernel.
        let msg = std::ffi::CString::new(note.as_str()).unwrap_or_default();
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(),
            &msg,
            1,
        )?;
    }
    let total = plan.total;
    let mut report = crate::progress::Progress::new(progress, total as f64);
    let rows = py.detach(|| sweep_engine::run(&req, &plan, &mut |done| report.report(done as f64)));
    // A callback's exception (or Ctrl-C) first: it is why a stopped sweep stopped.
    report.finish()?;
    let rows = rows.map_err(refused)?;
    let out = PyDict::new(py);
    for (a, ax) in axes.iter().enumerate() {
        let col: Vec<f64> = (0..total).map(|k| cli_sweep::point(&axes, k)[a]).collect();
        out.set_item(&ax.name, col.into_pyarray(py))?;
    }
    let mut errors: HashMap<String, Option<String>> = HashMap::new();
    for (j, m) in metrics.iter().enumerate() {
        let mut first = None;
        let col: Vec<f64> = rows
            .iter()
            .enumerate()
            .map(|(k, r)| match &r[j] {
                Ok(v) => *v,
                Err(e) => {
                    first.get_or_insert_with(|| format!("instance {k}: {e}"));
                    f64::NAN
                }
            })
            .collect();
        out.set_item(&m.text, col.into_pyarray(py))?;
        errors.insert(m.text.clone(), first);
    }
    out.set_item("errors", errors)?;
    Ok(out)
}
