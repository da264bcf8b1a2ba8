//! The `Circuit` contract: named ports, reset, and a step over flat `f64` buffers.

/// The value type of a port. Booleans travel as `1.0` / `0.0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortKind {
    Num,
    Bool,
}

/// One input, output or parameter, at a fixed index of its flat buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct PortInfo {
    /// Dotted path, e.g. `torque` or `legs[2].tau`.
    pub name: String,
    pub kind: PortKind,
    /// Default value (inputs, parameters) or 0 (outputs).
    pub default: f64,
    /// Physical meaning and safety limits (empty for parameters and probes).
    pub meta: crate::port::PortMeta,
}

/// A non-finite value appeared inside the circuit.
#[derive(Clone, Debug, PartialEq)]
pub struct StepError {
    /// Path of the state or output that became non-finite.
    pub variable: String,
    pub value: f64,
}

/// A compiled (or interpreted) circuit instance: owns its state and parameter buffers.
///
/// `step` reads `inputs` (one value per input port, in `inputs()` order) and writes `outputs`
/// (one per output port). It must not allocate.
pub trait Circuit {
    fn inputs(&self) -> &[PortInfo];
    fn outputs(&self) -> &[PortInfo];
    fn params(&self) -> &[PortInfo];
    /// Current parameter values, in `params()` order.
    fn param_values(&self) -> &[f64];
    /// Sets a parameter. The value, and the parameters derived from it, apply from the next
    /// step; initial values of states change at the next [`Circuit::reset`].
    fn set_param(&mut self, index: usize, value: f64);
    /// Recomputes derived parameters and returns every state to its initial value.
    fn reset(&mut self);
    /// Advances one step.
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]);
    /// The first non-finite state, if any (checked by runners after a step, not inside it).
    fn check_finite(&self) -> Result<(), StepError>;
    /// Names of the state slots (states by path, delay lines' heads and buffers), in the order
    /// of [`Circuit::state_values`]; used to carry state into a recompiled instance (hot
    /// reload). Default: none.
    fn state_names(&self) -> &crate::SlotNames {
        crate::SlotNames::none()
    }
    fn state_values(&self) -> &[f64] {
        &[]
    }
    /// Sets one state slot, between steps.
    fn set_state_value(&mut self, _slot: usize, _value: f64) {}
    /// Advances `s.steps` steps in one call: step `t` reads its inputs at
    /// `inputs[t * in_stride..]` (`in_stride` 0: the same inputs every step) and writes its
    /// outputs to `trace[t * n_out..(t + 1) * n_out]`. Every step's states and outputs are
    /// checked as a runner checks them after [`Circuit::step`]: the run stops after the first
    /// step that holds a non-finite value and says which step ([`RunStop`]), its row written,
    /// the circuit left after that step (the trace's later rows are unspecified). The default
    /// steps one by one; compiled code runs a block of steps per call.
    fn run(&mut self, s: Steps<'_>) -> Result<(), RunStop> {
        run_step_by_step(self, s)
    }
}

/// The buffers of a [`Circuit::run`]: `steps` steps, inputs and a row-major trace.
pub struct Steps<'a> {
    pub steps: usize,
    /// At least `(steps - 1) * in_stride + n_in` values.
    pub inputs: &'a [f64],
    /// 0 (the same inputs each step) or at least `n_in`.
    pub in_stride: usize,
    /// At least `steps * n_out` values; row `t` is step `t`'s outputs.
    pub trace: &'a mut [f64],
}

/// Why a [`Circuit::run`] stopped early.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStop {
    /// Step `step` (0-based within the run) produced a non-finite state or output.
    NonFinite { step: usize, error: StepError },
    /// The buffers are shorter than [`Steps`] asks.
    Buffers(String),
}

impl std::fmt::Display for RunStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunStop::NonFinite { step, error } => write!(
                f,
                "`{}` became {} at step {} of the run",
                error.variable,
                error.value,
                step + 1
            ),
            RunStop::Buffers(why) => write!(f, "{why}"),
        }
    }
}

/// Checks the lengths of a [`Steps`] for a circuit with `n_in` inputs and `n_out` outputs.
pub fn check_steps(s: &Steps<'_>, n_in: usize, n_out: usize) -> Result<(), RunStop> {
    if s.steps == 0 {
        return Ok(());
    }
    if s.in_stride != 0 && s.in_stride < n_in {
        return Err(RunStop::Buffers(format!(
            "an input stride of {} is shorter than the {n_in} inputs",
            s.in_stride
        )));
    }
    let need_in = (s.steps - 1)
        .checked_mul(s.in_stride)
        .and_then(|x| x.checked_add(n_in));
    if need_in.is_none_or(|n| s.inputs.len() < n) {
        return Err(RunStop::Buffers(format!(
            "{} input values for {} steps of {n_in} inputs (stride {})",
            s.inputs.len(),
            s.steps,
            s.in_stride
        )));
    }
    if s.steps.checked_mul(n_out).is_none_or(|n| s.trace.len() < n) {
        return Err(RunStop::Buffers(format!(
            "a trace of {} values for {} steps of {n_out} outputs",
            s.trace.len(),
            s.steps
        )));
    }
    Ok(())
}

/// [`Circuit::run`] one [`Circuit::step`] at a time, checking after each.
pub fn run_step_by_step<C: Circuit + ?Sized>(c: &mut C, s: Steps<'_>) -> Result<(), RunStop> {
    let (n_in, n_out) = (c.inputs().len(), c.outputs().len());
    check_steps(&s, n_in, n_out)?;
    let names = |c: &C, k: usize| c.outputs()[k].name.clone();
    for t in 0..s.steps {
        let inputs = &s.inputs[t * s.in_stride..t * s.in_stride + n_in];
        let row = &mut s.trace[t * n_out..(t + 1) * n_out];
        c.step(inputs, row);
        if let Err(error) = c.check_finite() {
            return Err(RunStop::NonFinite { step: t, error });
        }
        if let Some(k) = row.iter().position(|v| !v.is_finite()) {
            let error = StepError {
                variable: names(c, k),
                value: row[k],
            };
            return Err(RunStop::NonFinite { step: t, error });
        }
    }
    Ok(())
}
