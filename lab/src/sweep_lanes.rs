//! Batched sweeps: `L` parameter sets as the lanes of one compiled kernel. The swept circuit
//! becomes a node array `lane[i in 0..L]` of a generated wrapper circuit, so the JIT runs the
//! lanes as one vector loop (two per `f64x2` iteration); lane `k`'s parameters are
//! `lane[k].NAME`, its signals the probes `lane[k].SIGNAL`. A lane computes exactly what a
//! standalone instance computes (same operations on the same values; `tests/sweep.rs` compares
//! the rows bit for bit), and stops alone: a non-finite value ends its row, not the others'.

use std::path::{Path, PathBuf};

use spinal_compiler::check::Checked;
use spinal_compiler::codegen::{self, JitCircuit, JitOptions, OptLevel};
use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::ir::{DelayId, EntityRef, StateId};
use spinal_compiler::layout::{self, Probe};
use spinal_compiler::pipeline::{self, Compiled, Options};
use spinal_compiler::sources::Loader;
use spinal_runtime::Circuit;

use crate::sweep::{Axis, Metric, Row, count, point};
use crate::work_queue::{Keep, Queue, Stopped};

/// Lanes per kernel unless `--lanes` says otherwise.
pub const DEFAULT_LANES: usize = 16;

/// Name of the generated wrapper circuit.
const WRAPPER: &str = "SpinalSweepLanes";

/// Serves the wrapper from memory beside the swept file; everything else from `inner`.
struct WithWrapper<'l> {
    inner: &'l mut dyn Loader,
    path: PathBuf,
    text: String,
}

impl Loader for WithWrapper<'_> {
    fn load(&mut self, path: &Path) -> std::io::Result<Vec<u8>> {
        if path == self.path {
            Ok(self.text.clone().into_bytes())
        } else {
            self.inner.load(path)
        }
    }
    fn resolve_import(&mut self, from: &Path, target: &str) -> PathBuf {
        self.inner.resolve_import(from, target)
    }
}

/// The swept circuit compiled as `lanes` lanes, with the probes the metrics read.
pub struct Batch {
    pub compiled: Compiled,
    pub lanes: usize,
    /// `params[lane][axis]`: the parameter index of each axis in each lane.
    pub params: Vec<Vec<usize>>,
    /// The probes, lane-major: lane `k`'s signal `s` is output `k * n_signals + s`.
    pub probes: Vec<(String, Probe)>,
    /// The original circuit's signals the metrics read, in probe order.
    pub n_signals: usize,
    /// For each lane, its state slots in the standalone circuit's slot order, with their
    /// standalone names (so a lane reports the variable a standalone instance would).
    pub slots: Vec<Vec<(usize, String)>>,
}

/// The batched form of a sweep: the batch, and each metric's signals as indices among the
/// batch's signals. `single` was compiled from `file`; `probes` and `signals` are what
/// [`crate::sweep::signals`] gave for it. `Err`: why the sweep runs one instance per kernel.
pub fn prepare(
    file: &Path,
    loader: &mut dyn Loader,
    single: &Checked,
    probes: &[(String, Probe)],
    signals: &[Vec<usize>],
    axes: &[Axis],
    lanes: usize,
) -> Result<(Batch, Vec<Vec<usize>>), String> {
    if axes.iter().any(|a| a.name == "dt") {
        return Err("`dt` is swept (every lane shares the wrapper's time step)".into());
    }
    let single_layout = layout::Layout::new(single, probes);
    // The signals in the order a lone instance checks them (outputs, then probes).
    let mut used: Vec<usize> = signals.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let names: Vec<String> = used
        .iter()
        .map(|&u| single_layout.outputs[u].name.clone())
        .collect();
    let lane_signals = signals
        .iter()
        .map(|v| {
            v.iter()
                .map(|u| used.iter().position(|x| x == u).unwrap_or(0))
                .collect()
        })
        .collect();
    let batch = compile(file, loader, single, &single_layout, axes, &names, lanes)?;
    Ok((batch, lane_signals))
}

