//! Running the JIT against the interpreter, its oracle, under the determinism contract of
//! `docs/language.md` ("Numerical semantics"). Used by the differential tests and the fuzzers.
//!
//! The contract, exactly: while every value is finite, the JIT's outputs and every state slot
//! are bit-identical to the interpreter's after every step. The first non-finite value appears at
//! the same step in the same slots on both backends, infinities with the same sign; a NaN is a
//! NaN on both, but its sign bit and payload are not part of the contract (x86 arithmetic
//! produces the negative default NaN, constant folding and `libm` the positive one). Comparison
//! stops at the first non-finite value, as every runner does.

use std::sync::Arc;

use spinal_runtime::Circuit as _;

use crate::check::Checked;
use crate::codegen::{JitCircuit, JitOptions, compile_cached};
use crate::interp::{Interp, Program};
use crate::layout::Layout;

/// How a differential run ended when the backends agreed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Agreed {
    /// Every output and state slot was finite and bit-identical for every step.
    Finite,
    /// At `step` some value became non-finite, in the same slots on both backends.
    NonFinite { step: u64 },
}

/// `a` and `b` are the same value under the contract.
pub fn same_value(a: f64, b: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        a.is_nan() && b.is_nan()
    } else {
        a.to_bits() == b.to_bits()
    }
}

/// Runs `checked` on both backends for `steps` steps with constant `inputs` (missing ones at
/// their defaults) and compares outputs and every state slot after each step. `Err` describes
/// the first difference (or a code generation failure).
pub fn compare(
    checked: &Arc<Checked>,
    steps: u64,
    opts: &JitOptions,
    inputs: &[f64],
) -> Result<Agreed, String> {
    let inputs = inputs.to_vec();
    compare_driven(checked, steps, opts, &mut |_, ins| {
        for (slot, v) in ins.iter_mut().zip(&inputs) {
            *slot = *v;
        }
    })
}

/// [`compare`] with inputs that change: before each step `drive(step, inputs)` writes them
/// (they start at their defaults), so edges and slopes of inputs are exercised.
pub fn compare_driven(
    checked: &Arc<Checked>,
    steps: u64,
    opts: &JitOptions,
    drive: &mut dyn FnMut(u64, &mut [f64]),
) -> Result<Agreed, String> {
    let layout = Arc::new(Layout::new(checked, &[]));
    let mut interp = Interp::new(Arc::new(Program::new(
        Arc::clone(checked),
        Layout::clone(&layout),
    )));
    let (code, _) = compile_cached(checked, &layout, opts).map_err(|e| e.to_string())?;
    let mut jit = JitCircuit::new(code, Arc::clone(checked), Arc::clone(&layout))
        .map_err(|e| e.to_string())?;
    let mut ins: Vec<f64> = interp.inputs().iter().map(|p| p.default).collect();
    let n = interp.outputs().len();
    let (mut oi, mut oj) = (vec![0.0; n], vec![0.0; n]);
    for step in 1..=steps {
        drive(step, &mut ins);
        interp.step(&ins, &mut oi);
        jit.step(&ins, &mut oj);
        let mut non_finite = false;
        for (k, (a, b)) in oi.iter().zip(&oj).enumerate() {
            if !same_value(*a, *b) {
                return Err(difference(step, &format!("output {k}"), *a, *b));
            }
            non_finite |= !a.is_finite();
        }
        for (k, (a, b)) in interp.state().iter().zip(jit.state()).enumerate() {
            if !same_value(*a, *b) {
                let what = format!("state slot {k} ({})", layout.slot_names.name(k));
                return Err(difference(step, &what, *a, *b));
            }
            non_finite |= !a.is_finite();
        }
        if non_finite {
            return Ok(Agreed::NonFinite { step });
        }
    }
    Ok(Agreed::Finite)
}

fn difference(step: u64, what: &str, a: f64, b: f64) -> String {
    format!(
        "step {step} {what}: interpreter {a:?} ({:#018x}), JIT {b:?} ({:#018x})",
        a.to_bits(),
        b.to_bits()
    )
}
