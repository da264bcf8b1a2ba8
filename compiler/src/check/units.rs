//! Units checked at compile time (`docs/language.md`, "Units"). Units come from declarations:
//! ports (`{ unit "rad" }`), and parameters, states and `let`s with the same attribute; `dt` and
//! `t` are seconds. They propagate through expressions; a mismatch is a diagnostic naming both
//! units. Anything without a declared unit is *unknown* and never causes an error, so circuits
//! without units stay valid; `t` and `dt` are seconds only where `d(x)/dt` divides by them.
//!
//! Rules: `+ - %`, comparisons, `min max clamp` and the branches of `if` need equal units (same
//! dimensions and scale: `deg + rad` is an error); `*` and `/` combine them; a number literal is
//! a pure number in `*` and `/` and takes the other side's unit in `+`; an operand of unknown
//! unit makes a product unknown (gradual checking: only what is declared is checked), but a sum
//! with one known term is in that unit, so a unitless term cannot hide a mismatch of the others;
//! a division by `dt` is per second (`deriv(x)`); `since(c)` is in seconds and the length of
//! `pulse(c, T)` must be (both are declared so by lowering); `tanh exp
//! log sigmoid sin cos` take pure numbers (radians count as pure numbers) and give a pure number
//! that, like a literal, a declaration may give a unit; `sqrt` halves exponents;
//! `x ^ n` with a constant integer `n` raises them. `x(t+1) = f` needs `f` in the unit of `x`,
//! `c * d(x)/dt = f` needs `f` in the unit of `c * x / s`. A declared unit on a `let`, an output
//! or a node input is an assertion: it must match what the expression computes. A literal
//! factor hides the scale (only the dimensions are then checked), which is how a conversion is
//! written: `let theta = hip_deg * pi / 180 { unit "rad" }` passes, `let theta = hip_deg
//! { unit "rad" }` does not.

use spinal_grammar::{Code, Diagnostic, Span};

use crate::ir::{
    BinaryOp, EntityRef, ExprId, ExprKind, FlatCircuit, Func, UnaryOp, UpdateKind, ValueId,
};
use crate::units::Unit;

/// An interned unit: its index in [`Table::units`]. Equal ids are equal units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Id(u32);

/// What is known of an expression's unit.
#[derive(Clone, Copy, Debug)]
enum U {
    /// No unit declared anywhere below: never an error.
    Unknown,
    /// A number literal: a pure number in products, the other side's unit in sums.
    Literal,
    Known(Id),
    /// Known dimensions times a literal factor (`hip_deg * pi / 180`): the scale is not known,
    /// so only the dimensions are checked, and a declaration may fix the scale.
    Scaled(Id),
}

impl U {
    /// The unit and whether its scale is known.
    fn unit(self) -> Option<(Id, bool)> {
        match self {
            U::Known(u) => Some((u, true)),
            U::Scaled(u) => Some((u, false)),
            _ => None,
        }
    }

    /// The same kind of unit (known or scaled) of another id.
    fn with(self, id: Id) -> U {
        match self {
            U::Scaled(_) => U::Scaled(id),
            _ => U::Known(id),
        }
    }
}

/// An operation on units, memoised by its operands' ids.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Op {
    Mul,
    Div,
    Pow(i32),
    Sqrt,
}

/// Every unit the check meets, once each: a large circuit repeats a few units many times, so
/// the check computes with ids and each product or quotient of two ids is computed once.
struct Table {
    units: Vec<Unit>,
    ids: rustc_hash::FxHashMap<(Vec<(String, i32)>, u64), Id>,
    ops: rustc_hash::FxHashMap<(Id, Id, Op), Option<Id>>,
    one: Id,
    seconds: Id,
}

impl Table {
    fn new() -> Table {
        let mut t = Table {
            units: Vec::new(),
            ids: Default::default(),
            ops: Default::default(),
            one: Id(0),
            seconds: Id(0),
        };
        t.one = t.intern(Unit::one());
        t.seconds = t.intern(Unit::seconds());
        t
    }

    fn intern(&mut self, u: Unit) -> Id {
        let key = (
            u.dims.iter().map(|(d, e)| (d.clone(), *e)).collect(),
            u.scale.to_bits(),
        );
        if let Some(&id) = self.ids.get(&key) {
            return id;
        }
        let id = Id(self.units.len() as u32);
        self.units.push(u);
        self.ids.insert(key, id);
        id
    }

    fn get(&self, id: Id) -> &Unit {
        &self.units[id.0 as usize]
    }

