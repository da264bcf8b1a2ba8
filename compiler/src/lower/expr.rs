//! Lowering of expressions: name resolution, type checking and folding.

use spinal_grammar::{Code, Diagnostic, ast};

use super::frame::{Frame, Sym};
use super::{Lowerer, PortUse, Typed, written};
use crate::ir::{BinaryOp, ExprKind, Func, Ty, UnaryOp};

impl<'a> Lowerer<'a> {
    /// Lowers an expression in the scope of `fr`.
    pub(crate) fn expr(&mut self, fr: &mut Frame<'a>, e: &'a ast::Expr) -> Typed {
        use ast::ExprKind as A;
        let span = e.span;
        match &e.kind {
            A::Number(v) => self.typed(ExprKind::Const(*v), Ty::Num, span),
            A::Bool(b) => self.typed(ExprKind::Const(if *b { 1.0 } else { 0.0 }), Ty::Bool, span),
            A::Path(p) => self.path(fr, p),
            A::Unary { op, operand } => {
                let a = self.expr(fr, operand);
                let (op, ty) = match op {
                    ast::UnaryOp::Neg => (UnaryOp::Neg, Ty::Num),
                    ast::UnaryOp::Not => (UnaryOp::Not, Ty::Bool),
                };
                self.expect_ty(
                    a,
                    ty,
                    operand.span,
                    if ty == Ty::Num {
                        "the operand of `-`"
                    } else {
                        "the operand of `not`"
                    },
                );
                if a.ty.is_none() {
                    return self.poison(span);
                }
                self.typed(ExprKind::Unary { op, arg: a.id }, ty, span)
            }
            A::Binary { op, lhs, rhs } => {
                let l = self.expr(fr, lhs);
                let r = self.expr(fr, rhs);
                let (Some(lt), Some(rt)) = (l.ty, r.ty) else {
                    return self.poison(span);
                };
                use ast::BinaryOp as B;
                let (irop, operand_ty, result_ty) = match op {
                    B::Add => (BinaryOp::Add, Some(Ty::Num), Ty::Num),
                    B::Sub => (BinaryOp::Sub, Some(Ty::Num), Ty::Num),
                    B::Mul => (BinaryOp::Mul, Some(Ty::Num), Ty::Num),
                    B::Div => (BinaryOp::Div, Some(Ty::Num), Ty::Num),
                    B::Rem => (BinaryOp::Rem, Some(Ty::Num), Ty::Num),
                    B::Lt => (BinaryOp::Lt, Some(Ty::Num), Ty::Bool),
                    B::Le => (BinaryOp::Le, Some(Ty::Num), Ty::Bool),
                    B::Gt => (BinaryOp::Gt, Some(Ty::Num), Ty::Bool),
                    B::Ge => (BinaryOp::Ge, Some(Ty::Num), Ty::Bool),
                    B::Eq => (BinaryOp::Eq, None, Ty::Bool),
                    B::Ne => (BinaryOp::Ne, None, Ty::Bool),
                    B::And => (BinaryOp::And, Some(Ty::Bool), Ty::Bool),
                    B::Or => (BinaryOp::Or, Some(Ty::Bool), Ty::Bool),
                    B::Pow => {
                        self.expect_ty(l, Ty::Num, lhs.span, "the base of `^`");
                        self.expect_ty(r, Ty::Num, rhs.span, "the exponent of `^`");
                        if lt != Ty::Num || rt != Ty::Num {
                            return self.poison(span);
                        }
                        return self.typed(
                            ExprKind::Call2 {
                                func: Func::Pow,
                                a: l.id,
                                b: r.id,
                            },
                            Ty::Num,
                            span,
                        );
                    }
                };
                match operand_ty {
                    Some(want) => {
                        if lt != want || rt != want {
                            let what = format!("an operand of `{}`", op.symbol());
                            self.expect_ty(l, want, lhs.span, &what);
                            self.expect_ty(r, want, rhs.span, &what);
                            return self.poison(span);
                        }
                    }
                    None => {
                        if lt != rt {
                            self.error(
                                Diagnostic::error(
                                    Code::TypeMismatch,
                                    format!("cannot compare a {} with a {}", lt.name(), rt.name()),
                                    span,
                                )
                                .with_secondary(lhs.span, format!("a {}", lt.name()))
                                .with_secondary(rhs.span, format!("a {}", rt.name())),
                            );
                            return self.poison(span);
                        }
                    }
                }
                self.typed(
                    ExprKind::Binary {
                        op: irop,
                        lhs: l.id,
                        rhs: r.id,
                    },
                    result_ty,
                    span,
                )
            }
            A::If { cond, then, else_ } => {
                let c = self.expr(fr, cond);
                // A condition known at compile time (a loop variable's `i > 0`) rules a branch
                // out: only the other one is lowered, so an open chain's `if i > 0 then r[i - 1]
                // else 0` is fine at i = 0 (`docs/language.md`, "Compile-time structure").
                if c.ty == Some(Ty::Bool)
                    && let ExprKind::Const(v) = self.ir.exprs[c.id].kind
                {
                    return self.expr(fr, if v != 0.0 { then } else { else_ });
                }
                let a = self.expr(fr, then);
                let b = self.expr(fr, else_);
                self.expect_ty(c, Ty::Bool, cond.span, "the condition of `if`");
                let (Some(_), Some(at), Some(bt)) = (c.ty, a.ty, b.ty) else {
                    return self.poison(span);
                };
                if c.ty != Some(Ty::Bool) {
                    return self.poison(span);
                }
                if at != bt {
                    self.error(
                        Diagnostic::error(
                            Code::TypeMismatch,
                            "the two branches of `if` have different types",
                            span,
                        )
                        .with_secondary(then.span, format!("a {}", at.name()))
                        .with_secondary(else_.span, format!("a {}", bt.name())),
                    );
                    return self.poison(span);
                }
                self.typed(
                    ExprKind::Select {
                        cond: c.id,
                        then: a.id,
                        else_: b.id,
                    },
                    at,
                    span,
                )
            }
            A::Call { func, args } => self.call(fr, func, args, span),
            A::Sum { var, range, body } => {
                let Some((lo, hi)) = self.const_range(fr, range) else {
                    return self.poison(span);
                };
                let mut acc: Option<Typed> = None;
                for i in lo..hi {
                    // Past the size limit (`E0313`, reported once) a sum stops: nested sums
                    // would otherwise go on for the product of their lengths.
                    if self.too_big {
                        return self.poison(span);
                    }
                    fr.loops.push((var.name.as_str(), i as f64));
                    let t = self.expr(fr, body);
                    fr.loops.pop();
                    self.expect_ty(t, Ty::Num, body.span, "the body of `sum`");
                    if t.ty != Some(Ty::Num) {
                        return self.poison(span);
                    }
                    acc = Some(match acc {
                        None => t,
                        Some(a) => self.typed(
                            ExprKind::Binary {
                                op: BinaryOp::Add,
                                lhs: a.id,
                                rhs: t.id,
                            },
                            Ty::Num,
                            span,
                        ),
                    });
                }
                acc.unwrap_or_else(|| self.typed(ExprKind::Const(0.0), Ty::Num, span))
            }
        }
    }

