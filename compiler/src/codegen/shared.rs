//! What the emitters of one module's entry points share, and the constructor of an
//! [`Emitter`] over one entry point's buffers.

use std::collections::HashMap;

use cranelift_codegen::ir::{InstBuilder, MemFlagsData, Value};
use cranelift_frontend::FunctionBuilder;

use crate::ir::{ExprId, FlatCircuit};
use crate::layout::Layout;

use super::emit::Emitter;
use super::hoist::Hoisted;
use super::math::MathRefs;

/// What the emitters of one module's entry points share.
pub(super) struct Shared<'a> {
    pub ir: &'a FlatCircuit,
    pub layout: &'a Layout,
    pub hoisted: &'a Hoisted,
    pub math: &'a MathRefs,
    pub value_names: &'a rustc_hash::FxHashMap<ExprId, crate::ir::ValueId>,
    pub spec: Option<(&'a [f64], &'a [bool])>,
    pub fold_in_loops: bool,
}

impl<'a, 'b> Emitter<'a, 'b> {
    /// An emitter over the buffers `[state, inputs, outputs, params]`, with the memory flags
    /// `(mem, mem_ro)`.
    pub fn new(
        sh: &Shared<'a>,
        b: &'a mut FunctionBuilder<'b>,
        names: &'a mut Vec<(Value, String)>,
        [state, inputs, outputs, params]: [Value; 4],
        (mem, mem_ro): (MemFlagsData, MemFlagsData),
        which: &str,
    ) -> Self {
        let zero = b.ins().f64const(0.0);
        Emitter {
            b,
            ir: sh.ir,
            layout: sh.layout,
            hoisted: sh.hoisted,
            math: sh.math,
            state,
            inputs,
            outputs,
            params,
            mem,
            mem_ro,
            time: zero,
            overrides: HashMap::new(),
            cache: HashMap::new(),
            loads: HashMap::new(),
            use_hoisted: matches!(which, "step" | "run"),
            names,
            value_names: sh.value_names,
            lane: None,
            held: HashMap::new(),
            held_ids: Vec::new(),
            spec: sh.spec,
            fold_in_loops: sh.fold_in_loops,
            twins_one_back: which == "outputs",
            log: (which == "run").then(super::run::StoreLog::default),
        }
    }
}
