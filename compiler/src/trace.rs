//! Running a circuit for a number of steps and writing its trace as CSV.

use std::io::Write;

use spinal_runtime::{Circuit, PortKind, RunStop, Steps};

/// Inputs for each step: constants, optionally overridden per step by CSV rows.
#[derive(Clone, Debug, Default)]
pub struct InputPlan {
    /// One value per input port.
    pub constant: Vec<f64>,
    /// Per-step assignments `(input index, value)`; the last row is held.
    pub rows: Vec<Vec<(usize, f64)>>,
}

impl InputPlan {
    pub fn defaults(c: &dyn Circuit) -> InputPlan {
        InputPlan {
            constant: c.inputs().iter().map(|i| i.default).collect(),
            rows: Vec::new(),
        }
    }

    /// Fills `buf` with the inputs of 1-based step `step`.
    pub fn fill(&self, step: u64, buf: &mut [f64]) {
        buf.copy_from_slice(&self.constant);
        if self.rows.is_empty() {
            return;
        }
        let i = ((step as usize).saturating_sub(1)).min(self.rows.len() - 1);
        for &(k, v) in &self.rows[i] {
            buf[k] = v;
        }
    }
}

/// Parses an input CSV (`spinal_runtime::csv`): a header naming input ports (and optionally
/// `step` and `t`, ignored), then one row of finite numbers per step.
pub fn parse_inputs_csv(text: &str, inputs: &[String]) -> Result<Vec<Vec<(usize, f64)>>, String> {
    let table = spinal_runtime::csv::parse(text, "the input CSV")?;
    let mut cols = Vec::new();
    for name in &table.header {
        if matches!(name.as_str(), "step" | "t") {
            cols.push(None);
            continue;
        }
        match inputs.iter().position(|i| i == name) {
            Some(k) => cols.push(Some(k)),
            None => return Err(unknown_column(name, inputs)),
        }
    }
    let mut rows = Vec::with_capacity(table.rows.len());
    for (values, line) in table.rows.iter().zip(&table.lines) {
        let mut row = Vec::new();
        for (v, c) in values.iter().zip(&cols) {
            let Some(k) = c else { continue };
            if !v.is_finite() {
                return Err(format!("input CSV line {line}: `{v}` is not finite"));
            }
            row.push((*k, *v));
        }
        rows.push(row);
    }
    Ok(rows)
}

/// A CSV column that names no input: an array port's name (each element has its own column),
/// an element past its end, or a typo.
fn unknown_column(name: &str, inputs: &[String]) -> String {
    use spinal_runtime::port::{array_of, element_of};
    let len = |base: &str| {
        inputs
            .iter()
            .filter(|i| element_of(i, base).is_some())
            .count()
    };
    let n = len(name);
    if n > 0 {
        return format!(
            "the input CSV names `{name}`, an array of {n} inputs; give each element its own column, `{name}[0]` to `{name}[{}]`",
            n - 1
        );
    }
    if let Some(base) = array_of(name).filter(|b| len(b) > 0) {
        let n = len(base);
        return format!(
            "the input CSV names `{name}`, which is not an input of the circuit; `{base}` has {n} elements, `{base}[0]` to `{base}[{}]`",
            n - 1
        );
    }
    let hint = crate::suggest::hint(name, "inputs", inputs)
        .unwrap_or_else(|| "the circuit has no inputs".into());
    format!("the input CSV names `{name}`, which is not an input of the circuit; {hint}")
}

/// Why a trace stopped early.
#[derive(Debug)]
pub enum TraceError {
    NonFinite {
        step: u64,
        variable: String,
        value: f64,
    },
    Io(std::io::Error),
}

impl std::fmt::Display for TraceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TraceError::NonFinite {
                step,
                variable,
                value,
            } => {
                write!(
                    f,
                    "`{variable}` became {value} at step {step}; the run was stopped"
                )
            }
            TraceError::Io(e) => write!(f, "cannot write the trace: {e}"),
        }
    }
}

/// Formats a value with full round-trip precision.
pub fn fmt_value(v: f64, kind: PortKind) -> String {
    match kind {
        PortKind::Bool => if v != 0.0 { "1" } else { "0" }.to_string(),
        PortKind::Num => format!("{v:?}"),
    }
}

/// Steps `c` `steps` times, writing `step,t,<outputs...>` rows (step 1 is the state after the
/// first update).
pub fn run(
    c: &mut dyn Circuit,
    steps: u64,
    plan: &InputPlan,
    out: &mut dyn Write,
) -> Result<(), TraceError> {
    let dt = c.param_values().first().copied().unwrap_or(0.0);
    let kinds: Vec<PortKind> = c.outputs().iter().map(|o| o.kind).collect();
    let names: Vec<String> = c.outputs().iter().map(|o| o.name.clone()).collect();
    let mut line = String::new();
    let header = ["step", "t"]
        .into_iter()
        .chain(names.iter().map(String::as_str));
    spinal_runtime::csv::push_line(&mut line, header);
    out.write_all(line.as_bytes()).map_err(TraceError::Io)?;
    // A block of steps per `Circuit::run` call (compiled code runs them in one call), then
    // their rows.
    const BLOCK: u64 = 1024;
    let (n_in, n_out) = (c.inputs().len(), kinds.len());
    let stride = if plan.rows.is_empty() { 0 } else { n_in };
    let mut inputs = vec![0.0; BLOCK.min(steps.max(1)) as usize * n_in.max(1)];
    let mut trace = vec![0.0; BLOCK.min(steps.max(1)) as usize * n_out];
    let mut first = 1;
    while first <= steps {
        let n = (steps - first + 1).min(BLOCK) as usize;
        if stride == 0 {
            plan.fill(first, &mut inputs[..n_in]);
        } else {
            for (k, row) in inputs.chunks_exact_mut(n_in).take(n).enumerate() {
                plan.fill(first + k as u64, row);
            }
        }
        let r = c.run(Steps {
            steps: n,
            inputs: &inputs,
            in_stride: stride,
            trace: &mut trace,
        });
        let (good, stop) = match r {
            Ok(()) => (n, None),
            Err(RunStop::NonFinite { step, error }) => (step, Some((step, error))),
            Err(RunStop::Buffers(why)) => unreachable!("the trace's own buffers: {why}"),
        };
        for k in 0..good {
            let step = first + k as u64;
            line.clear();
            let time = [step.to_string(), format!("{:?}", step as f64 * dt)];
            let values = trace[k * n_out..(k + 1) * n_out]
                .iter()
                .zip(&kinds)
                .map(|(v, k)| fmt_value(*v, *k));
            spinal_runtime::csv::push_line(&mut line, time.into_iter().chain(values));
            out.write_all(line.as_bytes()).map_err(TraceError::Io)?;
        }
        if let Some((k, e)) = stop {
            return Err(TraceError::NonFinite {
                step: first + k as u64,
                variable: e.variable,
                value: e.value,
            });
        }
        first += n as u64;
    }
    out.flush().map_err(TraceError::Io)
}
