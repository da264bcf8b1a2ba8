//! `spinal.Circuit`: one compiled circuit instance, run from Python.

use std::collections::HashMap;
use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use spinal_compiler::instance::instantiate;
use spinal_compiler::layout;
use spinal_compiler::pipeline::Compiled;
use spinal_runtime::{Circuit as CircuitTrait, PortInfo, PortKind, RunStop, Steps};

use crate::backend_of;

/// A compiled circuit: one running instance on the JIT or the interpreter.
///
/// `run(steps, inputs=..., set=...)` resets it and runs a whole trace in Rust, returning NumPy
/// arrays; `step(inputs)` advances it by one step for interactive use.
#[pyclass(module = "spinal._spinal", unsendable)]
pub struct Circuit {
    pub(crate) compiled: Arc<Compiled>,
    pub(crate) backend: String,
    pub(crate) inner: Box<dyn CircuitTrait + Send>,
    outputs: Vec<f64>,
    inputs: Vec<f64>,
}

/// Steps `Circuit.run` takes between two looks for Ctrl-C.
const RUN_BLOCK: usize = 1 << 16;
/// Steps per `Circuit::run` call of `Circuit.run`, each writing its rows of the trace.
const RUN_CHUNK: usize = 4096;

fn too_big(steps: usize, columns: usize) -> PyErr {
    pyo3::exceptions::PyMemoryError::new_err(format!(
        "{steps} steps x {columns} columns of float64 do not fit in memory: fewer steps"
    ))
}

fn port_dict<'py>(py: Python<'py>, p: &PortInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &p.name)?;
    d.set_item(
        "kind",
        if p.kind == PortKind::Bool {
            "bool"
        } else {
            "num"
        },
    )?;
    d.set_item("default", p.default)?;
    d.set_item("unit", p.meta.unit.clone())?;
    d.set_item("range", p.meta.range)?;
    d.set_item("limit", p.meta.limit)?;
    Ok(d)
}

impl Circuit {
    pub(crate) fn new(compiled: Compiled, backend: &str, probes: Vec<String>) -> PyResult<Circuit> {
        let ir = compiled.checked.ir();
        let mut found = Vec::new();
        for p in probes {
            match layout::find_probe(ir, &p) {
                Some(t) => found.push((p, t)),
                None => {
                    let hint =
                        spinal_compiler::suggest::hint(&p, "paths", &layout::probe_names(ir))
                            .unwrap_or_default();
                    return Err(PyKeyError::new_err(format!(
                        "probe `{p}`: no state or value has that path; {hint}"
                    )));
                }
            }
        }
        let inner = instantiate(
            &compiled.sources,
            &compiled.checked,
            &found,
            backend_of(backend)?,
        )
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let inputs = inner.inputs().iter().map(|i| i.default).collect();
        let outputs = vec![0.0; inner.outputs().len()];
        Ok(Circuit {
            compiled: Arc::new(compiled),
            backend: backend.to_string(),
            inner,
            outputs,
            inputs,
        })
    }

    pub(crate) fn param_index(&self, name: &str) -> PyResult<usize> {
        let params = self.inner.params();
        params.iter().position(|p| p.name == name).ok_or_else(|| {
            let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
            let hint =
                spinal_compiler::suggest::hint(name, "parameters", &names).unwrap_or_default();
            PyKeyError::new_err(format!("no parameter `{name}`; {hint}"))
        })
    }

    /// Pins every parameter of `set`, or none: values are checked first, and a set that would
    /// change a sub-stepped node's step count (`params::check_rates`) is undone and refused.
    fn set_params(&mut self, set: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let Some(set) = set else { return Ok(()) };
        let mut sets = Vec::new();
        for (k, v) in set.iter() {
            let name: String = k.extract()?;
            let value: f64 = v.extract()?;
            let i = self.param_index(&name)?;
            if !value.is_finite() || (i == 0 && value <= 0.0) {
                return Err(PyValueError::new_err(format!(
                    "parameter `{name}` = {value}: must be finite{}",
                    if i == 0 { " and positive" } else { "" }
                )));
            }
            sets.push((i, value));
        }
        let before: Vec<(usize, f64)> = sets
            .iter()
            .map(|&(i, _)| (i, self.inner.param_values()[i]))
            .collect();
        let ir = self.compiled.checked.ir();
        if let Err(e) = spinal_lab::apply_sets(self.inner.as_mut(), &sets, ir) {
            for &(i, v) in &before {
                self.inner.set_param(i, v);
            }
            return Err(PyValueError::new_err(e));
        }
        Ok(())
    }

