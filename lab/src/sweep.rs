//! `spinal sweep`: one circuit, many parameter sets, every core. Each parameter set is an
//! instance of the same compiled code (the JIT compiles once per process), stepped for a number
//! of steps; metrics in the harness's vocabulary are measured on its outputs or probes, and each
//! instance becomes one CSV row: `instance`, the swept parameters, the metrics.
//!
//! A value list is `p=v`, `p=a:b:n` (n values from a to b inclusive, evenly spaced) or
//! `p=v1,v2,...`; several `--set`s span their Cartesian product, the first varying slowest.

use spinal_compiler::layout::{self, Probe};
use spinal_compiler::measure;
use spinal_runtime::{Circuit, RunStop, Steps};

use crate::work_queue::{Keep, Queue, Stopped, on_threads};

/// Steps per `Circuit::run` call of a sweep's instance.
pub(crate) const RUN_BLOCK: usize = 1024;

/// One swept parameter and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: String,
    pub values: Vec<f64>,
}

/// Parses `NAME=SPEC` (see the module docs).
pub fn axis(s: &str) -> Result<Axis, String> {
    let bad =
        |why: &str| format!("`--set {s}`: {why}; expected NAME=V, NAME=A:B:N or NAME=V1,V2,...");
    let (name, spec) = s.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let num = |t: &str| -> Result<f64, String> {
        let v: f64 = t
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{t}` is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad("values must be finite"))
        }
    };
    let values = if let Some((a, rest)) = spec.split_once(':') {
        let (b, n) = rest
            .split_once(':')
            .ok_or_else(|| bad("a range needs A:B:N"))?;
        let (a, b) = (num(a)?, num(b)?);
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N must be a whole number"))?;
        if n == 0 || n > 10_000_000 {
            return Err(bad("N must be between 1 and 10000000"));
        }
        if n == 1 {
            vec![a]
        } else {
            (0..n)
                .map(|k| a + (b - a) * (k as f64) / ((n - 1) as f64))
                .collect()
        }
    } else {
        spec.split(',').map(num).collect::<Result<_, _>>()?
    };
    Ok(Axis {
        name: name.trim().to_string(),
        values,
    })
}

/// The number of parameter sets the axes span.
pub fn count(axes: &[Axis]) -> usize {
    axes.iter().map(|a| a.values.len()).product()
}

/// Parameter set `k` of the product (the last axis varies fastest).
pub fn point(axes: &[Axis], mut k: usize) -> Vec<f64> {
    let mut out = vec![0.0; axes.len()];
    for (i, a) in axes.iter().enumerate().rev() {
        out[i] = a.values[k % a.values.len()];
        k /= a.values.len();
    }
    out
}

/// What a metric measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Period,
    Frequency,
    Amplitude,
    Mean,
    Max,
    Min,
    Final,
    Correlation,
    PhaseLag,
}

/// `KIND(SIGNAL[, SIGNAL]) [from A] [to B]`, steps 1-based and inclusive.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    pub text: String,
    pub kind: Kind,
    pub signals: Vec<String>,
    pub from: Option<u64>,
    pub to: Option<u64>,
}

pub fn metric(s: &str) -> Result<Metric, String> {
    let bad = |why: String| {
        format!(
            "`--metric {s}`: {why}; expected e.g. `period(y)`, `amplitude(osc.u_e) from 2000`, \
             `correlation(a, b) from 1000 to 5000`"
        )
    };
    let open = s.find('(').ok_or_else(|| bad("no `(`".into()))?;
    let close = s.find(')').ok_or_else(|| bad("no `)`".into()))?;
    let name = s[..open].trim();
    let kind = match name {
        "period" => Kind::Period,
        "frequency" => Kind::Frequency,
        "amplitude" => Kind::Amplitude,
        "mean" => Kind::Mean,
        "max" => Kind::Max,
        "min" => Kind::Min,
        "final" => Kind::Final,
        "correlation" => Kind::Correlation,
        "phase_lag" => Kind::PhaseLag,
        other => {
            return Err(bad(format!(
                "unknown measure `{other}` (period, frequency, amplitude, mean, max, min, \
                 final, correlation, phase_lag)"
            )));
        }
    };
    let signals: Vec<String> = s[open + 1..close]
        .split(',')
        .map(|x| x.trim().to_string())
        .collect();
    let two = matches!(kind, Kind::Correlation | Kind::PhaseLag);
    if signals.iter().any(String::is_empty) || signals.len() != if two { 2 } else { 1 } {
        return Err(bad(format!(
            "`{name}` takes {} signal{}",
            if two { 2 } else { 1 },
            if two { "s" } else { "" }
        )));
    }
    let mut from = None;
    let mut to = None;
    let words: Vec<&str> = s[close + 1..].split_whitespace().collect();
    let mut i = 0;
    while i < words.len() {
        let v = words.get(i + 1).and_then(|w| w.parse::<u64>().ok());
        match (words[i], v) {
            ("from", Some(v)) => from = Some(v),
            ("to", Some(v)) => to = Some(v),
            _ => {
                return Err(bad(format!(
                    "`{}` is not `from STEP` or `to STEP`",
                    words[i..].join(" ")
                )));
            }
        }
        i += 2;
    }
    Ok(Metric {
        text: s.trim().to_string(),
        kind,
        signals,
        from,
        to,
    })
}

impl Metric {
    /// The metric on recorded columns (`cols[k]` is signal `k`'s samples, step 1 first).
    pub fn measure(&self, cols: &[&[f64]]) -> Result<f64, String> {
        let n = cols[0].len();
        let a = self.from.map_or(0, |f| (f.max(1) - 1) as usize).min(n);
        let b = self.to.map_or(n, |t| (t as usize).min(n)).max(a);
        let x = &cols[0][a..b];
        if x.is_empty() {
            return Err("no samples in the window".into());
        }
        let named = |r: Result<f64, measure::MeasureError>| r.map_err(|e| e.to_string());
        match self.kind {
            Kind::Period => named(measure::period(x)),
            Kind::Frequency => named(measure::frequency(x)),
            Kind::Amplitude => Ok(measure::amplitude(x)),
            Kind::Mean => Ok(measure::mean(x)),
            Kind::Max => Ok(x.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
            Kind::Min => Ok(x.iter().copied().fold(f64::INFINITY, f64::min)),
            Kind::Final => Ok(x[x.len() - 1]),
            Kind::Correlation => named(measure::correlation(x, &cols[1][a..b])),
            Kind::PhaseLag => named(measure::phase_lag(x, &cols[1][a..b])),
        }
    }
}

/// The signals the metrics read: for each metric, the output index of each of its signals.
/// Outputs are found by name; any other path becomes a probe recorded after the outputs
/// (returned, to instantiate the circuit with). `Err`: a signal that names nothing.
#[allow(clippy::type_complexity)]
pub fn signals(
    checked: &spinal_compiler::check::Checked,
    metrics: &[Metric],
) -> Result<(Vec<(String, Probe)>, Vec<Vec<usize>>), String> {
    let ir = checked.ir();
    let outputs: Vec<String> = layout::Layout::new(checked, &[])
        .outputs
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let mut probes: Vec<(String, Probe)> = Vec::new();
    let mut signals: Vec<Vec<usize>> = Vec::new();
    for m in metrics {
        let mut ix = Vec::new();
        for s in &m.signals {
            if let Some(k) = outputs.iter().position(|o| o == s) {
                ix.push(k);
            } else if let Some(k) = probes.iter().position(|(p, _)| p == s) {
                ix.push(outputs.len() + k);
            } else if let Some(p) = layout::find_probe(ir, s) {
                probes.push((s.clone(), p));
                ix.push(outputs.len() + probes.len() - 1);
            } else {
                let mut names = outputs.clone();
                names.extend(layout::probe_names(ir));
                let hint = spinal_compiler::suggest::hint(s, "signals", &names).unwrap_or_default();
                return Err(format!(
                    "metric `{}`: no output or path `{s}`; {hint}",
                    m.text
                ));
            }
        }
        signals.push(ix);
    }
    Ok((probes, signals))
}

/// One instance's row: its metrics (`Err`: why it could not be measured, or why the run stopped).
pub type Row = Vec<Result<f64, String>>;

/// What a sweep does with each step of [`run_steps`].
pub(crate) trait StepSink {
    /// A step of the fast path: every state and output finite.
    fn good(&mut self, step: u64, outputs: &[f64]);
    /// A step from the first one with a non-finite value on; `false` ends the run.
    fn after(&mut self, c: &mut dyn Circuit, step: u64, outputs: &[f64]) -> bool;
}

/// Steps `c` `steps` times (steps 1 to `steps`) with constant `inputs`: blocks of
/// [`RUN_BLOCK`] steps per `Circuit::run` call while every step is finite, each handed to
/// `sink.good`; from the first step that is not (which `run` names), one step at a time, each
/// handed to `sink.after`. `block` holds `RUN_BLOCK` rows of outputs, `outputs` one.
pub(crate) fn run_steps(
    c: &mut dyn Circuit,
    inputs: &[f64],
    steps: u64,
    block: &mut [f64],
    outputs: &mut [f64],
    sink: &mut dyn StepSink,
) {
    let n_out = outputs.len();
    let mut step = 1;
    while step <= steps {
        let n = (steps - step + 1).min(RUN_BLOCK as u64) as usize;
        let r = c.run(Steps {
            steps: n,
            inputs,
            in_stride: 0,
            trace: &mut block[..n * n_out],
        });
        let good = match r {
            Ok(()) => n,
            Err(RunStop::NonFinite { step: s, .. }) => s,
            Err(RunStop::Buffers(why)) => unreachable!("the sweep's buffers: {why}"),
        };
        for k in 0..good {
            sink.good(step + k as u64, &block[k * n_out..(k + 1) * n_out]);
        }
        step += good as u64;
        if good == n {
            continue;
        }
        // The step `run` stopped after, then the rest: checked as single steps are.
        outputs.copy_from_slice(&block[good * n_out..(good + 1) * n_out]);
        let mut go_on = sink.after(c, step, outputs);
        step += 1;
        while go_on && step <= steps {
            c.step(inputs, outputs);
            go_on = sink.after(c, step, outputs);
            step += 1;
        }
        return;
    }
}

/// The steps of one instance: its measured outputs recorded until it stops.
struct Single<'a> {
    used: &'a [usize],
    rec: &'a mut [Vec<f64>],
    stopped: &'a mut Option<String>,
}

impl StepSink for Single<'_> {
    fn good(&mut self, _step: u64, outputs: &[f64]) {
        for &u in self.used {
            self.rec[u].push(outputs[u]);
        }
    }
    fn after(&mut self, c: &mut dyn Circuit, step: u64, outputs: &[f64]) -> bool {
        after_step(c, step, outputs, self.used, self.rec, self.stopped)
    }
}

/// After one step of a sweep's instance: the first non-finite state or measured output stops
/// it (`false`, the reason in `stopped`); outputs no metric reads do not. Else the measured
/// outputs are recorded.
fn after_step(
    c: &dyn Circuit,
    step: u64,
    outputs: &[f64],
    used: &[usize],
    rec: &mut [Vec<f64>],
    stopped: &mut Option<String>,
) -> bool {
    if let Err(e) = c.check_finite() {
        *stopped = Some(format!("`{}` was {} at step {step}", e.variable, e.value));
        return false;
    }
    if let Some(u) = used.iter().copied().find(|&u| !outputs[u].is_finite()) {
        let name = &c.outputs()[u].name;
        *stopped = Some(format!("`{name}` was {} at step {step}", outputs[u]));
        return false;
    }
    for &u in used {
        rec[u].push(outputs[u]);
    }
    true
}

/// Runs every parameter set of `axes` on `threads` threads. `make` builds an instance (called
/// once per thread); `params[k]` is the index of axis `k`'s parameter; `signals[j]` the output
/// index metric `j` reads (per signal). `progress(done)` is called on the calling thread;
/// `Err(Stopped)` when it answered `Break` before every set was run.
#[allow(clippy::too_many_arguments)]
pub fn run(
    make: &(dyn Fn() -> Option<Box<dyn Circuit>> + Sync),
    axes: &[Axis],
    params: &[usize],
    metrics: &[Metric],
    signals: &[Vec<usize>],
    steps: u64,
    threads: usize,
    progress: &mut dyn FnMut(usize) -> Keep,
) -> Result<Vec<Row>, Stopped> {
    let total = count(axes);
    let queue = Queue::new(total);
    let mut rows: Vec<Option<Row>> = vec![None; total];
    let chunks = std::sync::Mutex::new(&mut rows);
    on_threads(
        threads,
        &queue,
        &|| {
            let Some(mut c) = make() else { return };
            let mut inputs: Vec<f64> = c.inputs().iter().map(|i| i.default).collect();
            let mut outputs = vec![0.0; c.outputs().len()];
            let n_out = outputs.len();
            let mut block = vec![0.0; RUN_BLOCK * n_out];
            let used: Vec<usize> = {
                let mut u: Vec<usize> = signals.iter().flatten().copied().collect();
                u.sort_unstable();
                u.dedup();
                u
            };
            let mut rec: Vec<Vec<f64>> = vec![Vec::new(); outputs.len()];
            for &u in &used {
                rec[u].reserve(steps as usize);
            }
            while let Some(k) = queue.take() {
                // Only the swept parameters are set (the same ones for every instance):
                // the others keep following their defaults, derived ones included.
                for (&p, v) in params.iter().zip(point(axes, k)) {
                    c.set_param(p, v);
                }
                c.reset();
                inputs
                    .iter_mut()
                    .zip(c.inputs())
                    .for_each(|(x, i)| *x = i.default);
                for &u in &used {
                    rec[u].clear();
                }
                let mut stopped = None;
                let mut sink = Single {
                    used: &used,
                    rec: &mut rec,
                    stopped: &mut stopped,
                };
                run_steps(&mut *c, &inputs, steps, &mut block, &mut outputs, &mut sink);
                let row: Row = metrics
                    .iter()
                    .zip(signals)
                    .map(|(m, sig)| match &stopped {
                        Some(why) => Err(why.clone()),
                        None => {
                            let cols: Vec<&[f64]> = sig.iter().map(|&u| &rec[u][..]).collect();
                            m.measure(&cols)
                        }
                    })
                    .collect();
                chunks.lock().expect("no thread panics while holding it")[k] = Some(row);
                queue.finished(1);
            }
        },
        progress,
    )?;
    Ok(rows
        .into_iter()
        .map(|r| r.unwrap_or_else(|| vec![Err("not run".into()); metrics.len()]))
        .collect())
}
