//! The one sweep engine `spinal sweep` and Python's `spinal.sweep` both call: it checks a
//! request (parameter values, sub-stepped nodes' step counts, memory), compiles the batched
//! kernel when the sweep allows one ([`crate::sweep_lanes`], specialised with the swept
//! parameters free), and runs every parameter set on worker threads while the calling thread
//! reports progress — workers never write to the terminal, so a caller holding the terminal's
//! lock cannot deadlock them.

use std::path::Path;

use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::ir::EntityRef;
use spinal_compiler::layout::Probe;
use spinal_compiler::pipeline::Compiled;
use spinal_compiler::sources::Loader;

use crate::sweep::{self, Axis, Metric, Row};
use crate::sweep_lanes::{self, Batch};

/// Most parameter sets one sweep runs.
pub const MAX_SETS: usize = 10_000_000;
/// Most samples a sweep keeps at once (every thread's measured signals), in bytes.
pub const MAX_SAMPLE_BYTES: f64 = 4.0 * (1u64 << 30) as f64;

/// What to sweep: a compiled circuit, its swept parameters and the metrics to measure.
pub struct Request<'a> {
    pub compiled: &'a Compiled,
    /// The file the circuit was compiled from (the batched kernel is compiled beside it).
    pub root: &'a Path,
    pub axes: &'a [Axis],
    pub metrics: &'a [Metric],
    pub steps: u64,
    /// Worker threads; `None`: every core.
    pub threads: Option<usize>,
    /// Parameter sets per kernel (1: one instance per kernel).
    pub lanes: usize,
    pub backend: Backend,
}

/// Why a sweep did not run.
#[derive(Debug, PartialEq)]
pub enum Refused {
    /// The request itself is wrong (a name, a value, a count): a usage error.
    Request(String),
    /// It would keep more samples than [`MAX_SAMPLE_BYTES`].
    Memory(String),
    /// The circuit could not be instantiated.
    Instance(String),
    /// The progress callback stopped the sweep.
    Stopped(crate::work_queue::Stopped),
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refused::Request(m) | Refused::Memory(m) | Refused::Instance(m) => f.write_str(m),
            Refused::Stopped(s) => s.fmt(f),
        }
    }
}

/// A checked sweep, ready to run.
pub struct Plan {
    probes: Vec<(String, Probe)>,
    signals: Vec<Vec<usize>>,
    params: Vec<usize>,
    batch: Option<(Batch, Vec<Vec<usize>>)>,
    /// Why the batched kernel is not used, when lanes were asked for.
    pub note: Option<String>,
    pub threads: usize,
    pub per_kernel: usize,
    pub total: usize,
}

