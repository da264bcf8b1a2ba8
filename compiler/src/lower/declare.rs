//! Pass 1 of lowering an instance: every name gets its IR entities (parameters, states,
//! values, delays, enums, settings), then `node` declarations are instantiated.

use spinal_grammar::ast;
use spinal_grammar::{Code, Diagnostic, Span};

use super::frame::{ConstEntry, ConstState, Frame, Sym};
use super::ports::meta_unit;
use super::*;
use crate::ir::{self, ExprKind, Ty, ValueId, ValueKind};

impl<'a> Lowerer<'a> {
    pub(super) fn declare_name(
        &mut self,
        fr: &mut Frame<'a>,
        name: &'a ast::Ident,
        sym: Sym,
    ) -> bool {
        if matches!(name.name.as_str(), "t" | "dt" | "pi") {
            self.error(
                Diagnostic::error(Code::ReservedName, format!("`{}` is a built-in name", name.name), name.span)
                    .with_label_text("reserved")
                    .with_hint("`t` is the time, `dt` the time step and `pi` the constant π; pick another name"),
            );
            return false;
        }
        if let Some((_, first)) = fr.syms.get(name.name.as_str()) {
            let first = *first;
            self.error(
                Diagnostic::error(
                    Code::DuplicateName,
                    format!("`{}` is declared twice", name.name),
                    name.span,
                )
                .with_label_text("second declaration")
                .with_secondary(first, "first declared here"),
            );
            return false;
        }
        fr.syms.insert(name.name.as_str(), (sym, name.span));
        true
    }

