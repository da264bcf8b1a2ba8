//! `spinal run FILE`: compile, run on a backend, print the trace as CSV (or `--emit` a stage).
use std::io::Write;

use spinal_compiler::codegen::JitOptions;
use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::ir::Integrator;
use spinal_compiler::layout::{self, Layout};
use spinal_compiler::pipeline::Options;
use spinal_compiler::sources::Loader;
use spinal_compiler::trace::{self, InputPlan};
use spinal_runtime::PortInfo;
use spinal_runtime::port::{array_elements, array_of};

use crate::args::*;
use crate::{compile_or_report, usage};

pub fn run_cmd(
    a: RunArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    if a.watch {
        return crate::cmd::watch::watch(&a.file, loader, stderr, |loader, stderr| {
            run_once(&a, loader, stdout, stderr)
        });
    }
    run_once(&a, loader, stdout, stderr)
}

fn run_once(
    a: &RunArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let opts = Options {
        circuit: a.circuit.clone(),
        ..Options::default()
    };
    let Some(compiled) = compile_or_report(&a.file, loader, &opts, stderr) else {
        return 1;
    };
    let mut checked = compiled.checked;
    if let Some(m) = a.integrator {
        checked = std::sync::Arc::new(std::sync::Arc::unwrap_or_clone(checked).with_integrator(
            match m {
                IntegratorArg::Euler => Integrator::Euler,
                IntegratorArg::Rk4 => Integrator::Rk4,
            },
        ));
    }
    if let Some(Emit::Ir) = a.emit {
        let _ = write!(stdout, "{}", spinal_compiler::ir::display::dump(&checked));
        return 0;
    }
    let ir = checked.ir();
    let mut probes = Vec::new();
    for p in &a.probes {
        match layout::find_probe(ir, p) {
            Some(t) => probes.push((p.clone(), t)),
            None => {
                let hint = spinal_compiler::suggest::hint(p, "paths", &layout::probe_names(ir))
                    .unwrap_or_default();
                return usage(
                    stderr,
                    &format!("`--probe {p}`: no state or value has that path; {hint}"),
                );
            }
        }
    }
    let param_names: Vec<&str> = ir.params.values().map(|p| p.path.as_str()).collect();
    let input_names: Vec<String> = ir.inputs.values().map(|i| i.name.clone()).collect();
    let mut sets = match crate::param_sets(&a.sets, &param_names) {
        Ok(s) => s,
        Err(e) => return usage(stderr, &e),
    };
    if let Some(dt) = a.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return usage(stderr, "`--dt` must be a positive number of seconds");
        }
        sets.push((0, dt));
    }
    if let Some(Emit::Ports) = a.emit {
        let layout = Layout::new(&checked, &[]);
        let _ = write!(
            stdout,
            "{}",
            spinal_runtime::port::PortTable {
                inputs: &layout.inputs,
                outputs: &layout.outputs
            }
        );
        return 0;
    }
    if let Some(emit @ (Emit::Clif | Emit::Asm)) = a.emit {
        let layout = Layout::new(&checked, &probes);
        let mut opts = jit_options(a.opt_level);
        opts.disasm = matches!(emit, Emit::Asm);
        opts.specialize = a.specialize;
        return match spinal_compiler::codegen::compile(&checked, &layout, &opts) {
            Ok(code) => {
                let _ = write!(
                    stdout,
                    "{}",
                    if opts.disasm { &code.asm } else { &code.clif }
                );
                0
            }
            Err(e) => {
                let _ = writeln!(stderr, "error: {e}");
                1
            }
        };
    }
    let mut circuit = match instantiate(
        &compiled.sources,
        &checked,
        &probes,
        match backend_of(a.backend, a.opt_level) {
            Backend::Jit(opts) => Backend::Jit(JitOptions {
                specialize: a.specialize,
                ..opts
            }),
            b => b,
        },
    ) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    if let Err(e) = crate::apply_sets(circuit.as_mut(), &sets, checked.ir()) {
        return usage(stderr, &e);
    }
    circuit.reset();
    let mut plan = InputPlan::defaults(circuit.as_ref());
    for s in &a.input_values {
        match input_assignment(s, circuit.inputs()) {
            Ok(set) => {
                for (i, v) in set {
                    plan.constant[i] = v;
                }
            }
            Err(e) => return usage(stderr, &e),
        }
    }
    if let Some(csv) = &a.inputs_csv {
        let text = match std::fs::read_to_string(csv) {
            Ok(t) => t,
            Err(e) => {
                let _ = writeln!(stderr, "error: cannot read `{}`: {e}", csv.display());
                return 1;
            }
        };
        match trace::parse_inputs_csv(&text, &input_names) {
            Ok(rows) => plan.rows = rows,
            Err(e) => {
                let _ = writeln!(stderr, "error: {}: {e}", csv.display());
                return 1;
            }
        }
    }
    let result = if a.out == "-" {
        let mut w = std::io::BufWriter::new(stdout);
        trace::run(circuit.as_mut(), a.steps, &plan, &mut w)
    } else {
        let f = match std::fs::File::create(&a.out) {
            Ok(f) => f,
            Err(e) => {
                let _ = writeln!(stderr, "error: cannot create `{}`: {e}", a.out);
                return 1;
            }
        };
        let mut w = std::io::BufWriter::new(f);
        trace::run(circuit.as_mut(), a.steps, &plan, &mut w)
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            1
        }
    }
}

