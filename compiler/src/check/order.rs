//! Topological orders of values and parameters; cycles are algebraic loops.

use cranelift_entity::EntityRef;
use spinal_grammar::{Code, Diagnostic};

use crate::ir::{ExprId, ExprKind, FlatCircuit, ParamId, ValueId, ValueKind};

/// What each node reads, as one flat list: node `n`'s dependencies are
/// `edges[starts[n]..starts[n + 1]]`, in the order they were found (which fixes the order
/// [`toposort`] returns).
struct Deps<N> {
    starts: Vec<usize>,
    edges: Vec<N>,
}

impl<N: Copy> Deps<N> {
    fn with_capacity(nodes: usize) -> Deps<N> {
        let mut starts = Vec::with_capacity(nodes + 1);
        starts.push(0);
        Deps {
            starts,
            edges: Vec::new(),
        }
    }

    /// Ends the current node's list (the next node's begins).
    fn close(&mut self) {
        self.starts.push(self.edges.len());
    }

    fn of(&self, n: usize) -> &[N] {
        &self.edges[self.starts[n]..self.starts[n + 1]]
    }
}

/// Scratch of the dependency walks, reused between calls: the stack, and a bit per expression
/// visited in the current walk, so that a subtree reached twice (a function's argument is one
/// expression however often its body reads it) is walked once: linear, not exponential, in the
/// depth of nested calls. A bit set (an eighth of a byte per expression) and the list of the
/// words a walk set, cleared by the next walk, keep the scratch small: on a guest whose page
/// faults are slow, a word per expression cost more than the walk it guards.
struct Walk {
    stack: Vec<ExprId>,
    seen: Vec<u64>,
    touched: Vec<usize>,
}

impl Walk {
    fn new(ir: &FlatCircuit) -> Walk {
        Walk {
            stack: Vec::new(),
            seen: vec![0; ir.exprs.len().div_ceil(64)],
            touched: Vec::new(),
        }
    }

    /// Starts a walk from `root`.
    fn start(&mut self, root: ExprId) {
        for w in self.touched.drain(..) {
            self.seen[w] = 0;
        }
        self.stack.clear();
        self.stack.push(root);
    }

    /// The next expression not yet visited in this walk.
    fn next(&mut self) -> Option<ExprId> {
        while let Some(e) = self.stack.pop() {
            let (w, bit) = (e.index() / 64, 1u64 << (e.index() % 64));
            let word = &mut self.seen[w];
            if *word & bit == 0 {
                if *word == 0 {
                    self.touched.push(w);
                }
                *word |= bit;
                return Some(e);
            }
        }
        None
    }
}

/// Values read by the expression tree at `root`, without following values (iterative), pushed
/// onto `out`. Delay reads at a constant index of at least 1 read the buffer, not the
/// source.
fn value_deps(ir: &FlatCircuit, root: ExprId, out: &mut Vec<ValueId>, w: &mut Walk) {
    w.start(root);
    while let Some(e) = w.next() {
        match ir.exprs[e].kind {
            ExprKind::Value(v) => out.push(v),
            ExprKind::DelayRead { delay, index } => {
                if reads_source(ir, index) {
                    w.stack.push(ir.delays[delay].source);
                }
                w.stack.push(index);
            }
            _ => w.stack.extend(ir.operands(e)),
        }
    }
}

fn param_deps(ir: &FlatCircuit, root: ExprId, out: &mut Vec<ParamId>, w: &mut Walk) {
    w.start(root);
    while let Some(e) = w.next() {
        match ir.exprs[e].kind {
            ExprKind::Param(p) => out.push(p),
            _ => w.stack.extend(ir.operands(e)),
        }
    }
}

/// Iterative depth-first topological sort. `deps.of(n)` lists what `n` reads. On a cycle,
/// returns the nodes on it in reading order (`a` reads `b` reads ... reads `a`).
fn toposort<N: EntityRef>(n: usize, deps: &Deps<N>) -> Result<Vec<N>, Vec<N>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Active,
        Done,
    }
    let mut mark = vec![Mark::New; n];
    let mut order = Vec::with_capacity(n);
    // (node, next dependency to visit)
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for start in 0..n {
        if mark[start] != Mark::New {
            continue;
        }
        stack.clear();
        stack.push((start, 0));
        mark[start] = Mark::Active;
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            if let Some(dep) = deps.of(node).get(*next) {
                *next += 1;
                let d = dep.index();
                match mark[d] {
                    Mark::New => {
                        mark[d] = Mark::Active;
                        stack.push((d, 0));
                    }
                    Mark::Active => {
                        let pos = stack.iter().position(|(x, _)| *x == d).unwrap_or(0);
                        return Err(stack[pos..].iter().map(|(x, _)| N::new(*x)).collect());
                    }
                    Mark::Done => {}
                }
            } else {
                mark[node] = Mark::Done;
                order.push(N::new(node));
                stack.pop();
            }
        }
    }
    Ok(order)
}

/// Whether a delay read may read the source now (index 0): any index but a constant >= 1.
fn reads_source(ir: &FlatCircuit, index: ExprId) -> bool {
    !matches!(ir.exprs[index].kind, ExprKind::Const(k) if k >= 1.0)
}