    /// Pass 1 for one statement.
    pub(super) fn declare(&mut self, fr: &mut Frame<'a>, stmt: &'a ast::Stmt, info: usize) {
        use ast::StmtKind as K;
        if !self.budget_ok(stmt.span) {
            return;
        }
        match &stmt.kind {
            K::Param {
                name, dims, meta, ..
            } if dims.is_empty() && fr.runtime_params.contains(&name.name.as_str()) => {
                let unit = self.unit_attr(meta, "a parameter");
                let path = fr.path(&name.name, None);
                let id = self.push_value(path, Ty::Num, ValueKind::Let, name.span, unit);
                self.declare_name(
                    fr,
                    name,
                    Sym::Value {
                        len: None,
                        ids: vec![id].into(),
                        ty: Ty::Num,
                        is_let: true,
                    },
                );
            }
            K::Param {
                name, dims, meta, ..
            } => {
                let unit = self.unit_attr(meta, "a parameter");
                let mut shape = Vec::new();
                for d in dims {
                    match self.const_len(fr, d, "an array dimension") {
                        Some(n) => shape.push(n),
                        None => return,
                    }
                }
                let total: usize = shape.iter().product();
                if total as i64 > MAX_ARRAY_LEN {
                    self.error(Diagnostic::error(
                        Code::TooBig,
                        "parameter array is too large",
                        stmt.span,
                    ));
                    return;
                }
                let mut ids = Vec::with_capacity(total);
                for flat in 0..total {
                    let mut path = fr.path(&name.name, None);
                    if !shape.is_empty() {
                        path.push_str(&index_suffix(&shape, flat));
                    }
                    let placeholder = self.push(ExprKind::Const(0.0), Ty::Num, name.span);
                    ids.push(self.ir.params.push(ir::Param {
                        path,
                        default: placeholder,
                        span: name.span,
                        unit: unit.clone(),
                    }));
                }
                self.declare_name(
                    fr,
                    name,
                    Sym::Param {
                        shape: shape.into(),
                        ids: ids.into(),
                    },
                );
            }
            K::Const { name, value } => {
                let idx = fr.consts.len();
                fr.consts.push(ConstEntry {
                    name: name.name.clone(),
                    expr: value,
                    state: ConstState::Pending,
                });
                self.declare_name(fr, name, Sym::Const(idx));
            }
            K::Input {
                name,
                index,
                ty,
                meta,
                ..
            } => {
                let ty = ty_of(*ty);
                let Some(len) = self.port_len(fr, index.as_ref()) else {
                    return;
                };
                let n = len.unwrap_or(1);
                if fr.is_root {
                    let ids = (0..n)
                        .map(|i| {
                            self.ir.inputs.push(ir::Input {
                                name: fr.path(&name.name, len.map(|_| i)),
                                ty,
                                default: 0.0,
                                meta: Default::default(),
                                span: name.span,
                            })
                        })
                        .collect();
                    self.declare_name(fr, name, Sym::RootInput { len, ids, ty });
                } else {
                    let ids: Vec<ValueId> = (0..n)
                        .map(|i| {
                            self.new_value(
                                fr,
                                &name.name,
                                len.map(|_| i),
                                ty,
                                ValueKind::NodeInput,
                                name.span,
                            )
                        })
                        .collect();
                    for &v in &ids {
                        self.ir.values[v].unit = meta_unit(meta);
                    }
                    self.instances[info].inputs.insert(
                        name.name.as_str(),
                        PortRef {
                            len,
                            ids: ids.clone(),
                            ty,
                        },
                    );
                    self.declare_name(
                        fr,
                        name,
                        Sym::Value {
                            len,
                            ids: ids.into(),
                            ty,
                            is_let: false,
                        },
                    );
                }
            }
            K::Output {
                name, index, meta, ..
            } => {
                let Some(len) = self.port_len(fr, index.as_ref()) else {
                    return;
                };
                // The type is known once the expression is lowered; assume Num until then.
                let ids: Vec<ValueId> = (0..len.unwrap_or(1))
                    .map(|i| {
                        self.new_value(
                            fr,
                            &name.name,
                            len.map(|_| i),
                            Ty::Num,
                            ValueKind::Output,
                            name.span,
                        )
                    })
                    .collect();
                for &v in &ids {
                    self.ir.values[v].unit = meta_unit(meta);
                }
                if self.declare_name(
                    fr,
                    name,
                    Sym::Value {
                        len,
                        ids: ids.clone().into(),
                        ty: Ty::Num,
                        is_let: false,
                    },
                ) {
                    if fr.is_root {
                        for &v in &ids {
                            self.ir.outputs.push(ir::Output {
                                name: self.ir.values[v].path.clone(),
                                value: v,
                                meta: Default::default(),
                            });
                        }
                    }
                    self.instances[info].outputs.insert(
                        name.name.as_str(),
                        PortRef {
                            len,
                            ids,
                            ty: Ty::Num,
                        },
                    );
                }
            }
            K::State {
                name,
                index,
                ty,
                init,
                meta,
            } => {
                let unit = self.unit_attr(meta, "a state");
                let ty = ty.map_or_else(|| infer_ty(fr, init), |t| ty_of(Some(t)));
                let Some(len) = self.index_len(fr, index.as_ref()) else {
                    return;
                };
                let mut ids = Vec::new();
                for i in 0..len.unwrap_or(1) {
                    let path = fr.path(&name.name, len.map(|_| i));
                    let init = self.push(ExprKind::Const(0.0), ty, name.span);
                    ids.push(self.ir.states.push(ir::State {
                        path,
                        ty,
                        init,
                        update: None,
                        span: name.span,
                        unit: unit.clone(),
                    }));
                }
                self.declare_name(
                    fr,
                    name,
                    Sym::State {
                        len,
                        ids: ids.into(),
                        ty,
                    },
                );
            }
            K::Let {
                name,
                index,
                cols: Some(cols),
                ty,
                value,
                meta,
            } => {
                let unit = self.unit_attr(meta, "a `let`");
                let ty = ty.map_or_else(|| infer_ty(fr, value), |t| ty_of(Some(t)));
                let (Some(Some(rows)), Some(Some(n_cols))) = (
                    self.index_len(fr, index.as_ref()),
                    self.index_len(fr, Some(&**cols)),
                ) else {
                    return;
                };
                let cells = rows.saturating_mul(n_cols);
                if cells > super::MAX_TABLE_CELLS {
                    self.error(
                        Diagnostic::error(
                            Code::BadIndex,
                            format!(
                                "a table of {rows} x {n_cols} has {cells} cells; the limit is {}",
                                super::MAX_TABLE_CELLS
                            ),
                            name.span,
                        )
                        .with_label_text("too large"),
                    );
                    return;
                }
                let mut ids = Vec::with_capacity(cells);
                for i in 0..rows {
                    for j in 0..n_cols {
                        let path = format!("{}{}[{i}][{j}]", fr.prefix, name.name);
                        ids.push(self.push_value(
                            path,
                            ty,
                            ValueKind::Let,
                            name.span,
                            unit.clone(),
                        ));
                    }
                }
                self.declare_name(
                    fr,
                    name,
                    Sym::Grid {
                        rows,
                        cols: n_cols,
                        ids: ids.into(),
                        ty,
                    },
                );
            }
            K::Let {
                name,
                index,
                ty,
                value,
                meta,
                ..
            } => {
                let unit = self.unit_attr(meta, "a `let`");
                let ty = ty.map_or_else(|| infer_ty(fr, value), |t| ty_of(Some(t)));
                let Some(len) = self.index_len(fr, index.as_ref()) else {
                    return;
                };
                let mut ids = Vec::new();
                for i in 0..len.unwrap_or(1) {
                    let path = fr.path(&name.name, len.map(|_| i));
                    ids.push(self.push_value(path, ty, ValueKind::Let, name.span, unit.clone()));
                }
                self.declare_name(
                    fr,
                    name,
                    Sym::Value {
                        len,
                        ids: ids.into(),
                        ty,
                        is_let: true,
                    },
                );
            }
            K::Delay {
                name,
                len,
                len_unit: Some(unit),
                ..
            } => {
                // A duration: the line is made with length 1 and sized in steps once the
                // instance's `dt` is known (`resolve_timed_delays`).
                let seconds = self.const_seconds(fr, len, *unit);
                let id = self.declare_delay_line(fr, name, 1);
                if let Some(s) = seconds {
                    fr.timed_delays.push((id, s, len.span));
                }
            }
            K::Delay { name, len, .. } => {
                // On a bad length the name is still declared (length 1) so that its uses do not
                // produce "unknown name" errors of their own; the circuit is rejected anyway.
                let n = match self.const_len(fr, len, "a delay length") {
                    Some(0) => {
                        self.error(
                            Diagnostic::error(
                                Code::BadDelay,
                                "a delay line needs a length of at least 1",
                                len.span,
                            )
                            .with_label_text("length 0")
                            .with_hint(format!(
                                "`{0}[0]` is the source itself; `delay {0}[N] = ...` keeps the last N values, read as `{0}[1]`..`{0}[N]`",
                                name.name
                            )),
                        );
                        1
                    }
                    Some(n) => n,
                    None => 1,
                };
                self.declare_delay_line(fr, name, n as u32);
            }
            K::Enum { name, variants } => {
                let mut names: Vec<String> = Vec::new();
                for v in variants {
                    if names.contains(&v.name) {
                        self.error(
                            Diagnostic::error(
                                Code::DuplicateName,
                                format!("variant `{}` is listed twice", v.name),
                                v.span,
                            )
                            .with_label_text("duplicate variant"),
                        );
                    }
                    names.push(v.name.clone());
                }
                self.declare_name(fr, name, Sym::Enum(names.into()));
            }
            K::Dt(e) => {
                let t = self.expr(fr, e);
                match self.ir.exprs[t.id].kind {
                    ExprKind::Const(v) if v.is_finite() && v > 0.0 => {
                        if fr.is_root {
                            let d = self.push(ExprKind::Const(v), Ty::Num, e.span);
                            let dt = self.ir.dt_param();
                            self.ir.params[dt].default = d;
                            self.ir.params[dt].span = stmt.span;
                        } else {
                            // The node's own step (see `rates`): it may open a block.
                            fr.own_dt = Some((v, stmt.span));
                        }
                    }
                    _ if t.ty.is_none() => {}
                    _ => self.error(
                        Diagnostic::error(
                            Code::BadSetting,
                            "`dt` must be a positive constant (seconds)",
                            e.span,
                        )
                        .with_label_text("not a positive constant"),
                    ),
                }
            }
            K::Integrator(id) => match ir::Integrator::parse(&id.name) {
                Some(m) if fr.is_root => self.ir.integrator = m,
                Some(m) => fr.own_integrator = Some((m, stmt.span)),
                None => self.error(super::rates::unknown_integrator(id)),
            },
            K::Node { .. }
            | K::For { .. }
            | K::Then(_)
            | K::On { .. }
            | K::If { .. }
            | K::Ode { .. }
            | K::Next { .. }
            | K::Wire { .. } => {}
        }
    }