/// Checks `req` and prepares its kernel. `loader` reads the circuit's files again for the
/// batched kernel's wrapper.
pub fn plan(req: &Request<'_>, loader: &mut dyn Loader) -> Result<Plan, Refused> {
    use Refused::Request as Bad;
    if req.steps == 0 || req.steps > 100_000_000 {
        return Err(Bad("`steps` must be between 1 and 100000000".into()));
    }
    if req.metrics.is_empty() {
        return Err(Bad(
            "give at least one metric, e.g. `--metric 'period(y)'`".into()
        ));
    }
    if req.lanes == 0 || req.lanes > 4096 {
        return Err(Bad("`lanes` must be between 1 and 4096".into()));
    }
    let total = sweep::count(req.axes);
    if total == 0 || total > MAX_SETS {
        return Err(Bad(format!(
            "{total} parameter sets: between 1 and {MAX_SETS}"
        )));
    }
    let checked = &req.compiled.checked;
    let ir = checked.ir();
    let (probes, signals) = sweep::signals(checked, req.metrics).map_err(Bad)?;
    let names: Vec<String> = ir.params.values().map(|p| p.path.clone()).collect();
    let mut params = Vec::new();
    for ax in req.axes {
        let Some(i) = names.iter().position(|p| *p == ax.name) else {
            let hint =
                spinal_compiler::suggest::hint(&ax.name, "parameters", &names).unwrap_or_default();
            return Err(Bad(format!("no parameter `{}`; {hint}", ax.name)));
        };
        if ax.values.iter().any(|v| !v.is_finite()) {
            return Err(Bad(format!("`{}`: values must be finite", ax.name)));
        }
        if i == 0 && ax.values.iter().any(|&v| v <= 0.0) {
            return Err(Bad("`dt` must be a positive number of seconds".into()));
        }
        params.push(i);
    }
    let instance = |backend| {
        instantiate(&req.compiled.sources, checked, &probes, backend)
            .map_err(|e| Refused::Instance(e.to_string()))
    };
    let _ = instance(req.backend)?;
    // Only circuits with nodes of their own step need the check (and its instance).
    if ir.rates.iter().any(|r| r.dt.index() != 0) {
        check_rates(req, &params, instance(Backend::Interp)?)?;
    }
    let lanes = req.lanes.min(total);
    let (batch, note) = if lanes > 1 {
        match sweep_lanes::prepare(
            req.root, loader, checked, &probes, &signals, req.axes, lanes,
        ) {
            Ok(b) => (Some(b), None),
            Err(why) => (None, Some(format!("one instance per kernel: {why}"))),
        }
    } else {
        (None, None)
    };
    let per_kernel = batch.as_ref().map_or(1, |(b, _)| b.lanes);
    let threads = req
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 256)
        .min(total.div_ceil(per_kernel).max(1));
    let n_signals: usize = req.metrics.iter().map(|m| m.signals.len()).sum();
    let bytes = (req.steps as f64) * (n_signals as f64) * (threads * per_kernel) as f64 * 8.0;
    if bytes > MAX_SAMPLE_BYTES {
        return Err(Refused::Memory(format!(
            "{} steps x {n_signals} signals x {threads} threads x {per_kernel} lanes needs \
             {:.1} GiB of samples (at most 4): fewer steps, threads or lanes",
            req.steps,
            bytes / (1u64 << 30) as f64
        )));
    }
    Ok(Plan {
        probes,
        signals,
        params,
        batch,
        note,
        threads,
        per_kernel,
        total,
    })
}

/// Every parameter set keeps each sub-stepped node's compiled step count
/// ([`spinal_compiler::params::check_rates`]), checked on one interpreter instance.
fn check_rates(
    req: &Request<'_>,
    params: &[usize],
    mut probe: Box<dyn spinal_runtime::Circuit>,
) -> Result<(), Refused> {
    let ir = req.compiled.checked.ir();
    for k in 0..sweep::count(req.axes) {
        let set: Vec<(usize, f64)> = params
            .iter()
            .copied()
            .zip(sweep::point(req.axes, k))
            .collect();
        crate::apply_sets(probe.as_mut(), &set, ir)
            .map_err(|e| Refused::Request(format!("parameter set {k}: {e}")))?;
    }
    Ok(())
}

/// Runs the plan; `progress(done)` is called on this thread, about ten times a second, and
/// stops the sweep by answering `Break` ([`Refused::Stopped`]).
pub fn run(
    req: &Request<'_>,
    plan: &Plan,
    progress: &mut dyn FnMut(usize) -> crate::work_queue::Keep,
) -> Result<Vec<Row>, Refused> {
    let checked = &req.compiled.checked;
    let rows = match &plan.batch {
        Some((b, lane_signals)) => {
            let make = sweep_lanes::maker(b, req.backend).map_err(Refused::Instance)?;
            sweep_lanes::run(
                b,
                &*make,
                req.axes,
                req.metrics,
                lane_signals,
                req.steps,
                plan.threads,
                progress,
            )
        }
        None => {
            let make = || {
                instantiate(&req.compiled.sources, checked, &plan.probes, req.backend)
                    .ok()
                    .map(|c| c as Box<dyn spinal_runtime::Circuit>)
            };
            sweep::run(
                &make,
                req.axes,
                &plan.params,
                req.metrics,
                &plan.signals,
                req.steps,
                plan.threads,
                progress,
            )
        }
    };
    rows.map_err(Refused::Stopped)
}