/// A delay line whose source reads its own current value (`delay g[4] = g[0]`, directly or
/// through values and other delay lines' current values) has no value: an algebraic loop.
pub(super) fn delays(ir: &FlatCircuit, diags: &mut Vec<Diagnostic>) {
    for (d, dl) in ir.delays.iter() {
        let now = |e: ExprId| match ir.exprs[e].kind {
            ExprKind::DelayRead { index, .. } => reads_source(ir, index),
            _ => false,
        };
        let found = super::walk::find(
            ir,
            &[dl.source],
            now,
            |e| matches!(ir.exprs[e].kind, ExprKind::DelayRead { delay, index } if delay == d && reads_source(ir, index)),
        );
        if let Some(e) = found {
            diags.push(
                Diagnostic::error(
                    Code::AlgebraicLoop,
                    format!(
                        "algebraic loop: delay line `{}` reads its own current value",
                        dl.path
                    ),
                    ir.exprs[e].span,
                )
                .with_label_text("the source now, which is being defined")
                .with_secondary(dl.span, "the delay line")
                .with_hint({
                    let n = dl.path.rsplit('.').next().unwrap_or(&dl.path);
                    format!(
                        "`{n}[0]` is the source itself; read a past value `{n}[1]`..`{n}[{}]`",
                        dl.len
                    )
                }),
            );
        }
    }
}

pub(super) fn values(ir: &FlatCircuit, diags: &mut Vec<Diagnostic>) -> Vec<ValueId> {
    let mut deps = Deps::with_capacity(ir.values.len());
    let mut walk = Walk::new(ir);
    for val in ir.values.values() {
        if let Some(e) = val.expr {
            value_deps(ir, e, &mut deps.edges, &mut walk);
        }
        deps.close();
    }
    match toposort(ir.values.len(), &deps) {
        Ok(order) => order,
        Err(cycle) => {
            diags.push(loop_report(ir, cycle));
            Vec::new()
        }
    }
}

/// The report of an algebraic loop among values, written for the user who wired it: the
/// primary label is on a member of the loop in the root file (a wiring if there is one), each
/// "`a` reads `b`" label is on `a`'s definition, and labels on the same line are merged (two
/// instances of one library circuit share their definitions).
fn loop_report(ir: &FlatCircuit, mut cycle: Vec<ValueId>) -> Diagnostic {
    let root_source = ir.params[ir.dt_param()].span.source;
    let in_root = |v: &ValueId| ir.values[*v].span.source == root_source;
    let is_wire = |v: &ValueId| ir.values[*v].kind == ValueKind::NodeInput;
    let start = cycle
        .iter()
        .position(|v| in_root(v) && is_wire(v))
        .or_else(|| cycle.iter().position(in_root))
        .unwrap_or(0);
    cycle.rotate_left(start);
    let names: Vec<&str> = cycle.iter().map(|v| ir.values[*v].path.as_str()).collect();
    let first = cycle[0];
    let mut d = Diagnostic::error(
        Code::AlgebraicLoop,
        format!("algebraic loop: {} -> {}", names.join(" -> "), names[0]),
        ir.values[first].span,
    )
    .with_label_text(format!(
        "`{}` reads `{}`, which needs `{}` within the same step",
        names[0],
        names.get(1).unwrap_or(&names[0]),
        names[0]
    ));
    let mut labels: Vec<(spinal_grammar::Span, Vec<String>)> = Vec::new();
    let n = cycle.len();
    for k in 1..n {
        let (a, b) = (cycle[k], cycle[(k + 1) % n]);
        let span = ir.values[a].span;
        let text = format!("`{}` reads `{}`", ir.values[a].path, ir.values[b].path);
        match labels.iter_mut().find(|(s, _)| *s == span) {
            Some((_, texts)) => texts.push(text),
            None => labels.push((span, vec![text])),
        }
    }
    for (span, texts) in labels {
        d = d.with_secondary(span, texts.join("; "));
    }
    d.with_hint("break the loop with a state (`x(t+1) = ...`) or a delay line, so one side reads the previous step")
}

pub(super) fn params(ir: &FlatCircuit, diags: &mut Vec<Diagnostic>) -> Vec<ParamId> {
    let mut deps = Deps::with_capacity(ir.params.len());
    let mut walk = Walk::new(ir);
    for par in ir.params.values() {
        param_deps(ir, par.default, &mut deps.edges, &mut walk);
        deps.close();
    }
    match toposort(ir.params.len(), &deps) {
        Ok(order) => order,
        Err(cycle) => {
            let names: Vec<&str> = cycle.iter().map(|p| ir.params[*p].path.as_str()).collect();
            diags.push(
                Diagnostic::error(
                    Code::AlgebraicLoop,
                    format!(
                        "parameter defaults form a loop: {} -> {}",
                        names.join(" -> "),
                        names[0]
                    ),
                    ir.params[cycle[0]].span,
                )
                .with_label_text("defined in terms of itself"),
            );
            Vec::new()
        }
    }
}