    /// Declares delay line `name` of `len` steps (its source and initial value come in pass 2).
    fn declare_delay_line(
        &mut self,
        fr: &mut Frame<'a>,
        name: &'a ast::Ident,
        len: u32,
    ) -> crate::ir::DelayId {
        let dummy = self.push(ExprKind::Const(0.0), Ty::Num, name.span);
        let id = self.ir.delays.push(ir::Delay {
            path: format!("{}{}", fr.prefix, name.name),
            len,
            source: dummy,
            init: dummy,
            span: name.span,
            edge: None,
            call: None,
            in_outputs: false,
            seconds: None,
        });
        self.declare_name(fr, name, Sym::Delay(id));
        id
    }

    pub(super) fn new_value(
        &mut self,
        fr: &Frame<'a>,
        local: &str,
        index: Option<usize>,
        ty: Ty,
        kind: ValueKind,
        span: Span,
    ) -> ValueId {
        self.push_value(fr.path(local, index), ty, kind, span, None)
    }

    /// A value named `path` whose definition comes in pass 2.
    pub(super) fn push_value(
        &mut self,
        path: String,
        ty: Ty,
        kind: ValueKind,
        span: Span,
        unit: Option<String>,
    ) -> ValueId {
        self.ir.values.push(ir::Value {
            path,
            ty,
            kind,
            expr: None,
            span,
            unit,
        })
    }