    /// The input slots `name` stands for: one port, or every element of an array port.
    fn input_elements(&self, name: &str) -> PyResult<Vec<usize>> {
        let ports = self.inner.inputs();
        if let Some(i) = ports.iter().position(|p| p.name == name) {
            return Ok(vec![i]);
        }
        let e = spinal_runtime::port::array_elements(ports, name);
        if e.is_empty() {
            let names: Vec<String> = ports.iter().map(|p| p.name.clone()).collect();
            let hint = spinal_compiler::suggest::hint(name, "inputs", &names).unwrap_or_default();
            return Err(PyKeyError::new_err(format!("no input `{name}`; {hint}")));
        }
        Ok(e)
    }

    /// The inputs of `run` and their stride: defaults, then every entry of `inputs`. When
    /// every input is held (a number, or one value per element of an array port), one row
    /// with stride 0; else the steps × inputs matrix.
    fn input_matrix(
        &self,
        steps: usize,
        inputs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<(Vec<f64>, usize)> {
        let ports = self.inner.inputs();
        let n = ports.len();
        let mut held: Vec<f64> = ports.iter().map(|p| p.default).collect();
        let mut per_step: Vec<(usize, Vec<f64>)> = Vec::new();
        for (k, v) in inputs.into_iter().flatten() {
            let name: String = k.extract()?;
            let elements = self.input_elements(&name)?;
            let w = elements.len();
            // A held value replaces what an earlier entry gave the same element.
            let mut hold = |per_step: &mut Vec<(usize, Vec<f64>)>, i: usize, x: f64| {
                held[i] = x;
                per_step.retain(|(j, _)| *j != i);
            };
            if let Ok(x) = v.extract::<f64>() {
                for &i in &elements {
                    hold(&mut per_step, i, x);
                }
                continue;
            }
            let cols: Vec<Vec<f64>> = if let Ok(a) = v.extract::<PyReadonlyArray2<'_, f64>>() {
                let a = a.as_array();
                if a.shape() != [steps, w] {
                    return Err(PyValueError::new_err(format!(
                        "input `{name}`: a 2-D array must be steps x elements = {steps} x {w}, not {:?}",
                        a.shape()
                    )));
                }
                (0..w).map(|j| a.column(j).to_vec()).collect()
            } else {
                let a: Vec<f64> = match v.extract::<PyReadonlyArray1<'_, f64>>() {
                    Ok(a) => a.as_array().to_vec(),
                    Err(_) => v.extract::<Vec<f64>>().map_err(|_| {
                        PyValueError::new_err(format!(
                            "input `{name}`: a number, a 1-D array of one value per step, or \
                             (an array port) one value per element or a steps x elements array"
                        ))
                    })?,
                };
                match (w, a.len()) {
                    // A scalar port: one value per step.
                    (1, n) if n == steps => vec![a],
                    (1, n) => {
                        return Err(PyValueError::new_err(format!(
                            "input `{name}`: {n} values, expected one per step ({steps})"
                        )));
                    }
                    // An array port: a 1-D sequence is one value per element, held.
                    (w, n) if n == w => {
                        for (&i, &x) in elements.iter().zip(&a) {
                            hold(&mut per_step, i, x);
                        }
                        continue;
                    }
                    (w, n) => {
                        return Err(PyValueError::new_err(format!(
                            "input `{name}` is an array port of {w} elements: {n} values given; \
                             give one value per element, or a {steps} x {w} array for values per step"
                        )));
                    }
                }
            };
            per_step.extend(elements.iter().copied().zip(cols));
        }
        if per_step.is_empty() {
            return Ok((held, 0));
        }
        let mut m: Vec<f64> = Vec::new();
        m.try_reserve_exact(steps.saturating_mul(n))
            .map_err(|_| too_big(steps, n))?;
        for _ in 0..steps {
            m.extend_from_slice(&held);
        }
        // Later entries win, as they did when each one was written into the matrix in turn.
        for (i, col) in &per_step {
            for (t, &x) in col.iter().enumerate() {
                m[t * n + i] = x;
            }
        }
        Ok((m, n))
    }
}