    fn typed(&mut self, kind: ExprKind, ty: Ty, span: spinal_grammar::Span) -> Typed {
        Typed {
            id: self.push(kind, ty, span),
            ty: Some(ty),
        }
    }

    fn call(
        &mut self,
        fr: &mut Frame<'a>,
        func: &ast::Ident,
        args: &'a [ast::Expr],
        span: spinal_grammar::Span,
    ) -> Typed {
        let name = func.name.as_str();
        let builtin = name == "clamp" || Func::from_name(name).is_some();
        let event = super::events::EVENT_FUNCTIONS.contains(&name);
        let noisy = super::noise::NOISE_FUNCTIONS.contains(&name);
        if let Some((file, f)) = self.find_function(fr.file, name) {
            if builtin || event || noisy {
                self.error(
                    Diagnostic::error(
                        Code::DuplicateName,
                        format!("function `{name}` has the name of a built-in function"),
                        f.name.span,
                    )
                    .with_label_text("a built-in's name")
                    .with_hint("rename the function; built-ins keep their names"),
                );
                return self.poison(span);
            }
            return self.user_call(fr, file, f, args, span);
        }
        if (event || noisy) && fr.function.is_some() {
            return self.impure(fr, &format!("calls `{name}`, which keeps a memory"), span);
        }
        if let Some(t) = self.noise_call(fr, func, args, span) {
            return t;
        }
        if let Some(t) = self.event_call(fr, func, args, span) {
            return t;
        }
        let arity = match name {
            "clamp" => 3,
            _ => match Func::from_name(name) {
                Some(f) => f.arity(),
                None => {
                    let mut names: Vec<String> =
                        Func::ALL.iter().map(|f| f.name().to_string()).collect();
                    names.push("clamp".into());
                    names.extend(super::events::EVENT_FUNCTIONS.iter().map(|s| s.to_string()));
                    let mut d = Diagnostic::error(
                        Code::UnknownFunction,
                        format!("unknown function `{name}`"),
                        func.span,
                    )
                    .with_label_text("not a built-in function");
                    names.extend(self.visible_functions(fr.file));
                    names.extend(super::noise::NOISE_FUNCTIONS.iter().map(|s| s.to_string()));
                    if self.find_circuit(fr.file, name).is_some() {
                        d = d.with_hint(format!("`{name}` is a circuit; instantiate it with `node n = {name}()` and read `n.output`"));
                    } else if let Some(h) = crate::suggest::hint(name, "functions", &names) {
                        d = d.with_hint(h);
                    }
                    self.error(d);
                    for a in args {
                        self.expr(fr, a);
                    }
                    return self.poison(span);
                }
            },
        };
        if args.len() != arity {
            self.error(
                Diagnostic::error(
                    Code::Arity,
                    format!(
                        "`{name}` takes {arity} argument{}, found {}",
                        if arity == 1 { "" } else { "s" },
                        args.len()
                    ),
                    span,
                )
                .with_label_text(format!(
                    "{} argument{}",
                    args.len(),
                    if args.len() == 1 { "" } else { "s" }
                )),
            );
            return self.poison(span);
        }
        let mut ids = Vec::with_capacity(3);
        let mut ok = true;
        for a in args {
            let t = self.expr(fr, a);
            if t.ty == Some(Ty::Bool) {
                self.expect_ty(t, Ty::Num, a.span, &format!("an argument of `{name}`"));
            }
            ok &= t.ty == Some(Ty::Num);
            ids.push(t.id);
        }
        if !ok {
            return self.poison(span);
        }
        let kind = match (name, ids.as_slice()) {
            ("clamp", [x, lo, hi]) => ExprKind::Clamp {
                x: *x,
                lo: *lo,
                hi: *hi,
            },
            (_, [a]) => ExprKind::Call1 {
                func: Func::from_name(name).unwrap_or(Func::Abs),
                arg: *a,
            },
            (_, [a, b]) => ExprKind::Call2 {
                func: Func::from_name(name).unwrap_or(Func::Min),
                a: *a,
                b: *b,
            },
            _ => return self.poison(span),
        };
        self.typed(kind, Ty::Num, span)
    }