    pub(super) fn declare_node(&mut self, fr: &mut Frame<'a>, stmt: &'a ast::Stmt) {
        let ast::StmtKind::Node {
            name,
            index,
            circuit,
            args,
            settings,
        } = &stmt.kind
        else {
            return;
        };
        let Some((cfile, cdef)) = self.find_circuit(fr.file, &circuit.name) else {
            let known = self.visible_circuits(fr.file);
            let mut d = Diagnostic::error(
                Code::UnknownCircuit,
                format!("unknown circuit `{}`", circuit.name),
                circuit.span,
            )
            .with_label_text("not defined in this file or its imports");
            d = d.with_hint(
                match crate::suggest::hint(&circuit.name, "circuits", &known) {
                    Some(h) => h,
                    None => "define it in this file or `import \"path/to/file.circuit\"`".into(),
                },
            );
            self.error(d);
            return;
        };
        if let Some(pos) = self.stack.iter().position(|(n, _)| *n == cdef.name.name) {
            let chain: Vec<String> = self.stack[pos..]
                .iter()
                .map(|(n, _)| n.clone())
                .chain([cdef.name.name.clone()])
                .collect();
            let mut d = Diagnostic::error(
                Code::RecursiveInstance,
                format!(
                    "circuit `{}` instantiates itself: {}",
                    cdef.name.name,
                    chain.join(" -> ")
                ),
                circuit.span,
            )
            .with_label_text("recursive instantiation");
            for (n, s) in &self.stack[pos + 1..] {
                d = d.with_secondary(*s, format!("`{n}` instantiated here"));
            }
            self.error(d);
            return;
        }
        let (len, var) = match index {
            None => (None, None),
            Some(ast::IndexDim::Size(e)) => match self.const_len(fr, e, "a node array size") {
                Some(n) => (Some(n), None),
                None => return,
            },
            Some(ast::IndexDim::Named { var, range }) => match self.range0(fr, range) {
                Some(n) => (Some(n), Some(var)),
                None => return,
            },
        };
        let mut insts = Vec::new();
        let mut starts: Vec<(u32, u32)> = Vec::new();
        let mut template = None;
        for i in 0..len.unwrap_or(1) {
            if !self.budget_ok(stmt.span) {
                return;
            }
            let start = self.mark();
            if let Some(v) = var {
                fr.loops.push((v.name.as_str(), i as f64));
            }
            let mut ov: Overrides<'a> = Overrides::new();
            for a in args {
                // A run-time value is fine (the parameter becomes a value of the instance,
                // `inline_instance`); a static use of it inside the node says so.
                let t = self.expr(fr, &a.value);
                if t.ty == Some(Ty::Bool) {
                    self.error(type_error(a.value.span, Ty::Num, Ty::Bool, "a parameter"));
                }
                if ov.insert(a.name.name.as_str(), (t, a.name.span)).is_some() {
                    self.error(Diagnostic::error(
                        Code::DuplicateName,
                        format!("parameter `{}` is overridden twice", a.name.name),
                        a.name.span,
                    ));
                }
            }
            let node_settings = self.node_settings(fr, settings);
            if var.is_some() {
                fr.loops.pop();
            }
            let mut prefix = fr.path(&name.name, len.map(|_| i));
            prefix.push('.');
            starts.push((self.ir.states.len() as u32, self.ir.params.len() as u32));
            // Every instance after the first is a copy of it when its overrides allow.
            if let Some(t) = &template
                && let Some(info) = self.replicate(t, start, &ov, &node_settings, &prefix)
            {
                insts.push(info);
                continue;
            }
            let body = self.mark();
            let kept = (i == 0 && len.is_some_and(|n| n > 1)).then(|| ov.clone());
            insts.push(self.inline_instance(
                cfile,
                cdef,
                prefix.clone(),
                ov,
                node_settings,
                Some(stmt.span),
            ));
            if let Some(ov) = kept {
                template = self.template(start, body, &ov, node_settings, &prefix);
            }
        }
        starts.push((self.ir.states.len() as u32, self.ir.params.len() as u32));
        if let Some(n) = len {
            self.record_array(format!("{}{}", fr.prefix, name.name), n, &starts);
        }
        self.declare_name(
            fr,
            name,
            Sym::Node {
                len,
                insts: insts.into(),
            },
        );
    }

    /// Records a node array if its instances own regular, contiguous state and parameter ranges.
    pub(super) fn record_array(&mut self, path: String, n: usize, starts: &[(u32, u32)]) {
        if n < 2 || starts.len() != n + 1 {
            return;
        }
        let (s0, p0) = starts[0];
        let (s1, p1) = starts[1];
        let (sp, pp) = (s1 - s0, p1 - p0);
        let regular = starts
            .iter()
            .enumerate()
            .all(|(k, &(s, p))| s == s0 + k as u32 * sp && p == p0 + k as u32 * pp);
        if regular && sp > 0 {
            self.ir.arrays.push(ir::NodeArray {
                path,
                n: n as u32,
                state_first: s0,
                states_per: sp,
                param_first: p0,
                params_per: pp,
            });
        }
    }
}
