//! `Circuit::run`: many steps per call. The JIT's compiled `run` (a block of steps per call,
//! every step checked through a running sum) against the same instance stepped one at
//! a time, and against the interpreter: identical traces and states, and the same first
//! non-finite value at the same step.

use spinal_compiler::codegen::{JitOptions, OptLevel};
use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::{Compiled, Options, compile_str};
use spinal_runtime::{Circuit, RunStop, StepError, Steps};

use crate::support::compile;

fn instance(c: &Compiled, backend: Backend) -> Box<dyn Circuit> {
    instantiate(&c.sources, &c.checked, &[], backend).expect("instance")
}

fn jit(opt_level: OptLevel) -> Backend {
    Backend::Jit(JitOptions {
        opt_level,
        ..JitOptions::default()
    })
}

/// Input `k` of step `t`: its default, plus 1 every `3 + k` steps (edges and pulses fire).
fn input_matrix(c: &dyn Circuit, steps: usize) -> Vec<f64> {
    let n_in = c.inputs().len();
    let mut m = Vec::with_capacity(steps * n_in);
    for t in 0..steps {
        for (k, p) in c.inputs().iter().enumerate() {
            let on = (t / (3 + k)) % 2 == 1;
            m.push(p.default + if on { 1.0 } else { 0.0 });
        }
    }
    m
}

/// A trace, and its first non-finite value's (step, error).
type Traced = (Vec<f64>, Option<(usize, StepError)>);

/// The trace of `steps` single steps, and the first non-finite value's (step, error).
fn step_by_step(
    c: &mut dyn Circuit,
    inputs: &[f64],
    in_stride: usize,
    steps: usize,
) -> (Vec<f64>, Option<(usize, StepError)>) {
    let (n_in, n_out) = (c.inputs().len(), c.outputs().len());
    let mut trace = vec![0.0; steps * n_out];
    for t in 0..steps {
        let row = &mut trace[t * n_out..(t + 1) * n_out];
        c.step(&inputs[t * in_stride..t * in_stride + n_in], row);
        let bad = match c.check_finite() {
            Err(e) => Some(e),
            Ok(()) => row.iter().position(|v| !v.is_finite()).map(|k| StepError {
                variable: c.outputs()[k].name.clone(),
                value: row[k],
            }),
        };
        if let Some(e) = bad {
            trace.truncate((t + 1) * n_out);
            return (trace, Some((t, e)));
        }
    }
    (trace, None)
}

fn run_all(
    c: &mut dyn Circuit,
    inputs: &[f64],
    in_stride: usize,
    steps: usize,
) -> (Vec<f64>, Option<(usize, StepError)>) {
    let n_out = c.outputs().len();
    let mut trace = vec![0.0; steps * n_out];
    let r = c.run(Steps {
        steps,
        inputs,
        in_stride,
        trace: &mut trace,
    });
    match r {
        Ok(()) => (trace, None),
        Err(RunStop::NonFinite { step, error }) => {
            trace.truncate((step + 1) * n_out);
            (trace, Some((step, error)))
        }
        Err(e) => panic!("{e}"),
    }
}

/// A stop as comparable data: NaN equals NaN here (`differential::same_value`'s contract).
fn stop_key(e: &Option<(usize, StepError)>) -> Option<(usize, String, u64)> {
    e.as_ref().map(|(t, e)| {
        let v = if e.value.is_nan() { f64::NAN } else { e.value };
        (*t, e.variable.clone(), v.to_bits())
    })
}

fn bits(v: &[f64]) -> Vec<u64> {
    // NaN payloads aside (a trace may end in one).
    v.iter()
        .map(|x| if x.is_nan() { f64::NAN } else { *x }.to_bits())
        .collect()
}

