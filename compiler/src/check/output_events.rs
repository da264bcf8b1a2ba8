//! Events read by outputs (`docs/language.md`, "Events in outputs").
//!
//! An event memory (`rising`, `falling`, `pulse`, `deriv`, and the `latch` or `since` built on
//! one) is sampled at the start of each step, in the first phase's context. An output is
//! evaluated after the phases, with the *same* root inputs: an edge of an input, compared there
//! with a memory already shifted, would never show. So each event memory an output reads whose
//! value depends on a root input gets an **output twin**: a copy whose source is evaluated with
//! the outputs and which shifts after them. The output then compares what it sees now with what
//! it saw one tick earlier, and `output swing = pulse(rising(touch > f), T)` answers at the tick
//! the touch arrives.
//!
//! Which memories are twinned (computed per output, on the memories it reaches through values
//! and through the sources of the memories it reaches):
//! * an edge memory whose source reads a root input;
//! * a memory whose source reads a twinned memory (the output context reads the twin);
//! * every memory of a call one of whose memories is twinned (`deriv`'s "primed" flag).
//!
//! Edges of states, time and delay lines alone are not twinned: between the step's start and the
//! outputs they advance with the step, so an output already sees the change made during it.
//! The twins and the values rewritten to read them are appended to the arenas, which keeps the
//! post-order invariant; the output ports point at rewritten copies of their values, so a state
//! update that reads an output's value still sees the original.

use cranelift_entity::EntityRef;
use rustc_hash::{FxHashMap, FxHashSet};

use crate::ir::{Delay, DelayId, Expr, ExprId, ExprKind, FlatCircuit, OutputId, Value, ValueKind};

/// The memories to twin, and the outputs that read one.
pub(super) struct Plan {
    pub twins: Vec<DelayId>,
    pub outputs: Vec<OutputId>,
    /// Each output with the edge memories of root inputs it reads (what made it need twins).
    pub triggers: Vec<(OutputId, DelayId)>,
}

/// The event memories reachable from `root` through values, following the sources of event
/// memories (a twin's source is evaluated in the output context too).
fn reached_memories(ir: &FlatCircuit, root: ExprId) -> Vec<DelayId> {
    let mut out = Vec::new();
    super::walk::find(
        ir,
        &[root],
        |e| matches!(ir.exprs[e].kind, ExprKind::DelayRead { delay, .. } if ir.delays[delay].call.is_some()),
        |e| {
            if let ExprKind::DelayRead { delay, .. } = ir.exprs[e].kind
                && ir.delays[delay].call.is_some()
                && !out.contains(&delay)
            {
                out.push(delay);
            }
            false
        },
    );
    out
}

/// Whether the source of `d` reads (through values, not through delay lines) something `hit`
/// selects.
fn source_reads(ir: &FlatCircuit, d: DelayId, mut hit: impl FnMut(&ExprKind) -> bool) -> bool {
    super::walk::find(
        ir,
        &[ir.delays[d].source],
        |_| false,
        |e| hit(&ir.exprs[e].kind),
    )
    .is_some()
}

pub(super) fn plan(ir: &FlatCircuit) -> Plan {
    let mut twins: FxHashSet<DelayId> = FxHashSet::default();
    let mut outputs = Vec::new();
    let mut triggers = Vec::new();
    // Without an event memory there is nothing to twin, and no walk per output through the
    // values it shares with the others (each walk would cost the whole shared value).
    if !ir.delays.values().any(|d| d.call.is_some()) {
        return Plan {
            twins: Vec::new(),
            outputs,
            triggers,
        };
    }
    for (o, out) in ir.outputs.iter() {
        let Some(root) = ir.values[out.value].expr else {
            continue;
        };
        let reached = reached_memories(ir, root);
        let mut mine: FxHashSet<DelayId> = reached
            .iter()
            .copied()
            .filter(|&d| match ir.delays[d].edge {
                // A noise source is exogenous, like an input: the outputs see the step's sample.
                Some("noise") => true,
                Some(_) => source_reads(ir, d, |k| matches!(k, ExprKind::Input(_))),
                None => false,
            })
            .collect();
        if mine.is_empty() {
            continue;
        }
        let mut first: Vec<DelayId> = mine.iter().copied().collect();
        first.sort();
        triggers.extend(first.into_iter().map(|d| (o, d)));
        // To a fixed point: memories reading a twin, and the other memories of a twin's call.
        loop {
            let before = mine.len();
            for &d in &reached {
                if mine.contains(&d) {
                    continue;
                }
                let call = ir.delays[d].call;
                let sibling = mine.iter().any(|&t| ir.delays[t].call == call);
                if sibling
                    || source_reads(
                        ir,
                        d,
                        |k| matches!(k, ExprKind::DelayRead { delay, .. } if mine.contains(delay)),
                    )
                {
                    mine.insert(d);
                }
            }
            if mine.len() == before {
                break;
            }
        }
        twins.extend(mine);
        outputs.push(o);
    }
    let mut twins: Vec<DelayId> = twins.into_iter().collect();
    twins.sort();
    Plan {
        twins,
        outputs,
        triggers,
    }
}