/// Compiles the wrapper of `single` (compiled from `file`) with `lanes` lanes.
/// `signals` are the names the metrics read (outputs or paths of the standalone circuit).
fn compile(
    file: &Path,
    loader: &mut dyn Loader,
    single: &Checked,
    single_layout: &layout::Layout,
    axes: &[Axis],
    signals: &[String],
    lanes: usize,
) -> Result<Batch, String> {
    let ir = single.ir();
    let dt = match ir.exprs[ir.params[ir.dt_param()].default].kind {
        spinal_compiler::ir::ExprKind::Const(v) => v,
        _ => return Err("its `dt` is not a constant".into()),
    };
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or("the file has no name")?;
    let text = format!(
        "import \"{name}\"\ncircuit {WRAPPER} {{\n    dt = {dt:?}\n    integrator = {}\n    node lane[i in 0..{lanes}] = {}() {{ dt = dt }}\n}}\n",
        ir.integrator.name(),
        ir.name
    );
    let path = file.with_file_name(format!("<{WRAPPER}>.circuit"));
    let mut wl = WithWrapper {
        inner: loader,
        path: path.clone(),
        text,
    };
    let compiled = pipeline::compile(&path, &mut wl, &Options::default()).map_err(|f| {
        let first = f
            .diags
            .first()
            .map(|d| d.message.clone())
            .unwrap_or_default();
        format!("the lanes wrapper did not compile: {first}")
    })?;
    let bir = compiled.checked.ir();
    let param_index = |p: &str| bir.params.iter().position(|(_, x)| x.path == p);
    let mut params = Vec::with_capacity(lanes);
    let mut probes = Vec::new();
    for k in 0..lanes {
        let mut row = Vec::new();
        for a in axes {
            let p = format!("lane[{k}].{}", a.name);
            row.push(param_index(&p).ok_or_else(|| format!("no parameter `{p}`"))?);
        }
        params.push(row);
        for s in signals {
            let p = format!("lane[{k}].{s}");
            let probe = layout::find_probe(bir, &p).ok_or_else(|| format!("no signal `{p}`"))?;
            probes.push((p, probe));
        }
    }
    // Lane `k` holds the standalone circuit's states and delay lines, in their order, at
    // `k * count + id` (the wrapper declares none of its own).
    let blayout = layout::Layout::new(&compiled.checked, &probes);
    let (n_s, n_d) = (ir.states.len(), ir.delays.len());
    if bir.states.len() != lanes * n_s || bir.delays.len() != lanes * n_d {
        return Err("the lanes do not hold the circuit's states one to one".into());
    }
    let mut order: Vec<(usize, usize, usize)> = Vec::new(); // (standalone slot, kind, id/offset)
    for (s, _) in ir.states.iter() {
        order.push((single_layout.state_slot[s] as usize, 0, s.index()));
    }
    for (d, dl) in ir.delays.iter() {
        let h = single_layout.delay_head[d] as usize;
        for off in 0..=dl.len as usize {
            order.push((h + off, 1, d.index() * (1 << 32) + off));
        }
    }
    order.sort_unstable();
    let mut slots = Vec::with_capacity(lanes);
    for k in 0..lanes {
        let v = order
            .iter()
            .map(|&(slot, kind, id)| {
                let b = if kind == 0 {
                    blayout.state_slot[StateId::new(k * n_s + id)] as usize
                } else {
                    let (d, off) = (id >> 32, id & ((1 << 32) - 1));
                    blayout.delay_head[DelayId::new(k * n_d + d)] as usize + off
                };
                (b, single_layout.slot_names.name(slot))
            })
            .collect();
        slots.push(v);
    }
    Ok(Batch {
        compiled,
        lanes,
        params,
        probes,
        n_signals: signals.len(),
        slots,
    })
}

/// Makes one instance of a batch (called once per thread).
pub type Maker<'a> = Box<dyn Fn() -> Option<Box<dyn Circuit>> + Sync + 'a>;

/// Makes the batch's instances. On the JIT, the kernel is compiled once, at Cranelift's
/// `speed` level (its loop is where the time goes), and specialised: every parameter that no
/// lane sweeps is folded in as a constant, the swept ones stay loads, so setting them compiles
/// nothing.
pub fn maker(batch: &Batch, backend: Backend) -> Result<Maker<'_>, String> {
    let checked = &batch.compiled.checked;
    match backend {
        Backend::Interp => Ok(Box::new(move || {
            instantiate(
                &batch.compiled.sources,
                checked,
                &batch.probes,
                Backend::Interp,
            )
            .ok()
            .map(|c| c as Box<dyn Circuit>)
        })),
        Backend::Jit(opts) => {
            let layout = std::sync::Arc::new(layout::Layout::new(checked, &batch.probes));
            let mut free = vec![false; checked.ir().params.len()];
            for &p in batch.params.iter().flatten() {
                free[p] = true;
            }
            let opts = JitOptions {
                opt_level: OptLevel::Speed,
                ..opts
            };
            let code = codegen::compile_specialized(checked, &layout, &opts, &free)
                .map_err(|e| e.to_string())?;
            let code = std::sync::Arc::new(code);
            Ok(Box::new(move || {
                let c = JitCircuit::new(code.clone(), checked.clone(), layout.clone()).ok()?;
                Some(Box::new(c) as Box<dyn Circuit>)
            }))
        }
    }
}

