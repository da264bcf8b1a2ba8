//! `spinal.sweep`: `spinal_cli::sweep` from Python.

use std::collections::HashMap;

use numpy::IntoPyArray;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spinal_cli::sweep::{self as cli_sweep, Axis, Metric};
use spinal_compiler::instance::instantiate;

use crate::backend_of;
use crate::circuit::Circuit;

/// Serves the files a circuit was compiled from out of its source map (source text given to
/// `compile` has no file), anything else from the file system.
struct SourcesFirst {
    files: HashMap<std::path::PathBuf, String>,
    fs: spinal_cli::FsLoader,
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
#[pyo3(signature = (circuit, params, steps, metrics, threads = None, lanes = 16))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    circuit: &Circuit,
    params: &Bound<'py, PyDict>,
    steps: u64,
    metrics: Vec<String>,
    threads: Option<usize>,
    lanes: usize,
) -> PyResult<Bound<'py, PyDict>> {
    if lanes == 0 || lanes > 4096 {
        return Err(PyValueError::new_err("`lanes` must be between 1 and 4096"));
    }
    if steps == 0 || steps > 100_000_000 {
        return Err(PyValueError::new_err(
            "`steps` must be between 1 and 100000000",
        ));
    }
    let metrics: Vec<Metric> = metrics
        .iter()
        .map(|m| cli_sweep::metric(m))
        .collect::<Result<_, _>>()
        .map_err(PyValueError::new_err)?;
    if metrics.is_empty() {
        return Err(PyValueError::new_err(
            "give at least one metric, e.g. \"period(y)\"",
        ));
    }
    let mut axes = Vec::new();
    for (k, v) in params.iter() {
        axes.push(Axis {
            name: k.extract()?,
            values: v.extract::<Vec<f64>>()?,
        });
    }
    let total = cli_sweep::count(&axes);
    if total == 0 || total > 10_000_000 {
        return Err(PyValueError::new_err(format!(
            "{total} parameter sets: between 1 and 10000000"
        )));
    }
    let compiled = &circuit.compiled;
    let (probes, signals) =
        cli_sweep::signals(&compiled.checked, &metrics).map_err(PyKeyError::new_err)?;
    let mut param_ix = Vec::new();
    for ax in &axes {
        let i = circuit.param_index(&ax.name)?;
        if i == 0 && ax.values.iter().any(|&v| v <= 0.0) {
            return Err(PyValueError::new_err(
                "`dt` must be a positive number of seconds",
            ));
        }
        if ax.values.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "`{}`: values must be finite",
                ax.name
            )));
        }
        param_ix.push(i);
    }
    let backend = backend_of(&circuit.backend)?;
    // The batched kernel, compiled from the circuit's own sources (kept in memory).
    let lanes = lanes.min(total);
    let batch = if lanes > 1 {
        let root = compiled.sources.files[0].path.clone();
        let mut loader = SourcesFirst {
            files: compiled
                .sources
                .files
                .iter()
                .map(|f| (f.path.clone(), f.text.clone()))
                .collect(),
            fs: spinal_cli::FsLoader::from_env(),
        };
        let prepared = spinal_cli::sweep_lanes::prepare(
            &root,
            &mut loader,
            &compiled.checked,
            &probes,
            &signals,
            &axes,
            lanes,
        );
        match prepared {
            Ok(b) => Some(b),
            Err(why) => {
                // As the CLI's note: the sweep still runs, one instance per kernel.
                let msg = std::ffi::CString::new(format!("one instance per kernel: {why}"))
                    .unwrap_or_default();
                PyErr::warn(
                    py,
                    &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(),
                    &msg,
                    1,
                )?;
                None
            }
        }
    } else {
        None
    };
    let per_kernel = batch.as_ref().map_or(1, |(b, _)| b.lanes);
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 256)
        .min(total.div_ceil(per_kernel));
    let n_signals: usize = metrics.iter().map(|m| m.signals.len()).sum();
    let bytes = (steps as f64) * (n_signals as f64) * ((threads * per_kernel) as f64) * 8.0;
    if bytes > 4.0 * (1u64 << 30) as f64 {
        return Err(pyo3::exceptions::PyMemoryError::new_err(format!(
            "{steps} steps x {n_signals} signals x {threads} threads x {per_kernel} lanes needs \
             {:.1} GiB of samples (at most 4): fewer steps, threads or lanes",
            bytes / (1u64 << 30) as f64
        )));
    }
    let rows = match &batch {
        Some((b, lane_signals)) => {
            let make = spinal_cli::sweep_lanes::maker(b, backend).map_err(PyValueError::new_err)?;
            py.detach(|| {
                spinal_cli::sweep_lanes::run(
                    b,
                    &*make,
                    &axes,
                    &metrics,
                    lane_signals,
                    steps,
                    threads,
                    &|_| {},
                )
            })
        }
        None => {
            let make = || instantiate(&compiled.sources, &compiled.checked, &probes, backend).ok();
            py.detach(|| {
                cli_sweep::run(
                    &make,
                    &axes,
                    &param_ix,
                    &metrics,
                    &signals,
                    steps,
                    threads,
                    &|_| {},
                )
            })
        }
    };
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