#[test]
fn run_equals_single_steps_on_the_library_and_fixtures() {
    let files = crate::support::library_and_fixtures();
    let mut checked = 0;
    for f in &files {
        let c = compile(f.to_str().expect("utf8"));
        // More than two of the JIT's 1,024-step blocks, and a part block.
        let steps = if c.checked.ir().states.len() > 1000 {
            1100
        } else {
            2600
        };
        for backend in [jit(OptLevel::Speed), jit(OptLevel::None), Backend::Interp] {
            let mut one = instance(&c, backend);
            let mut many = instance(&c, backend);
            let n_in = one.inputs().len();
            let m = input_matrix(&*one, steps);
            for (inputs, stride) in [(&m[..], n_in), (&m[..n_in], 0)] {
                one.reset();
                many.reset();
                let (a, ea) = step_by_step(&mut *one, inputs, stride, steps);
                let (b, eb) = run_all(&mut *many, inputs, stride, steps);
                let what = format!("{} on {backend:?}, input stride {stride}", f.display());
                assert_eq!(
                    stop_key(&ea),
                    stop_key(&eb),
                    "{what}: the runs stopped differently"
                );
                assert_eq!(bits(&a), bits(&b), "{what}: traces differ");
                assert_eq!(
                    bits(one.state_values()),
                    bits(many.state_values()),
                    "{what}: final states differ"
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 6 * 10, "only {checked} runs compared");
}

/// `x` becomes infinite at exactly one step and finite again at the next: a check sampled at
/// the end of a block would miss it; the run names that step.
const SPIKE: &str = "circuit Spike {
    input at = 1500
    state n = 0
    n(t+1) = n + 1
    state x = 0
    x(t+1) = if n == at then 1e308 * 10 else 0
    output o = n
}";

/// An output, not a state, goes non-finite (`0 / 0`) at one step.
const OUTPUT_NAN: &str = "circuit OutNan {
    input at = 700
    state n = 0
    n(t+1) = n + 1
    output o = if n == at then 0 / (n - at) else n
}";

/// Two fresh instances of `c` on `backend` over 3,000 steps with the held input `at`: one
/// stepped one step at a time, one through `Circuit::run`; each trace with its first
/// non-finite value.
fn spike_runs(
    c: &Compiled,
    backend: Backend,
    at: f64,
) -> (Traced, Traced, Box<dyn Circuit>, Box<dyn Circuit>) {
    let mut one = instance(c, backend);
    let mut many = instance(c, backend);
    let inputs = [at];
    let a = step_by_step(&mut *one, &inputs, 0, 3000);
    let b = run_all(&mut *many, &inputs, 0, 3000);
    (a, b, one, many)
}

#[test]
fn run_stops_at_the_exact_step_of_a_non_finite_value_even_inside_a_block() {
    for (src, at, variable) in [(SPIKE, 1500.0, "x"), (OUTPUT_NAN, 700.0, "o")] {
        let c = compile_str("spike.circuit", src, &Options::default()).expect("compiles");
        for backend in [jit(OptLevel::Speed), jit(OptLevel::None), Backend::Interp] {
            for at in [at, 1.0, 1023.0, 1024.0, 2047.0] {
                let ((a, ea), (b, eb), one, many) = spike_runs(&c, backend, at);
                let what = format!("{variable} at {at} on {backend:?}");
                let (step, e) = eb.clone().unwrap_or_else(|| panic!("{what}: not stopped"));
                assert_eq!(stop_key(&ea), stop_key(&eb), "{what}");
                assert_eq!(e.variable, variable, "{what}");
                assert!(!e.value.is_finite(), "{what}");
                // `n` counts steps: the value is computed in the step after `n` reached `at`.
                let expected = if variable == "x" {
                    at as usize
                } else {
                    at as usize - 1
                };
                assert_eq!(step, expected, "{what}");
                assert_eq!(bits(&a), bits(&b), "{what}: traces differ");
                assert_eq!(
                    bits(one.state_values()),
                    bits(many.state_values()),
                    "{what}: the circuit is not left after the failing step"
                );
            }
        }
    }
}

/// How a short array's stored pairs reach `run`'s check.
#[derive(Clone, Copy, Debug)]
enum PairsReach {
    /// As the values stored (nothing stored through a computed address after them).
    Logged,
    /// Loaded again: a root delay line's shift stores through a computed address after them.
    AfterADelay,
    /// A delay line reads the array, so its updates go through scratch and a commit loop.
    ThroughScratch,
}

/// A short array (its four instances compiled as two `f64x2` pairs): only instance `spike`'s
/// `x` becomes infinite, at one step, and finite again at the next, and no output reads it.
fn short_array_spike(spike: usize, reach: PairsReach) -> String {
    let o = match reach {
        PairsReach::Logged => "output o = c[0].m",
        PairsReach::AfterADelay => {
            "state r = 0\n r(t+1) = r + 1\n delay h[3] = r init 0\n output o = h[2] + c[0].m"
        }
        PairsReach::ThroughScratch => "delay h[3] = c[0].m init 0\n output o = h[2]",
    };
    format!(
        "circuit Cell {{
            input at = 0
            param k = 0
            state n = 0
            n(t+1) = n + 1
            state x = 0
            x(t+1) = if n == at + 10000 * ({spike} - k) * ({spike} - k) then 1e308 * 10 else if x > 1 then 0.1 else 0.5 * x + 0.1
            output y = x
            output m = n
        }}
        circuit Arr {{
            input at = 1500
            node c[i in 0..4] = Cell(k = i)
            for i in 0..4 {{ c[i].at = at + 0 * c[(i + 1) % 4].y }}
            {o}
        }}"
    )
}