    /// `a op b` (`b` unused by `Pow` and `Sqrt`); `None`: a square root of odd exponents.
    fn op(&mut self, a: Id, b: Id, op: Op) -> Option<Id> {
        if let Some(&r) = self.ops.get(&(a, b, op)) {
            return r;
        }
        let (x, y) = (self.get(a), self.get(b));
        let r = match op {
            Op::Mul => Some(x.mul(y)),
            Op::Div => Some(x.div(y)),
            Op::Pow(n) => Some(x.powi(n)),
            Op::Sqrt => x.sqrt(),
        };
        let r = r.map(|u| self.intern(u));
        self.ops.insert((a, b, op), r);
        r
    }

    /// Whether two units may meet in a sum: same dimensions, and the same scale when both are
    /// known.
    fn compatible(&self, a: (Id, bool), b: (Id, bool)) -> bool {
        if a.0 == b.0 {
            return true;
        }
        let (x, y) = (self.get(a.0), self.get(b.0));
        if a.1 && b.1 {
            x.same(y)
        } else {
            x.same_dimension(y)
        }
    }
}

struct Units<'c> {
    ir: &'c FlatCircuit,
    memo: Vec<Option<U>>,
    value_memo: Vec<Option<U>>,
    /// The unit of each delay line's source, once known (a read before that is unknown).
    delay_memo: Vec<Option<U>>,
    /// Report mismatches (only in the final round).
    report: bool,
    diags: Vec<Diagnostic>,
    table: Table,
    /// Declared units by their text, parsed once (a node array repeats the same few).
    parsed: rustc_hash::FxHashMap<String, U>,
    /// The stack of [`Self::expr`], kept between calls.
    stack: Vec<(ExprId, bool)>,
}

