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
}