    /// Resolves a name (with indices and `.port`) used as a value.
    fn path(&mut self, fr: &mut Frame<'a>, p: &'a ast::Path) -> Typed {
        let span = p.span;
        let seg = &p.segments[0];
        let name = seg.name.name.as_str();
        let no_more = |l: &mut Self, what: &str| -> bool {
            if p.segments.len() > 1 {
                l.error(
                    Diagnostic::error(
                        Code::NotIndexable,
                        format!("`{name}` is {what}; it has no ports"),
                        p.segments[1].name.span,
                    )
                    .with_label_text("`.` after a non-node"),
                );
                return false;
            }
            true
        };
        if let Some(v) = fr.loop_var(name) {
            if !seg.indices.is_empty() || !no_more(self, "a loop variable") {
                return self.poison(span);
            }
            return self.typed(ExprKind::Const(v), Ty::Num, span);
        }
        let sym = fr.syms.get(name).map(|s| s.0.clone());
        let Some(sym) = sym else {
            let builtin = match name {
                "pi" => Some((ExprKind::Const(std::f64::consts::PI), true)),
                "t" => Some((ExprKind::Time, false)),
                "dt" => Some((ExprKind::Param(self.dt_param_here()), true)),
                _ => None,
            };
            if let Some((kind, _)) = builtin {
                if !seg.indices.is_empty() || !no_more(self, "built-in") {
                    return self.poison(span);
                }
                if name == "t" && fr.function.is_some() {
                    return self.impure(fr, "reads the time `t`", span);
                }
                return self.typed(kind, Ty::Num, span);
            }
            let names = fr.all_names();
            let label = match fr.function {
                Some(f) => format!("not an argument of `{f}` nor a constant of its file"),
                None => "not declared in this circuit".to_string(),
            };
            let mut d = Diagnostic::error(
                Code::UnknownName,
                format!("unknown name `{name}`"),
                seg.name.span,
            )
            .with_label_text(label);
            if let Some(h) = crate::suggest::hint(name, "names", &names) {
                d = d.with_hint(h);
            }
            self.error(d);
            return self.poison(span);
        };
        match sym {
            Sym::Grid {
                rows,
                cols,
                ids,
                ty,
            } => {
                if !no_more(self, "a `let` table") {
                    return self.poison(span);
                }
                if seg.indices.len() != 2 {
                    self.error(
                        Diagnostic::error(
                            Code::NotIndexable,
                            format!("`{name}` is a table of {rows} x {cols}; read one element, `{name}[i][j]`"),
                            span,
                        )
                        .with_label_text("two indices needed"),
                    );
                    return self.poison(span);
                }
                let i =
                    self.element_of(fr, name, seg.name.span, &seg.indices[..1], Some(rows), None);
                let j =
                    self.element_of(fr, name, seg.name.span, &seg.indices[1..], Some(cols), None);
                match (i, j) {
                    (Some(i), Some(j)) => self.typed(ExprKind::Value(ids[i * cols + j]), ty, span),
                    _ => self.poison(span),
                }
            }
            Sym::Arg { id, ty } => {
                if !seg.indices.is_empty() || !no_more(self, "a function argument") {
                    return self.poison(span);
                }
                Typed { id, ty: Some(ty) }
            }
            Sym::Enum(variants) => {
                let (Some(v), 2, true) =
                    (p.segments.get(1), p.segments.len(), seg.indices.is_empty())
                else {
                    self.error(
                        Diagnostic::error(
                            Code::NotIndexable,
                            format!(
                                "`{name}` is an enum; name a variant, e.g. `{name}.{}`",
                                variants.first().map(String::as_str).unwrap_or("A")
                            ),
                            span,
                        )
                        .with_label_text("an enum, not a value"),
                    );
                    return self.poison(span);
                };
                match variants.iter().position(|x| *x == v.name.name) {
                    Some(i) if v.indices.is_empty() => {
                        self.typed(ExprKind::Const(i as f64), Ty::Num, span)
                    }
                    _ => {
                        let mut d = Diagnostic::error(
                            Code::UnknownName,
                            format!("enum `{name}` has no variant `{}`", v.name.name),
                            v.name.span,
                        )
                        .with_label_text("no such variant");
                        if let Some(h) = crate::suggest::hint(&v.name.name, "variants", &variants) {
                            d = d.with_hint(h);
                        }
                        self.error(d);
                        self.poison(span)
                    }
                }
            }
            Sym::Const(i) => {
                if !seg.indices.is_empty() || !no_more(self, "a constant") {
                    return self.poison(span);
                }
                match self.const_value(fr, i) {
                    Some((v, ty)) => self.typed(ExprKind::Const(v), ty, span),
                    None => self.poison(span),
                }
            }
            Sym::Param { shape, ids } => {
                if !no_more(self, "a parameter") {
                    return self.poison(span);
                }
                if seg.indices.len() != shape.len() {
                    self.error(
                        Diagnostic::error(
                            Code::NotIndexable,
                            format!(
                                "`{name}` has {} dimension{}, indexed with {}",
                                shape.len(),
                                if shape.len() == 1 { "" } else { "s" },
                                seg.indices.len()
                            ),
                            span,
                        )
                        .with_label_text("wrong number of indices"),
                    );
                    return self.poison(span);
                }
                let mut flat = 0usize;
                for (d, ie) in seg.indices.iter().enumerate() {
                    let Some(k) = self.const_int(fr, ie, "a parameter index") else {
                        return self.poison(span);
                    };
                    if k < 0 || k as usize >= shape[d] {
                        self.error(
                            Diagnostic::error(Code::BadIndex, format!("index {k} is out of range for dimension {d} of `{name}` (length {})", shape[d]), ie.span)
                                .with_label_text("out of range"),
                        );
                        return self.poison(span);
                    }
                    flat = flat * shape[d] + k as usize;
                }
                self.typed(ExprKind::Param(ids[flat]), Ty::Num, span)
            }
            Sym::RootInput { len, ids, ty } => {
                let read = Some(PortUse::Read("inputs"));
                let Some(i) = self.element_of(fr, name, seg.name.span, &seg.indices, len, read)
                else {
                    return self.poison(span);
                };
                if !no_more(self, "an input") {
                    return self.poison(span);
                }
                self.typed(ExprKind::Input(ids[i]), ty, span)
            }
            Sym::State { len, ids, ty } => {
                if !no_more(self, "a state") {
                    return self.poison(span);
                }
                match self.element_index(fr, &seg.name, &seg.indices, len) {
                    Some(i) => self.typed(ExprKind::State(ids[i]), ty, span),
                    None => self.poison(span),
                }
            }
            Sym::Value {
                len, ids, is_let, ..
            } => {
                if !no_more(self, "a value") {
                    return self.poison(span);
                }
                let port = (!is_let).then_some(PortUse::Read("ports"));
                match self.element_of(fr, name, seg.name.span, &seg.indices, len, port) {
                    Some(i) => {
                        // The value's recorded type (outputs learn theirs when lowered).
                        let ty = self.ir.values[ids[i]].ty;
                        self.typed(ExprKind::Value(ids[i]), ty, span)
                    }
                    None => self.poison(span),
                }
            }
            Sym::Delay(id) => {
                if !no_more(self, "a delay line") {
                    return self.poison(span);
                }
                let len = self.ir.delays[id].len;
                let [idx] = seg.indices.as_slice() else {
                    self.error(
                        Diagnostic::error(Code::BadDelay, format!("read the delay line with one index: `{name}[k]` is the value k steps ago"), span)
                            .with_label_text(if seg.indices.is_empty() { "missing index" } else { "too many indices" }),
                    );
                    return self.poison(span);
                };
                let k = self.expr(fr, idx);
                self.expect_ty(k, Ty::Num, idx.span, "a delay index");
                if k.ty != Some(Ty::Num) {
                    return self.poison(span);
                }
                if let ExprKind::Const(v) = self.ir.exprs[k.id].kind
                    && (v.fract() != 0.0 || v < 0.0 || v > len as f64)
                {
                    self.error(
                        Diagnostic::error(
                            Code::BadDelay,
                            format!("delay index {v} is outside 0..={len} of `{name}`"),
                            idx.span,
                        )
                        .with_label_text(format!("`{name}` keeps {len} past values")),
                    );
                    return self.poison(span);
                }
                self.typed(
                    ExprKind::DelayRead {
                        delay: id,
                        index: k.id,
                    },
                    Ty::Num,
                    span,
                )
            }
            Sym::Node { len, insts } => {
                let Some(i) = self.element_index(fr, &seg.name, &seg.indices, len) else {
                    return self.poison(span);
                };
                let inst = insts[i];
                let (Some(port), 2) = (p.segments.get(1), p.segments.len()) else {
                    let outs: Vec<String> = self.instances[inst]
                        .outputs
                        .keys()
                        .map(|k| k.to_string())
                        .collect();
                    let mut d = Diagnostic::error(
                        Code::NotIndexable,
                        format!(
                            "`{name}` is a node; read one of its outputs, e.g. `{name}.{}`",
                            outs.first().map(String::as_str).unwrap_or("out")
                        ),
                        span,
                    )
                    .with_label_text("a node, not a value");
                    if let Some(h) = crate::suggest::hint("", "outputs", &outs) {
                        d = d.with_hint(h);
                    }
                    self.error(d);
                    return self.poison(span);
                };
                let info = &self.instances[inst];
                let pname = port.name.name.as_str();
                let found = match info.outputs.get(pname) {
                    Some(o) => Some((o.len, "outputs")),
                    None => info.inputs.get(pname).map(|i| (i.len, "inputs")),
                };
                match found {
                    Some((len, what)) => {
                        // A scalar port read without an index, the common case, needs no
                        // name for messages.
                        let k = if len.is_none() && port.indices.is_empty() {
                            0
                        } else {
                            let shown = format!("{}.{pname}", written(seg));
                            let read = Some(PortUse::Read(what));
                            let pspan = port.name.span;
                            let Some(k) =
                                self.element_of(fr, &shown, pspan, &port.indices, len, read)
                            else {
                                return self.poison(span);
                            };
                            k
                        };
                        let info = &self.instances[inst];
                        let pr = match what {
                            "outputs" => &info.outputs[pname],
                            _ => &info.inputs[pname],
                        };
                        let v = pr.ids[k];
                        let ty = self.ir.values[v].ty;
                        self.typed(ExprKind::Value(v), ty, span)
                    }
                    None => {
                        let circuit = info.circuit.to_string();
                        let outs: Vec<String> =
                            info.outputs.keys().map(|k| k.to_string()).collect();
                        let mut d = Diagnostic::error(
                            Code::UnknownPort,
                            format!("circuit `{circuit}` has no output `{}`", port.name.name),
                            port.name.span,
                        )
                        .with_label_text("no such port");
                        if let Some(h) = crate::suggest::hint(&port.name.name, "outputs", &outs) {
                            d = d.with_hint(h);
                        }
                        self.error(d);
                        self.poison(span)
                    }
                }
            }
        }
    }
}