/// Runs every parameter set of `axes`, `batch.lanes` at a time per kernel, on `threads`
/// threads. `signals[j]` lists, per signal of metric `j`, its index among the batch's signals.
/// Rows are exactly [`crate::sweep::run`]'s.
#[allow(clippy::too_many_arguments)]
pub fn run(
    batch: &Batch,
    make: &(dyn Fn() -> Option<Box<dyn Circuit>> + Sync),
    axes: &[Axis],
    metrics: &[Metric],
    signals: &[Vec<usize>],
    steps: u64,
    threads: usize,
    progress: &mut dyn FnMut(usize) -> Keep,
) -> Result<Vec<Row>, Stopped> {
    let total = count(axes);
    let lanes = batch.lanes;
    let queue = Queue::new(total.div_ceil(lanes));
    let mut rows: Vec<Option<Row>> = vec![None; total];
    let out_rows = std::sync::Mutex::new(&mut rows);
    let ns = batch.n_signals;
    crate::work_queue::on_threads(
        threads,
        &queue,
        &|| {
            let Some(mut c) = make() else { return };
            let inputs: Vec<f64> = c.inputs().iter().map(|i| i.default).collect();
            let n_out = c.outputs().len();
            let first_probe = n_out - lanes * ns;
            let mut outputs = vec![0.0; n_out];
            let mut block = vec![0.0; crate::sweep::RUN_BLOCK * n_out];
            // Every step's probes of every lane, as the kernel wrote them (lane-major).
            let mut rec: Vec<f64> = Vec::with_capacity(steps as usize * lanes * ns);
            let mut column: Vec<Vec<f64>> = vec![Vec::with_capacity(steps as usize); ns];
            while let Some(chunk) = queue.take() {
                let first = chunk * lanes;
                let live = lanes.min(total - first);
                // Lanes past the last set repeat it (their rows are dropped).
                for (k, lane_params) in batch.params.iter().enumerate() {
                    let set = point(axes, first + k.min(live - 1));
                    for (&p, v) in lane_params.iter().zip(set) {
                        c.set_param(p, v);
                    }
                }
                c.reset();
                rec.clear();
                let mut lanes_run = LaneRun {
                    stopped: vec![None; lanes],
                    recorded: vec![0; lanes],
                    running: live,
                    live,
                };
                let mut sink = LaneSink {
                    run: &mut lanes_run,
                    batch,
                    first_probe,
                    rec: &mut rec,
                };
                crate::sweep::run_steps(
                    &mut *c,
                    &inputs,
                    steps,
                    &mut block,
                    &mut outputs,
                    &mut sink,
                );
                let LaneRun {
                    stopped, recorded, ..
                } = lanes_run;
                let mut guard = out_rows.lock().expect("no thread panics while holding it");
                let stride = lanes * ns;
                for k in 0..live {
                    if stopped[k].is_none() {
                        for (j, col) in column.iter_mut().enumerate() {
                            col.clear();
                            col.extend(
                                rec.iter()
                                    .skip(k * ns + j)
                                    .step_by(stride)
                                    .take(recorded[k]),
                            );
                        }
                    }
                    let row: Row = metrics
                        .iter()
                        .zip(signals)
                        .map(|(m, sig)| match &stopped[k] {
                            Some(why) => Err(why.clone()),
                            None => {
                                let cols: Vec<&[f64]> =
                                    sig.iter().map(|&j| &column[j][..]).collect();
                                m.measure(&cols)
                            }
                        })
                        .collect();
                    guard[first + k] = Some(row);
                }
                drop(guard);
                queue.finished(live);
            }
        },
        progress,
    )?;
    Ok(rows
        .into_iter()
        .map(|r| r.unwrap_or_else(|| vec![Err("not run".into()); metrics.len()]))
        .collect())
}