/// The way from `root` to the first root input it reads, as `node.port ← input` (the last node
/// input crossed, if any, then the root input's name).
pub(super) fn input_path(ir: &FlatCircuit, root: ExprId) -> String {
    let mut seen = FxHashSet::default();
    let mut stack = vec![(root, None::<crate::ir::ValueId>)];
    while let Some((e, via)) = stack.pop() {
        if !seen.insert(e) {
            continue;
        }
        match ir.exprs[e].kind {
            ExprKind::Input(i) => {
                let name = &ir.inputs[i].name;
                return match via {
                    Some(v) => format!("`{} ← {name}`", ir.values[v].path),
                    None => format!("`{name}`"),
                };
            }
            ExprKind::Value(v) => {
                let via = if ir.values[v].kind == ValueKind::NodeInput {
                    Some(v)
                } else {
                    via
                };
                stack.extend(ir.values[v].expr.map(|x| (x, via)));
            }
            ExprKind::DelayRead { index, .. } => stack.push((index, via)),
            _ => stack.extend(ir.operands(e).map(|x| (x, via))),
        }
    }
    "a root input".to_string()
}

/// Appends the twins and the rewritten values, and points the planned outputs at them.
pub(super) fn apply(ir: &mut FlatCircuit, plan: &Plan) {
    if plan.twins.is_empty() {
        return;
    }
    let mut rw = Rewriter {
        delays: FxHashMap::default(),
        exprs: FxHashMap::default(),
        values: FxHashMap::default(),
    };
    for &d in &plan.twins {
        let x = &ir.delays[d];
        // Two cells: outputs read cell 1 (one tick back); the AOT `outputs` entry, called
        // after a step's shift, reads cell 2, which is what that step read.
        let twin = Delay {
            path: format!("{}@output", x.path),
            len: 2,
            in_outputs: true,
            seconds: None,
            ..x.clone()
        };
        let id = ir.delays.push(twin);
        rw.delays.insert(d, id);
    }
    // The twins' calls: the first twin of each original call.
    for &d in &plan.twins {
        let call = ir.delays[d].call;
        let first = plan
            .twins
            .iter()
            .find(|&&t| ir.delays[t].call == call)
            .map(|t| rw.delays[t].index() as u32);
        let id = rw.delays[&d];
        ir.delays[id].call = first;
    }
    for &d in &plan.twins {
        let id = rw.delays[&d];
        let src = rw.expr(ir, ir.delays[d].source);
        ir.delays[id].source = src;
    }
    for &o in &plan.outputs {
        let v = ir.outputs[o].value;
        let Some(root) = ir.values[v].expr else {
            continue;
        };
        let new_root = rw.expr(ir, root);
        if new_root != root {
            let copy = Value {
                expr: Some(new_root),
                ..ir.values[v].clone()
            };
            // The port's name goes with the copy (a `--probe` of it shows what the port
            // shows); the original, read by updates, is renamed.
            ir.values[v].path.push_str("@step");
            ir.outputs[o].value = ir.values.push(copy);
        }
    }
}

struct Rewriter {
    delays: FxHashMap<DelayId, DelayId>,
    exprs: FxHashMap<ExprId, ExprId>,
    values: FxHashMap<crate::ir::ValueId, crate::ir::ValueId>,
}

/// A node of the rewrite walk: an expression, or a value's definition.
#[derive(Clone, Copy)]
enum Item {
    Expr(ExprId),
    Value(crate::ir::ValueId),
}

impl Rewriter {
    /// The expression `root` reading the twins: itself where nothing under it changes. An
    /// explicit stack, so deep sums do not deepen the call stack.
    fn expr(&mut self, ir: &mut FlatCircuit, root: ExprId) -> ExprId {
        let mut stack = vec![(Item::Expr(root), false)];
        while let Some((item, ready)) = stack.pop() {
            match item {
                Item::Expr(e) => {
                    if self.exprs.contains_key(&e) {
                        continue;
                    }
                    let kind = ir.exprs[e].kind;
                    if !ready {
                        stack.push((item, true));
                        match kind {
                            ExprKind::Value(v) => {
                                if !self.values.contains_key(&v) {
                                    stack.push((Item::Value(v), false));
                                }
                            }
                            _ => stack.extend(
                                ir.operands(e)
                                    .filter(|x| !self.exprs.contains_key(x))
                                    .map(|x| (Item::Expr(x), false)),
                            ),
                        }
                        continue;
                    }
                    let new_kind = match kind {
                        ExprKind::Value(v) => ExprKind::Value(self.values[&v]),
                        ExprKind::DelayRead { delay, index } => ExprKind::DelayRead {
                            delay: self.delays.get(&delay).copied().unwrap_or(delay),
                            index: self.exprs[&index],
                        },
                        k => k.map_operands(|x| self.exprs[&x]),
                    };
                    let id = if new_kind == kind {
                        e
                    } else {
                        ir.exprs.push(Expr {
                            kind: new_kind,
                            ..ir.exprs[e].clone()
                        })
                    };
                    self.exprs.insert(e, id);
                }
                Item::Value(v) => {
                    if self.values.contains_key(&v) {
                        continue;
                    }
                    let Some(def) = ir.values[v].expr else {
                        self.values.insert(v, v);
                        continue;
                    };
                    match self.exprs.get(&def) {
                        None => {
                            stack.push((item, true));
                            stack.push((Item::Expr(def), false));
                        }
                        Some(&new_def) => {
                            let id = if new_def == def {
                                v
                            } else {
                                let x = &ir.values[v];
                                ir.values.push(Value {
                                    path: format!("{}@output", x.path),
                                    kind: ValueKind::Let,
                                    expr: Some(new_def),
                                    ..x.clone()
                                })
                            };
                            self.values.insert(v, id);
                        }
                    }
                }
            }
        }
        self.exprs[&root]
    }
}
