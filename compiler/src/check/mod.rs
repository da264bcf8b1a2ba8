//! Checks on lowered IR that need the whole circuit: algebraic loops among values, cycles among
//! parameter defaults, and the evaluation orders backends rely on.
//!
//! Promise: if [`check`] returns a [`Checked`], layout, the interpreter and the JIT do not fail on
//! user-caused problems and do not panic.

mod events;
mod order;
mod output_events;
mod units;
mod walk;

use spinal_grammar::Diagnostic;

use crate::ir::{FlatCircuit, ParamId, ValueId};

/// IR that passed every check. Only [`check`] makes one.
#[derive(Clone, Debug, PartialEq)]
pub struct Checked {
    ir: FlatCircuit,
    /// Every value, each after the values it reads.
    pub value_order: Vec<ValueId>,
    /// Every parameter, each after the parameters its default reads.
    pub param_order: Vec<ParamId>,
}

impl Checked {
    pub fn ir(&self) -> &FlatCircuit {
        &self.ir
    }
}

pub fn check(mut ir: FlatCircuit) -> Result<Checked, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let mut value_order = order::values(&ir, &mut diags);
    let param_order = order::params(&ir, &mut diags);
    order::delays(&ir, &mut diags);
    let twins = if diags.is_empty() {
        Some(output_events::plan(&ir))
    } else {
        None
    };
    events::check(&ir, twins.as_ref(), &mut diags);
    if diags.is_empty() {
        units::check(&ir, &value_order, &mut diags);
    }
    if let Some(plan) = twins.filter(|p| diags.is_empty() && !p.twins.is_empty()) {
        output_events::apply(&mut ir, &plan);
        value_order = order::values(&ir, &mut diags);
    }
    if diags.is_empty() {
        let checked = Checked {
            ir,
            value_order,
            param_order,
        };
        if cfg!(debug_assertions) {
            assert_verified(&checked);
        }
        Ok(checked)
    } else {
        Err(diags)
    }
}

impl Checked {
    /// The same circuit integrated with another method (the choice does not affect any check).
    pub fn with_integrator(mut self, m: crate::ir::Integrator) -> Checked {
        self.ir.integrator = m;
        self
    }
}

/// Runs the IR verifier and the layout verifier; panics with the report (a compiler bug). Every
/// [`check`] in a debug build (so every test) goes through it.
pub fn assert_verified(checked: &Checked) {
    let layout = crate::layout::Layout::new(checked, &[]);
    let errors: Vec<_> = crate::ir::verify::verify(checked.ir())
        .err()
        .into_iter()
        .chain(crate::ir::verify::verify_layout(checked.ir(), &layout).err())
        .flatten()
        .collect();
    if !errors.is_empty() {
        let report: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
        panic!(
            "internal compiler error in circuit `{}`:\n{}",
            checked.ir().name,
            report.join("\n")
        );
    }
}