/// `--input NAME=V` (a port, or one element `hip[2]=V`) or `--input hip=V0,V1,...` (every
/// element of an array port, in index order; the count must match): `(input index, value)`s.
pub(crate) fn input_assignment(s: &str, inputs: &[PortInfo]) -> Result<Vec<(usize, f64)>, String> {
    let Some((name, values)) = s.split_once('=') else {
        return Err(format!(
            "`--input {s}`: expected NAME=VALUE or NAME=V0,V1,..."
        ));
    };
    let name = name.trim();
    let value = |v: &str| -> Result<f64, String> {
        let x: f64 = match v.trim() {
            "true" => 1.0,
            "false" => 0.0,
            t => t
                .parse()
                .map_err(|_| format!("`--input {s}`: `{v}` is not a number"))?,
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("`--input {s}`: the value must be finite"))
        }
    };
    let values = values
        .split(',')
        .map(value)
        .collect::<Result<Vec<f64>, String>>()?;
    if let Some(i) = inputs.iter().position(|p| p.name == name) {
        return match values[..] {
            [v] => Ok(vec![(i, v)]),
            _ => Err(format!(
                "`--input {s}`: `{name}` is one input; give one value, not {}",
                values.len()
            )),
        };
    }
    let elements = array_elements(inputs, name);
    let n = elements.len();
    if n == 0 {
        if let Some(base) = array_of(name) {
            let n = array_elements(inputs, base).len();
            if n > 0 {
                return Err(format!(
                    "`--input {s}`: no input `{name}`; `{base}` has {n} elements, `{base}[0]` to `{base}[{}]`",
                    n - 1
                ));
            }
        }
        // An array port is named once: `hip=V0,V1,...` sets it, `hip[0]=V` one element.
        let names: Vec<String> = inputs
            .iter()
            .map(|p| array_of(&p.name).unwrap_or(&p.name).to_string())
            .collect();
        let hint = spinal_compiler::suggest::hint(name, "inputs", &names)
            .unwrap_or_else(|| "the circuit has no inputs".into());
        return Err(format!("`--input {s}`: no input `{name}`; {hint}"));
    }
    if values.len() != n {
        return Err(format!(
            "`--input {s}`: `{name}` is an array of {n} inputs (`{name}[0]` to `{name}[{}]`), {} value{} given; give {n}, comma-separated, or set one element with `{name}[0]=V`",
            n - 1,
            values.len(),
            crate::plural(values.len())
        ));
    }
    Ok(elements.into_iter().zip(values).collect())
}
