//! Batched sweeps: `L` parameter sets as the lanes of one compiled kernel. The swept circuit
//! becomes a node array `lane[i in 0..L]` of a generated wrapper circuit, so the JIT runs the
//! lanes as one vector loop (two per `f64x2` iteration); lane `k`'s parameters are
//! `lane[k].NAME`, its signals the probes `lane[k].SIGNAL`. A lane computes exactly what a
//! standalone instance computes (same operations on the same values; `tests/sweep.rs` compares
//! the rows bit for bit), and stops alone: a non-finite value ends its row, not the others'.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use spinal_compiler::check::Checked;
use spinal_compiler::ir::{DelayId, EntityRef, StateId};
use spinal_compiler::layout::{self, Probe};
use spinal_compiler::pipeline::{self, Compiled, Options};
use spinal_compiler::sources::Loader;
use spinal_runtime::Circuit;

use crate::sweep::{Axis, Metric, Row, count, point};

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

/// Why a sweep cannot run as lanes (it then runs one instance per kernel).
pub fn unbatchable(single: &Checked, axes: &[Axis]) -> Option<&'static str> {
    if axes.iter().any(|a| a.name == "dt") {
        return Some("`dt` is swept (every lane shares the wrapper's time step)");
    }
    if !matches!(
        single.ir().exprs[single.ir().params[single.ir().dt_param()].default].kind,
        spinal_compiler::ir::ExprKind::Const(_)
    ) {
        return Some("its `dt` is not a constant");
    }
    None
}

/// Compiles the wrapper of `single` (compiled from `file`) with `lanes` lanes.
/// `signals` are the names the metrics read (outputs or paths of the standalone circuit).
pub fn compile(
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
                (b, single_layout.slot_names[slot].clone())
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
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<Row> {
    let total = count(axes);
    let lanes = batch.lanes;
    let chunks = total.div_ceil(lanes);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let mut rows: Vec<Option<Row>> = vec![None; total];
    let out_rows = std::sync::Mutex::new(&mut rows);
    let ns = batch.n_signals;
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                let Some(mut c) = make() else { return };
                let inputs: Vec<f64> = c.inputs().iter().map(|i| i.default).collect();
                let n_out = c.outputs().len();
                let first_probe = n_out - lanes * ns;
                let mut outputs = vec![0.0; n_out];
                let mut rec: Vec<Vec<f64>> = vec![Vec::with_capacity(steps as usize); lanes * ns];
                loop {
                    let chunk = next.fetch_add(1, Ordering::Relaxed);
                    if chunk >= chunks {
                        break;
                    }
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
                    rec.iter_mut().for_each(Vec::clear);
                    let mut stopped: Vec<Option<String>> = vec![None; lanes];
                    let mut running = live;
                    for step in 1..=steps {
                        c.step(&inputs, &mut outputs);
                        let state = c.state_values();
                        for k in 0..live {
                            if stopped[k].is_some() {
                                continue;
                            }
                            let bad = batch.slots[k]
                                .iter()
                                .find(|(slot, _)| !state[*slot].is_finite());
                            let out = &outputs[first_probe + k * ns..first_probe + (k + 1) * ns];
                            stopped[k] = match bad {
                                Some((slot, name)) => {
                                    Some(format!("`{name}` was {} at step {step}", state[*slot]))
                                }
                                None => out.iter().position(|v| !v.is_finite()).map(|j| {
                                    format!(
                                        "`{}` was {} at step {step}",
                                        signal_name(batch, j),
                                        out[j]
                                    )
                                }),
                            };
                            if stopped[k].is_some() {
                                running -= 1;
                                continue;
                            }
                            for (j, v) in out.iter().enumerate() {
                                rec[k * ns + j].push(*v);
                            }
                        }
                        if running == 0 {
                            break;
                        }
                    }
                    let mut guard = out_rows.lock().expect("no thread panics while holding it");
                    for k in 0..live {
                        let row: Row = metrics
                            .iter()
                            .zip(signals)
                            .map(|(m, sig)| match &stopped[k] {
                                Some(why) => Err(why.clone()),
                                None => {
                                    let cols: Vec<&[f64]> =
                                        sig.iter().map(|&j| &rec[k * ns + j][..]).collect();
                                    m.measure(&cols)
                                }
                            })
                            .collect();
                        guard[first + k] = Some(row);
                    }
                    drop(guard);
                    progress(done.fetch_add(live, Ordering::Relaxed) + live);
                }
            });
        }
    });
    rows.into_iter()
        .map(|r| r.unwrap_or_else(|| vec![Err("not run".into()); metrics.len()]))
        .collect()
}

/// The standalone name of lane 0's signal `j` (`lane[0].y` → `y`).
fn signal_name(batch: &Batch, j: usize) -> &str {
    let p = &batch.probes[j].0;
    p.split_once("].").map_or(p.as_str(), |(_, rest)| rest)
}