impl Units<'_> {
    /// The unit a declaration's text gives, parsing each distinct text once (unknown when
    /// absent or not a unit: the parser reported that).
    fn declared(&mut self, text: &Option<String>) -> U {
        let Some(t) = text else {
            return U::Unknown;
        };
        if let Some(u) = self.parsed.get(t) {
            return *u;
        }
        let u = match Unit::parse(t) {
            Ok(u) => U::Known(self.table.intern(u)),
            Err(_) => U::Unknown,
        };
        self.parsed.insert(t.clone(), u);
        u
    }

    fn mismatch(&mut self, span: Span, what: &str, parts: &[(Span, &Unit)]) {
        if !self.report {
            return;
        }
        let names: Vec<String> = parts.iter().map(|(_, u)| format!("`{u}`")).collect();
        let mut d = Diagnostic::error(
            Code::UnitMismatch,
            format!("unit mismatch: {what} {}", names.join(" and ")),
            span,
        )
        .with_label_text("units differ");
        for (s, u) in parts {
            if *s != span {
                d = d.with_secondary(*s, format!("in `{u}`"));
            }
        }
        if parts.len() == 2 && parts[0].1.same_dimension(parts[1].1) {
            d = d.with_hint("the same quantity in another scale: convert one side (e.g. `* pi / 180` for degrees) and declare the unit of the result");
        }
        if !self
            .diags
            .iter()
            .any(|x| x.primary_span() == d.primary_span())
        {
            self.diags.push(d);
        }
    }

    /// Computes the unit of value `v` (its operands' values must be done: `value_order`).
    fn value(&mut self, v: ValueId) -> U {
        let val = &self.ir.values[v];
        let decl = self.declared(&val.unit);
        let inferred = match val.expr {
            Some(e) => self.expr(e),
            None => U::Unknown,
        };
        let result = match (decl, inferred.unit()) {
            (U::Known(d), Some((i, scale_known))) => {
                if !self.table.compatible((d, true), (i, scale_known)) {
                    let e = val.expr.map_or(val.span, |e| self.ir.exprs[e].span);
                    let (d, i) = (self.table.get(d).clone(), self.table.get(i).clone());
                    // A hidden value of lowering (`pulse length@…`, `since@…`) says what it is.
                    let what = match val.path.split_once('@') {
                        Some((head, _)) => {
                            let name = head.rsplit('.').next().unwrap_or(head);
                            format!("a {name} is in `{d}`; this computes")
                        }
                        None => format!("`{}` is declared in `{d}` but computes", val.path),
                    };
                    self.mismatch(e, &what, &[(e, &i)]);
                }
                decl
            }
            (U::Known(_), _) => decl,
            _ => inferred,
        };
        self.value_memo[v.index()] = Some(result);
        result
    }

    /// The unit of an already evaluated expression.
    fn get(&self, e: ExprId) -> U {
        self.memo[e.index()].unwrap_or(U::Unknown)
    }

    /// Evaluates the tree at `root` bottom-up with an explicit stack (trees are deep; values and
    /// delay lines are leaves, looked up in their memos).
    fn expr(&mut self, root: ExprId) -> U {
        if self.memo[root.index()].is_some() {
            return self.get(root);
        }
        let mut stack = std::mem::take(&mut self.stack);
        stack.clear();
        stack.push((root, false));
        while let Some((e, expanded)) = stack.pop() {
            if self.memo[e.index()].is_some() {
                continue;
            }
            if expanded {
                let u = self.compute(e);
                self.memo[e.index()] = Some(u);
            } else {
                stack.push((e, true));
                for op in self.ir.operands(e) {
                    if self.memo[op.index()].is_some() {
                        continue;
                    }
                    // A leaf is computed at once (half of a tree's nodes): no round trip
                    // through the stack.
                    if self.ir.operands(op).next().is_none() {
                        let u = self.compute(op);
                        self.memo[op.index()] = Some(u);
                    } else {
                        stack.push((op, false));
                    }
                }
            }
        }
        self.stack = stack;
        self.get(root)
    }

    /// Units of a sum-like operation (two or three operands): all known ones must agree.
    fn same(&mut self, e: ExprId, what: &str, ops: &[ExprId]) -> U {
        // No allocation on the common path: this runs for every sum of a large circuit.
        let mut units = [U::Literal, U::Literal, U::Literal];
        for (slot, &o) in units.iter_mut().zip(ops) {
            *slot = self.get(o);
        }
        let units = &units[..ops.len().min(3)];
        let mut clash = false;
        for i in 0..units.len() {
            for j in i + 1..units.len() {
                if let (Some(a), Some(b)) = (units[i].unit(), units[j].unit())
                    && !self.table.compatible(a, b)
                {
                    clash = true;
                }
            }
        }
        if clash {
            let span = self.ir.exprs[e].span;
            let owned: Vec<(Span, Unit)> = ops
                .iter()
                .zip(units)
                .filter_map(|(&o, u)| {
                    u.unit()
                        .map(|(id, _)| (self.ir.exprs[o].span, self.table.get(id).clone()))
                })
                .collect();
            let parts: Vec<(Span, &Unit)> = owned.iter().map(|(s, u)| (*s, u)).collect();
            self.mismatch(span, what, &parts);
            return U::Unknown;
        }
        // Gradual, but one unitless term does not hide the others: a sum with a known term is
        // in that unit (its unknown terms must be too, or the sum is wrong), so `a_N + u -
        // b_rad` is an error. Only when nothing is known is the result unknown; literals take
        // the unit of the others.
        if units.iter().all(|u| matches!(u, U::Unknown | U::Literal))
            && units.iter().any(|u| matches!(u, U::Unknown))
        {
            return U::Unknown;
        }
        let first_known = units.iter().find(|u| matches!(u, U::Known(_)));
        let first_any = units
            .iter()
            .find(|u| matches!(u, U::Known(_) | U::Scaled(_)));
        match first_known.or(first_any) {
            Some(u) => *u,
            None => U::Literal,
        }
    }

    fn product(&mut self, a: ExprId, b: ExprId, divide: bool) -> U {
        let (x, y) = (self.get(a), self.get(b));
        if matches!(x, U::Unknown) || matches!(y, U::Unknown) {
            return U::Unknown;
        }
        if matches!(x, U::Literal) && matches!(y, U::Literal) {
            return U::Literal;
        }
        // A literal factor keeps the dimensions but hides the scale (no new unit to build).
        match (x, y, divide) {
            (U::Literal, U::Known(u) | U::Scaled(u), false)
            | (U::Known(u) | U::Scaled(u), U::Literal, _) => return U::Scaled(u),
            _ => {}
        }
        let literal = matches!(x, U::Literal) || matches!(y, U::Literal);
        let scale_known = !literal && x.unit().is_none_or(|u| u.1) && y.unit().is_none_or(|u| u.1);
        let one = self.table.one;
        let xu = x.unit().map_or(one, |u| u.0);
        let yu = y.unit().map_or(one, |u| u.0);
        let op = if divide { Op::Div } else { Op::Mul };
        let u = self
            .table
            .op(xu, yu, op)
            .expect("a product always has a unit");
        if scale_known {
            U::Known(u)
        } else {
            U::Scaled(u)
        }
    }

    fn number_arg(&mut self, e: ExprId, arg: ExprId, func: &str) -> U {
        if let Some((id, _)) = self.get(arg).unit()
            && let u = self.table.get(id)
            && !u.is_number()
            // A pure number times a literal (`knee_deg * pi / 180`) has an unknown scale: accepted.
            && (!u.same_dimension(&Unit::one()) || matches!(self.get(arg), U::Known(_)))
        {
            let u = u.clone();
            let span = self.ir.exprs[e].span;
            let arg_span = self.ir.exprs[arg].span;
            self.mismatch(
                span,
                &format!("`{func}` takes a pure number (or radians), not"),
                &[(arg_span, &u)],
            );
        }
        // A pure number, which (like a literal) a declaration may give a unit: a neuron's
        // `tanh` output drives a voltage port.
        U::Literal
    }

    fn compute(&mut self, e: ExprId) -> U {
        let ir = self.ir;
        match ir.exprs[e].kind {
            ExprKind::Const(_) => U::Literal,
            // `dt` and `t` are seconds only in `d(x)/dt` (below): as values they stay unknown,
            // so that `sin(2 * pi * t)` in a circuit without units stays valid.
            ExprKind::Param(p) if p == ir.dt_param() => U::Unknown,
            ExprKind::Param(p) => self.declared(&ir.params[p].unit),
            ExprKind::Input(i) => self.declared(&ir.inputs[i].meta.unit),
            ExprKind::State(s) => self.declared(&ir.states[s].unit),
            ExprKind::Value(v) => self.value_memo[v.index()].unwrap_or(U::Unknown),
            ExprKind::Time => U::Unknown,
            ExprKind::DelayRead { delay, .. } => {
                self.delay_memo[delay.index()].unwrap_or(U::Unknown)
            }
            ExprKind::Unary {
                op: UnaryOp::Neg,
                arg,
            } => self.get(arg),
            ExprKind::Unary { .. } => U::Unknown,
            ExprKind::Binary { op, lhs, rhs } => match op {
                BinaryOp::Add => self.same(e, "cannot add", &[lhs, rhs]),
                BinaryOp::Sub => self.same(e, "cannot subtract", &[lhs, rhs]),
                BinaryOp::Rem => self.same(e, "`%` needs one unit, not", &[lhs, rhs]),
                BinaryOp::Mul => self.product(lhs, rhs, false),
                // Dividing by `dt` is a rate: seconds (`deriv(x)` is `(x - x_before) / dt`, in
                // the unit of x per second).
                BinaryOp::Div
                    if matches!(ir.exprs[rhs].kind, ExprKind::Param(p)
                        if p == ir.dt_param() || ir.rates.iter().any(|r| r.dt == p)) =>
                {
                    match self.get(lhs) {
                        x @ (U::Known(u) | U::Scaled(u)) => {
                            let s = self.table.seconds;
                            x.with(self.table.op(u, s, Op::Div).expect("a quotient has a unit"))
                        }
                        // `2 / dt` in a circuit without units stays unknown (gradual).
                        U::Literal | U::Unknown => U::Unknown,
                    }
                }
                BinaryOp::Div => self.product(lhs, rhs, true),
                BinaryOp::Eq
                | BinaryOp::Ne
                | BinaryOp::Lt
                | BinaryOp::Le
                | BinaryOp::Gt
                | BinaryOp::Ge => {
                    self.same(e, "cannot compare", &[lhs, rhs]);
                    U::Unknown
                }
                BinaryOp::And | BinaryOp::Or | BinaryOp::Pow => U::Unknown,
            },
            ExprKind::Call1 { func, arg } => match func {
                Func::Abs | Func::Floor | Func::Ceil | Func::Round => self.get(arg),
                Func::Sqrt => match self.get(arg) {
                    U::Scaled(u) => self.table.op(u, u, Op::Sqrt).map_or(U::Unknown, U::Scaled),
                    U::Known(u) => match self.table.op(u, u, Op::Sqrt) {
                        Some(r) => U::Known(r),
                        None => {
                            let span = ir.exprs[e].span;
                            let u = self.table.get(u).clone();
                            self.mismatch(
                                span,
                                "`sqrt` needs even exponents, not",
                                &[(ir.exprs[arg].span, &u)],
                            );
                            U::Unknown
                        }
                    },
                    other => other,
                },
                // A sign is a pure number whatever the unit of its argument.
                Func::Sign => U::Literal,
                other => self.number_arg(e, arg, other.name()),
            },
            ExprKind::Call2 { func, a, b } => match func {
                // An angle (a pure number, or radians by declaration) of two lengths of one unit.
                // A standard normal sample: a pure number.
                Func::Gauss => U::Literal,
                Func::Atan2 => {
                    self.same(e, "`atan2` needs one unit for y and x, not", &[a, b]);
                    U::Literal
                }
                Func::Min | Func::Max => self.same(
                    e,
                    &format!("`{}` needs one unit, not", func.name()),
                    &[a, b],
                ),
                _ => match (self.get(a), ir.exprs[b].kind) {
                    (x @ (U::Known(u) | U::Scaled(u)), ExprKind::Const(n))
                        if n.fract() == 0.0 && n.abs() <= 64.0 =>
                    {
                        x.with(
                            self.table
                                .op(u, u, Op::Pow(n as i32))
                                .expect("a power has a unit"),
                        )
                    }
                    (U::Known(u) | U::Scaled(u), _) if !self.table.get(u).is_number() => U::Unknown,
                    (x, _) => x,
                },
            },
            ExprKind::Clamp { x, lo, hi } => {
                self.same(e, "`clamp` needs one unit, not", &[x, lo, hi])
            }
            ExprKind::Select { then, else_, .. } => self.same(
                e,
                "the branches of `if` have different units:",
                &[then, else_],
            ),
        }
    }

    fn updates(&mut self) {
        let ir = self.ir;
        for (_, st) in ir.states.iter() {
            let (Some(up), U::Known(x)) = (&st.update, self.declared(&st.unit)) else {
                continue;
            };
            let want = match up.kind {
                UpdateKind::Next => x,
                UpdateKind::Ode { coef } => {
                    let c = match coef.map(|c| self.get(c)) {
                        None | Some(U::Literal) => self.table.one,
                        Some(U::Known(c)) => c,
                        Some(U::Scaled(_) | U::Unknown) => continue,
                    };
                    let cx = self.table.op(c, x, Op::Mul).expect("a product has a unit");
                    let s = self.table.seconds;
                    self.table
                        .op(cx, s, Op::Div)
                        .expect("a quotient has a unit")
                }
            };
            if let Some(r) = up.reset
                && let Some((got, scale_known)) = self.get(r.value).unit()
                && !self.table.compatible((x, true), (got, scale_known))
            {
                let (x, got) = (self.table.get(x).clone(), self.table.get(got).clone());
                let span = ir.exprs[r.value].span;
                let what = format!("`{}` is in `{x}`; its reset sets", st.path);
                self.mismatch(span, &what, &[(span, &got)]);
            }
            let rhs = self.get(up.rhs);
            if let Some((got, scale_known)) = rhs.unit()
                && !self.table.compatible((want, true), (got, scale_known))
            {
                let (x, want) = (self.table.get(x).clone(), self.table.get(want).clone());
                let got = self.table.get(got).clone();
                let span = ir.exprs[up.rhs].span;
                let what = match up.kind {
                    UpdateKind::Next => format!("`{}` is in `{x}`; its update computes", st.path),
                    UpdateKind::Ode { .. } => {
                        format!(
                            "the equation of `{}` needs `{want}` on the right; it computes",
                            st.path
                        )
                    }
                };
                self.mismatch(span, &what, &[(span, &got)]);
            }
        }
    }
}

