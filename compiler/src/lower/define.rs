//! Pass 2 of lowering an instance: parameter defaults, initial values, `let`s, outputs,
//! equations and wirings.

use spinal_grammar::ast;
use spinal_grammar::{Code, Diagnostic, Span};

use super::frame::{Frame, Sym};
use super::*;
use crate::ir::{self, ExprKind, Ty};

impl<'a> Lowerer<'a> {
    /// Pass 2 for one statement. `phase` is the phase of the enclosing block.
    pub(super) fn define(
        &mut self,
        fr: &mut Frame<'a>,
        stmt: &'a ast::Stmt,
        overrides: &Overrides<'a>,
        info: usize,
        phase: u32,
    ) {
        use ast::StmtKind as K;
        if self.too_big {
            return;
        }
        let in_block = phase > 0 || fr.in_loop > 0;
        let is_decl = !matches!(
            stmt.kind,
            K::For { .. }
                | K::Then(_)
                | K::If { .. }
                | K::On { .. }
                | K::Ode { .. }
                | K::Next { .. }
                | K::Wire { .. }
        );
        if in_block && is_decl {
            if fr.in_loop > 0 || phase > 0 {
                self.error(
                    Diagnostic::error(Code::DeclInLoop, "declarations are not allowed inside `for`, `if` or `then` blocks", stmt.span)
                        .with_label_text("move this declaration to the circuit body")
                        .with_hint("declare arrays with `[i in 0..N]`, e.g. `let h[i in 0..8] = ...`; blocks hold equations and wirings"),
                );
            }
            return;
        }
        match &stmt.kind {
            K::Param { name, init, .. } => self.define_param(fr, name, init, overrides),
            K::Const { .. } => {}
            K::Input {
                name,
                index,
                default,
                ty,
                meta,
            } => {
                let pm = self.port_meta(fr, name, meta, true);
                let sym = fr.own(name);
                if let Some(Sym::RootInput { ids, .. }) = &sym {
                    for &id in ids.iter() {
                        self.ir.inputs[id].meta = pm.clone();
                    }
                }
                let ty = ty_of(*ty);
                let n = match &sym {
                    Some(Sym::RootInput { ids, .. }) => ids.len(),
                    Some(Sym::Value { ids, .. }) => ids.len(),
                    _ => 1,
                };
                let var = index_var(index.as_ref());
                for i in 0..n {
                    if let Some(v) = var {
                        fr.loops.push((v, i as f64));
                    }
                    let d = match default {
                        Some(e) => {
                            let t = self.expr(fr, e);
                            self.expect_ty(t, ty, e.span, "the input's default");
                            if t.ty.is_some() && !self.ir.exprs[t.id].is_static {
                                self.error(not_static(e.span, "an input default"));
                            }
                            t.id
                        }
                        None => self.push(ExprKind::Const(0.0), ty, name.span),
                    };
                    if var.is_some() {
                        fr.loops.pop();
                    }
                    match &sym {
                        Some(Sym::RootInput { ids, .. }) => match self.ir.exprs[d].kind {
                            ExprKind::Const(v) => self.ir.inputs[ids[i]].default = v,
                            _ => {
                                if let Some(e) = default {
                                    self.error(
                                        Diagnostic::error(
                                            Code::NotConstant,
                                            "a root input's default must be a constant",
                                            e.span,
                                        )
                                        .with_label_text("depends on a parameter"),
                                    );
                                }
                            }
                        },
                        Some(Sym::Value { ids, .. }) => self.ir.values[ids[i]].expr = Some(d),
                        _ => {}
                    }
                }
            }
            K::Output {
                name,
                index,
                value,
                meta,
            } => {
                let pm = self.port_meta(fr, name, meta, false);
                let own = fr.own(name);
                let var = index_var(index.as_ref());
                let Some(Sym::Value { ids, .. }) = own else {
                    // Lowered once, for the errors inside it.
                    fr.loops.extend(var.map(|v| (v, 0.0)));
                    self.expr(fr, value);
                    if var.is_some() {
                        fr.loops.pop();
                    }
                    return;
                };
                if fr.is_root
                    && let Some(&first) = ids.first()
                {
                    // `declare` pushes the root's outputs in declaration order, so their values
                    // increase: this declaration's outputs are the run that starts at its first
                    // value (found by bisection, not by a scan of every output per declaration).
                    let start = self
                        .ir
                        .outputs
                        .as_values_slice()
                        .partition_point(|o| o.value < first);
                    for (o, &v) in self.ir.outputs.values_mut().skip(start).zip(ids.iter()) {
                        if o.value != v {
                            break;
                        }
                        o.meta = pm.clone();
                    }
                }
                let mut ty = None;
                for (i, &v) in ids.iter().enumerate() {
                    if let Some(var) = var {
                        fr.loops.push((var, i as f64));
                    }
                    let t = self.expr(fr, value);
                    if var.is_some() {
                        fr.loops.pop();
                    }
                    // Every element has the first well-typed one's type.
                    match ty {
                        None => ty = t.ty,
                        Some(first) => {
                            self.expect_ty(t, first, value.span, "every element of an output array")
                        }
                    }
                    self.ir.values[v].expr = Some(t.id);
                    self.ir.values[v].ty = ty.unwrap_or(Ty::Num);
                }
                let ty = ty.unwrap_or(Ty::Num);
                if let Some(o) = self.instances[info].outputs.get_mut(name.name.as_str()) {
                    o.ty = ty;
                }
                if let Some(Sym::Value { ty: sty, .. }) =
                    fr.syms.get_mut(name.name.as_str()).map(|s| &mut s.0)
                {
                    *sty = ty;
                }
            }
            K::State {
                name, index, init, ..
            }
            | K::Let {
                name,
                index,
                value: init,
                cols: None,
                ..
            } => {
                let is_state = matches!(stmt.kind, K::State { .. });
                let var = index_var(index.as_ref());
                let Some((sym, _)) = fr.syms.get(name.name.as_str()).cloned() else {
                    return;
                };
                let (ids_len, ty) = match &sym {
                    Sym::State { ids, ty, .. } => (ids.len(), *ty),
                    Sym::Value { ids, ty, .. } => (ids.len(), *ty),
                    _ => return,
                };
                for i in 0..ids_len {
                    if let Some(v) = var {
                        fr.loops.push((v, i as f64));
                    }
                    let t = self.expr(fr, init);
                    if var.is_some() {
                        fr.loops.pop();
                    }
                    self.expect_ty(
                        t,
                        ty,
                        init.span,
                        if is_state {
                            "the initial value"
                        } else {
                            "the definition"
                        },
                    );
                    match &sym {
                        Sym::State { ids, .. } => {
                            if t.ty.is_some() && !self.ir.exprs[t.id].is_static {
                                self.error(not_static(init.span, "an initial value"));
                            }
                            self.ir.states[ids[i]].init = t.id;
                        }
                        Sym::Value { ids, .. } => self.ir.values[ids[i]].expr = Some(t.id),
                        _ => {}
                    }
                }
            }
            K::Let {
                name,
                index,
                cols: Some(cols),
                value,
                ..
            } => {
                let Some((
                    Sym::Grid {
                        rows,
                        cols: n_cols,
                        ids,
                        ty,
                    },
                    _,
                )) = fr.syms.get(name.name.as_str()).cloned()
                else {
                    return;
                };
                let (var_i, var_j) = (index_var(index.as_ref()), index_var(Some(&**cols)));
                for i in 0..rows {
                    for j in 0..n_cols {
                        let pushed: Vec<(&str, f64)> = [(var_i, i), (var_j, j)]
                            .into_iter()
                            .filter_map(|(v, k)| v.map(|v| (v, k as f64)))
                            .collect();
                        let n = pushed.len();
                        fr.loops.extend(pushed);
                        let t = self.expr(fr, value);
                        fr.loops.truncate(fr.loops.len() - n);
                        self.expect_ty(t, ty, value.span, "the definition");
                        self.ir.values[ids[i * n_cols + j]].expr = Some(t.id);
                    }
                }
            }
            K::Delay {
                name, source, init, ..
            } => {
                let Some((Sym::Delay(id), _)) = fr.syms.get(name.name.as_str()).cloned() else {
                    return;
                };
                let s = self.expr(fr, source);
                self.expect_ty(s, Ty::Num, source.span, "a delay line's source");
                self.ir.delays[id].source = s.id;
                if let Some(e) = init {
                    let t = self.expr(fr, e);
                    self.expect_ty(t, Ty::Num, e.span, "a delay line's initial value");
                    if t.ty.is_some() && !self.ir.exprs[t.id].is_static {
                        self.error(not_static(e.span, "a delay line's initial value"));
                    }
                    self.ir.delays[id].init = t.id;
                }
            }
            K::Node { .. } | K::Dt(_) | K::Integrator(_) | K::Enum { .. } => {}
            K::For { var, range, body } => {
                let Some((lo, hi)) = self.const_range(fr, range) else {
                    return;
                };
                fr.in_loop += 1;
                for i in lo..hi {
                    fr.loops.push((var.name.as_str(), i as f64));
                    for s in body {
                        self.define(fr, s, overrides, info, phase);
                    }
                    fr.loops.pop();
                    if self.too_big {
                        break;
                    }
                }
                fr.in_loop -= 1;
            }
            K::If { cond, then, else_ } => {
                let c = self.expr(fr, cond);
                if c.ty.is_none() {
                    return;
                }
                let known = match self.ir.exprs[c.id].kind {
                    ExprKind::Const(v) if c.ty == Some(Ty::Bool) => Some(v != 0.0),
                    _ => None,
                };
                let Some(v) = known else {
                    self.error(
                        Diagnostic::error(
                            Code::NotConstant,
                            "an `if` block needs a condition known at compile time",
                            cond.span,
                        )
                        .with_label_text(if c.ty == Some(Ty::Bool) {
                            "changes during the run"
                        } else {
                            "not a condition"
                        })
                        .with_hint("it chooses equations by loop variables and constants (`if i > 0 { ... }`); for a run-time choice write it in the equation: `x(t+1) = if c then a else b`"),
                    );
                    return;
                };
                // Declarations stay out of it (as in `for`): counted as inside a loop.
                fr.in_loop += 1;
                for s in if v { then } else { else_ } {
                    self.define(fr, s, overrides, info, phase);
                }
                fr.in_loop -= 1;
            }
            K::Then(body) => {
                if phase > 0 || fr.in_loop > 0 {
                    self.error(
                        Diagnostic::error(
                            Code::DeclInLoop,
                            "`then` blocks must be at the top level of a circuit",
                            stmt.span,
                        )
                        .with_label_text("nested `then`")
                        .with_hint(
                            "write consecutive `then { ... }` blocks instead of nesting them",
                        ),
                    );
                    return;
                }
                fr.phase_count += 1;
                let p = fr.phase_count;
                self.ir.n_phases = self.ir.n_phases.max(p + 1);
                for s in body {
                    self.define(fr, s, overrides, info, p);
                }
            }
            K::Ode { coef, target, rhs } => {
                self.define_update(fr, stmt, target, rhs, coef.as_ref(), true, phase)
            }
            K::Next { target, rhs } => {
                self.define_update(fr, stmt, target, rhs, None, false, phase)
            }
            K::Wire { target, value } => self.define_wire(fr, target, value),
            K::On { cond, body } => self.define_reset(fr, cond, body, phase),
        }
    }