#[pymethods]
impl Circuit {
    /// The circuit's name.
    #[getter]
    fn name(&self) -> String {
        self.compiled.checked.ir().name.clone()
    }

    /// "jit" or "interp".
    #[getter]
    fn backend(&self) -> String {
        self.backend.clone()
    }

    /// Input ports: a list of dicts (name, kind, default, unit, range, limit).
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for p in self.inner.inputs() {
            l.append(port_dict(py, p)?)?;
        }
        Ok(l)
    }

    /// Output ports, then probes: a list of dicts like `inputs`.
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for p in self.inner.outputs() {
            l.append(port_dict(py, p)?)?;
        }
        Ok(l)
    }

    /// Every parameter and its current value (a dict; `dt` is the step).
    #[getter]
    fn params(&self) -> HashMap<String, f64> {
        self.inner
            .params()
            .iter()
            .zip(self.inner.param_values())
            .map(|(p, &v)| (p.name.clone(), v))
            .collect()
    }

    /// The step in seconds (parameter `dt`).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.param_values()[0]
    }

    /// Pins a parameter; parameters whose defaults depend on it follow. Takes effect at once
    /// (the state is kept: call `reset()` for initial values that depend on it).
    fn set_param(&mut self, py: Python<'_>, name: &str, value: f64) -> PyResult<()> {
        let d = PyDict::new(py);
        d.set_item(name, value)?;
        self.set_params(Some(&d))
    }

    /// Back to the initial state (pinned parameters stay).
    fn reset(&mut self) {
        self.inner.reset();
        self.inputs = self.inner.inputs().iter().map(|i| i.default).collect();
    }

    /// Every state slot by name (`<tick>` is the step counter).
    fn state(&self) -> HashMap<String, f64> {
        self.inner
            .state_names()
            .iter()
            .map(|n| n.into_owned())
            .zip(self.inner.state_values().iter().copied())
            .collect()
    }

    /// step(inputs=None) -> numpy.ndarray
    ///
    /// One step. `inputs` maps input names to values (an array port: one number for every
    /// element, or one per element); inputs not given keep their last value (their default at
    /// first). Returns the outputs (then probes) after the step; a non-finite value raises.
    #[pyo3(signature = (inputs = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        inputs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        for (k, v) in inputs.into_iter().flatten() {
            let name: String = k.extract()?;
            let elements = self.input_elements(&name)?;
            let values: Vec<f64> = match v.extract::<f64>() {
                Ok(x) => vec![x; elements.len()],
                Err(_) => v.extract::<Vec<f64>>().map_err(|_| {
                    PyValueError::new_err(format!(
                        "input `{name}`: a number, or one value per element of an array port"
                    ))
                })?,
            };
            if values.len() != elements.len() {
                return Err(PyValueError::new_err(format!(
                    "input `{name}`: {} values for {} elements",
                    values.len(),
                    elements.len()
                )));
            }
            for (&i, x) in elements.iter().zip(values) {
                self.inputs[i] = x;
            }
        }
        self.inner.step(&self.inputs, &mut self.outputs);
        if let Err(e) = self.inner.check_finite() {
            return Err(PyValueError::new_err(format!(
                "`{}` became {} (the circuit produced a non-finite value)",
                e.variable, e.value
            )));
        }
        if let Some(k) = self.outputs.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "output `{}` became {} (the circuit produced a non-finite value)",
                self.inner.outputs()[k].name,
                self.outputs[k]
            )));
        }
        Ok(PyArray1::from_slice(py, &self.outputs))
    }

    /// run(steps, inputs=None, set=None) -> dict[str, numpy.ndarray]
    ///
    /// Resets the circuit, pins the parameters in `set` (they stay pinned), and runs `steps`
    /// steps entirely in Rust. `inputs` maps input names to a number (held), a 1-D array with
    /// one value per step, or, for an array port such as `hip`, one value per element or a
    /// steps x elements array; inputs not given keep their defaults. Returns `{"t": times,
    /// output or probe name: values, ...}`, one entry per step (the state after each step).
    /// A non-finite value stops the run with a ValueError naming it and the step.
    #[pyo3(signature = (steps, inputs = None, set = None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        steps: usize,
        inputs: Option<&Bound<'py, PyDict>>,
        set: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if steps > 100_000_000 {
            return Err(PyValueError::new_err("`steps` must be at most 100000000"));
        }
        self.set_params(set)?;
        self.reset();
        let (m, in_stride) = self.input_matrix(steps, inputs)?;
        let n_out = self.inner.outputs().len();
        let dt = self.dt();
        let inner = &mut self.inner;
        let outputs = &mut self.outputs;
        // The whole run in Rust: no per-step Python work. The compiled `run` writes every
        // step's outputs straight into one steps x outputs trace, whose columns NumPy gets as
        // views (no copy). Every step's outputs and states are checked, as `spinal run` checks
        // them.
        let mut trace = spinal_runtime::columns::zeroed(steps.saturating_mul(n_out))
            .map_err(|_| too_big(steps, n_out))?;
        let mut times =
            spinal_runtime::columns::column(steps).map_err(|_| too_big(steps, n_out))?;
        // Without the GIL (other Python threads go on), in blocks of steps, each one
        // `Circuit::run` call (compiled code steps the block in one call and checks every
        // step); between blocks the GIL is taken back briefly to look for Ctrl-C, which ends
        // the run after a whole block of steps with KeyboardInterrupt (the circuit stays at that step).
        let (failed, interrupted) = py.detach(|| {
            let (mut t, mut unchecked) = (0, 0);
            while t < steps {
                let n = (steps - t).min(RUN_CHUNK);
                let r = inner.run(Steps {
                    steps: n,
                    inputs: &m[t * in_stride..],
                    in_stride,
                    trace: &mut trace[t * n_out..(t + n) * n_out],
                });
                let (good, stop) = match r {
                    Ok(()) => (n, None),
                    // The failing step's row is kept, as `step` returns it.
                    Err(RunStop::NonFinite { step, error }) => {
                        (step + 1, Some((t + step + 1, error)))
                    }
                    Err(RunStop::Buffers(why)) => unreachable!("the run's own buffers: {why}"),
                };
                if good > 0 {
                    let last = (t + good - 1) * n_out;
                    outputs.copy_from_slice(&trace[last..last + n_out]);
                }
                if stop.is_some() {
                    return (stop, None);
                }
                t += n;
                unchecked += n;
                if t < steps && unchecked >= RUN_BLOCK {
                    unchecked = 0;
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        return (None, Some(e));
                    }
                }
            }
            (None, None)
        });
        if let Some(e) = interrupted {
            return Err(e);
        }
        if let Some((step, e)) = failed {
            // As `step` says it: an output is named as one.
            let what = if self.inner.outputs().iter().any(|o| o.name == e.variable) {
                "output "
            } else {
                ""
            };
            return Err(PyValueError::new_err(format!(
                "{what}`{}` became {} at step {step}: the circuit produced a non-finite value",
                e.variable, e.value
            )));
        }
        let out = PyDict::new(py);
        times.extend((1..=steps).map(|k| k as f64 * dt));
        out.set_item("t", times.into_pyarray(py))?;
        if n_out > 0 {
            let rows = numpy::ndarray::Array2::from_shape_vec((steps, n_out), trace)
                .map_err(|e| PyValueError::new_err(format!("the run's trace: {e}")))?
                .into_pyarray(py);
            let all = pyo3::types::PySlice::full(py);
            for (k, p) in self.inner.outputs().iter().enumerate() {
                out.set_item(&p.name, rows.get_item((&all, k))?)?;
            }
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "<spinal.Circuit {} on {}: {} inputs, {} outputs, {} parameters>",
            self.compiled.checked.ir().name,
            self.backend,
            self.inner.inputs().len(),
            self.inner.outputs().len(),
            self.inner.params().len()
        )
    }
}