/// The lanes of one kernel while it runs: which stopped (and why), the steps recorded for each.
struct LaneRun {
    stopped: Vec<Option<String>>,
    /// Steps recorded for each lane (those before it stopped).
    recorded: Vec<usize>,
    running: usize,
    /// Lanes holding a parameter set (the rest pad the kernel).
    live: usize,
}

impl LaneRun {
    /// After one step: stops the lanes whose state or probes became non-finite, scrubs the
    /// states of stopped and padding lanes, records the probes. `false` when no lane runs.
    fn after_step(
        &mut self,
        c: &mut dyn Circuit,
        batch: &Batch,
        step: u64,
        outputs: &[f64],
        first_probe: usize,
        rec: &mut Vec<f64>,
    ) -> bool {
        let (lanes, live, ns) = (batch.lanes, self.live, batch.n_signals);
        let stopped = &mut self.stopped;
        // Fast path: the whole state finite (stopped and padding lanes are scrubbed to finite
        // values, so they never keep it on the slow path).
        if !all_finite(c.state_values()) {
            let state = c.state_values();
            for (k, stop) in stopped.iter_mut().enumerate().take(live) {
                if stop.is_some() {
                    continue;
                }
                if let Some((slot, name)) = batch.slots[k]
                    .iter()
                    .find(|(slot, _)| !state[*slot].is_finite())
                {
                    *stop = Some(format!("`{name}` was {} at step {step}", state[*slot]));
                    self.running -= 1;
                }
            }
            let bad: Vec<usize> = (0..lanes)
                .filter(|&k| k >= live || stopped[k].is_some())
                .flat_map(|k| batch.slots[k].iter().map(|x| x.0))
                .filter(|&slot| !c.state_values()[slot].is_finite())
                .collect();
            for slot in bad {
                c.set_state_value(slot, 0.0);
            }
        }
        let probes_out = &outputs[first_probe..];
        if !all_finite(probes_out) {
            for k in 0..live {
                if stopped[k].is_some() {
                    continue;
                }
                let out = &probes_out[k * ns..(k + 1) * ns];
                if let Some(j) = out.iter().position(|v| !v.is_finite()) {
                    stopped[k] = Some(format!(
                        "`{}` was {} at step {step}",
                        signal_name(batch, j),
                        out[j]
                    ));
                    self.running -= 1;
                }
            }
        }
        for (rec_k, stop) in self.recorded.iter_mut().zip(stopped.iter()).take(live) {
            if stop.is_none() {
                *rec_k = step as usize;
            }
        }
        rec.extend_from_slice(probes_out);
        self.running > 0
    }
}

/// The steps of one kernel's lanes (`crate::sweep::run_steps`): on the fast path every lane
/// runs; after a non-finite step, [`LaneRun::after_step`] stops and scrubs lanes.
struct LaneSink<'a> {
    run: &'a mut LaneRun,
    batch: &'a Batch,
    first_probe: usize,
    rec: &'a mut Vec<f64>,
}

impl crate::sweep::StepSink for LaneSink<'_> {
    fn good(&mut self, step: u64, outputs: &[f64]) {
        self.rec.extend_from_slice(&outputs[self.first_probe..]);
        let live = self.run.live;
        self.run.recorded[..live].fill(step as usize);
    }
    fn after(&mut self, c: &mut dyn Circuit, step: u64, outputs: &[f64]) -> bool {
        self.run
            .after_step(c, self.batch, step, outputs, self.first_probe, self.rec)
    }
}

/// Whether every value is finite, without an early exit (so it vectorises): `x - x` is `+0`
/// for a finite `x` and NaN for an infinite or NaN one, and NaN survives the sums.
#[allow(clippy::eq_op)] // `x - x` is the point
fn all_finite(xs: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let chunks = xs.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..4 {
            acc[i] += c[i] - c[i];
        }
    }
    let mut t = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for v in rest {
        t += v - v;
    }
    t == 0.0
}

/// The standalone name of lane 0's signal `j` (`lane[0].y` → `y`).
fn signal_name(batch: &Batch, j: usize) -> &str {
    let p = &batch.probes[j].0;
    p.split_once("].").map_or(p.as_str(), |(_, rest)| rest)
}