    pub(super) fn define_param(
        &mut self,
        fr: &mut Frame<'a>,
        name: &ast::Ident,
        init: &'a ast::ParamInit,
        overrides: &Overrides<'a>,
    ) {
        let sym = fr.syms.get(name.name.as_str()).cloned();
        if let (Some((Sym::Value { ids, .. }, _)), Some((t, _))) =
            (&sym, overrides.get(name.name.as_str()))
        {
            // Set from a run-time value at the node's declaration.
            self.ir.values[ids[0]].expr = Some(t.id);
            return;
        }
        let Some((Sym::Param { shape, ids }, _)) = sym else {
            return;
        };
        if let Some((t, span)) = overrides.get(name.name.as_str()) {
            if ids.len() != 1 {
                self.error(
                    Diagnostic::error(
                        Code::NotIndexable,
                        format!(
                            "`{}` is an array; it cannot be overridden by one value",
                            name.name
                        ),
                        *span,
                    )
                    .with_label_text("array parameter"),
                );
                return;
            }
            self.ir.params[ids[0]].default = t.id;
            return;
        }
        let values: Vec<(Typed, Span)> = match init {
            ast::ParamInit::Expr(e) => {
                let t = self.expr(fr, e);
                vec![(t, e.span); ids.len()]
            }
            ast::ParamInit::Array(a) => match self.array_values(fr, a, &shape) {
                Some(v) => v,
                None => return,
            },
            ast::ParamInit::Load { path, span } => {
                match self.load_values(fr, path, *span, &shape) {
                    Some(v) => v,
                    None => return,
                }
            }
        };
        for (id, (t, span)) in ids.iter().zip(values) {
            self.expect_ty(t, Ty::Num, span, "a parameter");
            if t.ty.is_some() && !self.ir.exprs[t.id].is_static {
                self.error(not_static(span, "a parameter's default"));
            }
            self.ir.params[*id].default = t.id;
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn define_update(
        &mut self,
        fr: &mut Frame<'a>,
        stmt: &ast::Stmt,
        target: &'a ast::Path,
        rhs: &'a ast::Expr,
        coef: Option<&'a ast::Expr>,
        is_ode: bool,
        phase: u32,
    ) {
        let Some(sid) = self.resolve_state_target(fr, target) else {
            return;
        };
        let sty = self.ir.states[sid].ty;
        if is_ode && sty == Ty::Bool {
            self.error(
                Diagnostic::error(
                    Code::TypeMismatch,
                    "a boolean state cannot follow a differential equation",
                    target.span,
                )
                .with_label_text("boolean state")
                .with_hint("use `x(t+1) = ...` for discrete states"),
            );
            return;
        }
        let c = coef.map(|c| {
            let t = self.expr(fr, c);
            self.expect_ty(t, Ty::Num, c.span, "a time constant");
            if t.ty.is_some() && !self.ir.exprs[t.id].is_static {
                self.error(not_static(c.span, "the coefficient of d(x)/dt"));
            }
            t.id
        });
        let r = self.expr(fr, rhs);
        self.expect_ty(r, sty, rhs.span, "the right-hand side");
        if let Some(prev) = &self.ir.states[sid].update {
            let prev = prev.span;
            self.error(
                Diagnostic::error(
                    Code::UpdatedTwice,
                    format!("state `{}` is updated twice", self.ir.states[sid].path),
                    stmt.span,
                )
                .with_label_text("second update")
                .with_secondary(prev, "first update here")
                .with_hint("each state has exactly one equation per step; combine them, or use a second state"),
            );
            return;
        }
        let kind = if is_ode {
            ir::UpdateKind::Ode { coef: c }
        } else {
            ir::UpdateKind::Next
        };
        self.ir.states[sid].update = Some(ir::Update {
            phase,
            kind,
            rhs: r.id,
            span: stmt.span,
            reset: None,
        });
    }

    /// `on cond { x = value ... }`: records one pending reset per assignment; they are attached
    /// to the states' equations once the instance's equations are all defined
    /// ([`Self::apply_resets`]).
    fn define_reset(
        &mut self,
        fr: &mut Frame<'a>,
        cond: &'a ast::Expr,
        body: &'a [ast::Stmt],
        phase: u32,
    ) {
        let c = self.expr(fr, cond);
        self.expect_ty(c, Ty::Bool, cond.span, "the condition of `on`");
        let mut seen: Vec<(ir::StateId, Span)> = Vec::new();
        for s in body {
            let ast::StmtKind::Wire { target, value } = &s.kind else {
                self.error(
                    Diagnostic::error(
                        Code::NotAState,
                        "an `on` block holds only assignments of states, `x = value`",
                        s.span,
                    )
                    .with_label_text("not an assignment")
                    .with_hint("e.g. `on v > theta { v = v_reset }`; declare and update states in the circuit body"),
                );
                continue;
            };
            let Some(sid) = self.resolve_state_target(fr, target) else {
                continue;
            };
            if let Some(&(_, first)) = seen.iter().find(|(x, _)| *x == sid) {
                self.error(
                    Diagnostic::error(
                        Code::UpdatedTwice,
                        format!(
                            "state `{}` is set twice in one `on` block",
                            self.ir.states[sid].path
                        ),
                        s.span,
                    )
                    .with_label_text("set again")
                    .with_secondary(first, "first set here"),
                );
                continue;
            }
            seen.push((sid, s.span));
            let sty = self.ir.states[sid].ty;
            let v = self.expr(fr, value);
            self.expect_ty(v, sty, value.span, "the value a reset sets");
            if c.ty == Some(Ty::Bool) && v.ty == Some(sty) {
                self.resets.push(super::PendingReset {
                    state: sid,
                    cond: c.id,
                    value: v.id,
                    span: s.span,
                    phase,
                });
            }
        }
    }

    /// Attaches the pending resets (in source order, the first that holds wins): a discrete
    /// update becomes `if cond then value else rhs`; a differential equation keeps its
    /// integrator and gets `Update::reset`; a state without an equation holds its value
    /// unless reset.
    pub(super) fn apply_resets(&mut self) {
        let pending = std::mem::take(&mut self.resets);
        for r in pending.into_iter().rev() {
            let ty = self.ir.states[r.state].ty;
            let span = r.span;
            if let Some(u) = &self.ir.states[r.state].update
                && u.phase != r.phase
            {
                let at = u.span;
                self.error(
                    Diagnostic::error(
                        Code::UpdatedTwice,
                        format!(
                            "the reset of `{}` is in another phase than its equation",
                            self.ir.states[r.state].path
                        ),
                        span,
                    )
                    .with_label_text("reset here")
                    .with_secondary(at, "its equation")
                    .with_hint("a reset is read where its equation is: write the `on` block in the same `then` block as the equation (or both outside)"),
                );
                continue;
            }
            match self.ir.states[r.state].update {
                None => {
                    let held = self.push(ExprKind::State(r.state), ty, span);
                    let rhs = self.select(r.cond, r.value, held, ty, span);
                    self.ir.states[r.state].update = Some(ir::Update {
                        phase: r.phase,
                        kind: ir::UpdateKind::Next,
                        rhs,
                        span,
                        reset: None,
                    });
                }
                Some(ir::Update {
                    kind: ir::UpdateKind::Next,
                    rhs,
                    ..
                }) => {
                    let rhs = self.select(r.cond, r.value, rhs, ty, span);
                    if let Some(u) = &mut self.ir.states[r.state].update {
                        u.rhs = rhs;
                    }
                }
                Some(ir::Update {
                    kind: ir::UpdateKind::Ode { .. },
                    reset,
                    ..
                }) => {
                    let reset = match reset {
                        None => ir::Reset {
                            cond: r.cond,
                            value: r.value,
                        },
                        Some(later) => {
                            let cond = self
                                .op(ir::BinaryOp::Or, r.cond, later.cond, Ty::Bool, span)
                                .id;
                            let value = self.select(r.cond, r.value, later.value, ty, span);
                            ir::Reset { cond, value }
                        }
                    };
                    if let Some(u) = &mut self.ir.states[r.state].update {
                        u.reset = Some(reset);
                    }
                }
            }
        }
    }

    pub(super) fn resolve_state_target(
        &mut self,
        fr: &mut Frame<'a>,
        target: &'a ast::Path,
    ) -> Option<ir::StateId> {
        let seg = &target.segments[0];
        let sym = fr.syms.get(seg.name.name.as_str()).map(|s| s.0.clone());
        let Some(Sym::State { len, ids, .. }) = sym else {
            let what = match sym {
                None => "is not declared".to_string(),
                Some(s) => format!("is {}", s.describe()),
            };
            let states = fr.names_where(|s| matches!(s, Sym::State { .. }));
            let mut d = Diagnostic::error(
                Code::NotAState,
                format!("`{}` {what}; only states have equations", seg.name.name),
                seg.name.span,
            )
            .with_label_text("not a state");
            if let Some(h) = crate::suggest::hint(&seg.name.name, "states", &states) {
                d = d.with_hint(h);
            } else {
                d = d.with_hint("declare it first: `state x = 0`");
            }
            self.error(d);
            return None;
        };
        if target.segments.len() > 1 {
            self.error(Diagnostic::error(
                Code::NotAState,
                "only this circuit's own states can be updated here",
                target.span,
            ));
            return None;
        }
        let i = self.element_index(fr, &seg.name, &seg.indices, len)?;
        Some(ids[i])
    }

    pub(super) fn define_wire(
        &mut self,
        fr: &mut Frame<'a>,
        target: &'a ast::Path,
        value: &'a ast::Expr,
    ) {
        let seg0 = &target.segments[0];
        let sym = fr.syms.get(seg0.name.name.as_str()).map(|s| s.0.clone());
        let Some(Sym::Node { len, insts }) = sym else {
            let msg = match &sym {
                Some(Sym::State { .. }) => format!(
                    "`{}` is a state; write `{}(t+1) = ...` or `d({})/dt = ...` to update it",
                    seg0.name.name, seg0.name.name, seg0.name.name
                ),
                Some(s) => format!(
                    "`{}` is {}; only node inputs can be wired",
                    seg0.name.name,
                    s.describe()
                ),
                None => format!("unknown node `{}`", seg0.name.name),
            };
            let code = if sym.is_none() {
                Code::UnknownName
            } else {
                Code::NotAnInput
            };
            let mut d = Diagnostic::error(code, msg, seg0.name.span).with_label_text("not a node");
            if sym.is_none() {
                let nodes = fr.names_where(|s| matches!(s, Sym::Node { .. }));
                if let Some(h) = crate::suggest::hint(&seg0.name.name, "nodes", &nodes) {
                    d = d.with_hint(h);
                }
            }
            self.error(d);
            return;
        };
        let Some(i) = self.element_index(fr, &seg0.name, &seg0.indices, len) else {
            return;
        };
        let inst = insts[i];
        if target.segments.len() != 2 {
            self.error(
                Diagnostic::error(
                    Code::NotAnInput,
                    "a wiring target is `node.input`, `node[i].input` or `node.input[k]`",
                    target.span,
                )
                .with_label_text("not a node input"),
            );
            return;
        }
        let port = &target.segments[1].name;
        let found = self.instances[inst]
            .inputs
            .get(port.name.as_str())
            .map(|pr| (pr.len, pr.ty));
        let Some((len, ty)) = found else {
            let info = &self.instances[inst];
            let is_output = info.outputs.contains_key(port.name.as_str());
            let names: Vec<String> = info.inputs.keys().map(|k| k.to_string()).collect();
            let circuit = info.circuit.to_string();
            let mut d = if is_output {
                Diagnostic::error(
                    Code::NotAnInput,
                    format!(
                        "`{}` is an output of `{circuit}`; outputs cannot be wired",
                        port.name
                    ),
                    port.span,
                )
                .with_label_text("an output")
            } else {
                Diagnostic::error(
                    Code::UnknownPort,
                    format!("circuit `{circuit}` has no input `{}`", port.name),
                    port.span,
                )
                .with_label_text("no such input")
            };
            match crate::suggest::hint(&port.name, "inputs", &names) {
                Some(h) => d = d.with_hint(h),
                None => d = d.with_hint(format!("`{circuit}` has no inputs")),
            }
            self.error(d);
            return;
        };
        let indices = &target.segments[1].indices;
        // A scalar input wired without an index, the common case, needs no name for messages.
        let k = if len.is_none() && indices.is_empty() {
            0
        } else {
            let shown = format!("{}.{}", written(seg0), port.name);
            let wire = Some(PortUse::Wire);
            let Some(k) = self.element_of(fr, &shown, port.span, indices, len, wire) else {
                return;
            };
            k
        };
        let vid = self.instances[inst].inputs[port.name.as_str()].ids[k];
        let t = self.expr(fr, value);
        self.expect_ty(t, ty, value.span, "the wired value");
        let key = (port.name.as_str(), k);
        if let Some(prev) = self.instances[inst].wired.get(&key).copied() {
            self.error(
                Diagnostic::error(
                    Code::WiredTwice,
                    format!("input `{}` is wired twice", self.ir.values[vid].path),
                    target.span,
                )
                .with_label_text("second wiring")
                .with_secondary(prev, "first wired here")
                .with_hint("add the two signals in one wiring: `node.in = a + b`"),
            );
            return;
        }
        self.instances[inst].wired.insert(key, target.span);
        self.ir.values[vid].expr = Some(t.id);
        self.ir.values[vid].span = target.span;
    }
}

/// The index variable of an array declaration `name[i in 0..N]`, if it has one.
fn index_var(index: Option<&ast::IndexDim>) -> Option<&str> {
    match index {
        Some(ast::IndexDim::Named { var, .. }) => Some(var.name.as_str()),
        _ => None,
    }
}