#[test]
fn run_stops_at_the_exact_step_of_a_non_finite_value_in_a_short_arrays_pairs() {
    let reaches = [
        PairsReach::Logged,
        PairsReach::AfterADelay,
        PairsReach::ThroughScratch,
    ];
    for (spike, reach) in (0..4).flat_map(|k| reaches.map(|r| (k, r))) {
        let src = short_array_spike(spike, reach);
        let c = compile_str("pairs.circuit", &src, &Options::default()).expect("compiles");
        let layout = spinal_compiler::layout::Layout::new(&c.checked, &[]);
        let code = spinal_compiler::codegen::compile(&c.checked, &layout, &JitOptions::default())
            .expect("compiles");
        assert_eq!(code.loops, vec![("c".to_string(), 4)], "one short group");
        for backend in [jit(OptLevel::Speed), jit(OptLevel::None), Backend::Interp] {
            for at in [1500.0, 1.0, 1023.0, 1024.0] {
                let ((a, ea), (b, eb), _, _) = spike_runs(&c, backend, at);
                let what = format!("instance {spike} ({reach:?}) at {at} on {backend:?}");
                let (step, e) = eb.clone().unwrap_or_else(|| panic!("{what}: not stopped"));
                assert_eq!(stop_key(&ea), stop_key(&eb), "{what}");
                assert!(!e.value.is_finite(), "{what}");
                assert!(
                    e.variable.contains(&format!("c[{spike}]")),
                    "{what}: {}",
                    e.variable
                );
                assert_eq!(step, at as usize, "{what}");
                assert_eq!(bits(&a), bits(&b), "{what}: traces differ");
            }
        }
    }
}

#[test]
fn run_refuses_buffers_shorter_than_it_asks() {
    let c = compile_str("spike.circuit", SPIKE, &Options::default()).expect("compiles");
    for backend in [jit(OptLevel::Speed), Backend::Interp] {
        let mut k = instance(&c, backend);
        let mut trace = vec![0.0; 9];
        let short_trace = k.run(Steps {
            steps: 10,
            inputs: &[1.0],
            in_stride: 0,
            trace: &mut trace,
        });
        assert!(
            matches!(&short_trace, Err(RunStop::Buffers(w)) if w.contains("trace of 9 values for 10 steps")),
            "{short_trace:?}"
        );
        let mut trace = vec![0.0; 10];
        let short_inputs = k.run(Steps {
            steps: 10,
            inputs: &[1.0; 9],
            in_stride: 1,
            trace: &mut trace,
        });
        assert!(
            matches!(&short_inputs, Err(RunStop::Buffers(w)) if w.contains("9 input values for 10 steps")),
            "{short_inputs:?}"
        );
        // Nothing ran.
        assert!(k.state_values().iter().all(|&v| v == 0.0));
    }
}

#[test]
fn finite_values_whose_sum_overflows_do_not_stop_a_run() {
    // The JIT's check adds the slots up: 1e308 + 1e308 overflows, so each block is re-run step
    // by step, finds nothing, and the run goes on with the same trace.
    let src = "circuit Big {
        state a = 1e308
        a(t+1) = a
        state b = 1e308
        b(t+1) = b
        state n = 0
        n(t+1) = n + 1
        output o = n
    }";
    let c = compile_str("big.circuit", src, &Options::default()).expect("compiles");
    let mut one = instance(&c, jit(OptLevel::Speed));
    let mut many = instance(&c, jit(OptLevel::Speed));
    let (a, ea) = step_by_step(&mut *one, &[], 0, 2500);
    let (b, eb) = run_all(&mut *many, &[], 0, 2500);
    assert!(ea.is_none() && eb.is_none(), "{ea:?} {eb:?}");
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(b.last(), Some(&2500.0));
    assert_eq!(bits(one.state_values()), bits(many.state_values()));
}