/// Checks the units of every expression, update, declared `let`, node input and output.
/// `value_order` lists every value after the values it reads.
pub(super) fn check(ir: &FlatCircuit, value_order: &[ValueId], diags: &mut Vec<Diagnostic>) {
    let mut u = Units {
        ir,
        memo: vec![None; ir.exprs.len()],
        value_memo: vec![None; ir.values.len()],
        delay_memo: vec![None; ir.delays.len()],
        report: false,
        diags: Vec::new(),
        table: Table::new(),
        parsed: rustc_hash::FxHashMap::default(),
        stack: Vec::new(),
    };
    // Round 1 learns the units of delay-line sources (reads of a delay are unknown until then);
    // round 2 checks everything with them. Without delay lines, round 1 would learn nothing.
    let first_round = if ir.delays.is_empty() { 1 } else { 0 };
    for round in first_round..2 {
        u.report = round == 1;
        u.memo.iter_mut().for_each(|m| *m = None);
        u.value_memo.iter_mut().for_each(|m| *m = None);
        for &v in value_order {
            u.value(v);
        }
        for (d, dl) in ir.delays.iter() {
            let unit = u.expr(dl.source);
            u.delay_memo[d.index()] = Some(unit);
        }
        for (_, st) in ir.states.iter() {
            if let Some(up) = &st.update {
                u.expr(up.rhs);
                if let UpdateKind::Ode { coef: Some(c) } = up.kind {
                    u.expr(c);
                }
                if let Some(r) = up.reset {
                    u.expr(r.cond);
                    u.expr(r.value);
                }
            }
        }
    }
    u.updates();
    diags.extend(u.diags);
}
