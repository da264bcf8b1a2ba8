//! Compile-time constants: `const` values, integer indices, lengths and ranges.

use spinal_grammar::ast;
use spinal_grammar::{Code, Diagnostic, Span};

use super::frame::{ConstState, Frame};
use super::*;
use crate::ir::{ExprKind, Ty};

impl<'a> Lowerer<'a> {
    pub(crate) fn expect_ty(&mut self, t: Typed, want: Ty, span: Span, what: &str) {
        if let Some(got) = t.ty
            && got != want
        {
            self.error(type_error(span, want, got, what));
        }
    }

    /// Compile-time evaluation of a constant (lazily, with cycle detection).
    pub(crate) fn const_value(&mut self, fr: &mut Frame<'a>, idx: usize) -> Option<(f64, Ty)> {
        match fr.consts[idx].state {
            ConstState::Done(v, t) => Some((v, t)),
            ConstState::Failed => None,
            ConstState::Busy => {
                let e = fr.consts[idx].expr;
                let name = fr.consts[idx].name.clone();
                self.error(
                    Diagnostic::error(
                        Code::NotConstant,
                        format!("constant `{name}` depends on itself"),
                        e.span,
                    )
                    .with_label_text("cyclic definition"),
                );
                fr.consts[idx].state = ConstState::Failed;
                None
            }
            ConstState::Pending => {
                fr.consts[idx].state = ConstState::Busy;
                let e = fr.consts[idx].expr;
                let t = self.expr(fr, e);
                if matches!(fr.consts[idx].state, ConstState::Failed) {
                    return None;
                }
                match (self.ir.exprs[t.id].kind, t.ty) {
                    (ExprKind::Const(v), Some(ty)) => {
                        fr.consts[idx].state = ConstState::Done(v, ty);
                        Some((v, ty))
                    }
                    (_, None) => {
                        fr.consts[idx].state = ConstState::Failed;
                        None
                    }
                    _ => {
                        self.error(
                            Diagnostic::error(
                                Code::NotConstant,
                                "a `const` must be computable at compile time",
                                e.span,
                            )
                            .with_label_text("depends on a parameter or a signal")
                            .with_hint("use `param` for values that may change between runs"),
                        );
                        fr.consts[idx].state = ConstState::Failed;
                        None
                    }
                }
            }
        }
    }

    /// A compile-time integer (loop bounds, indices, sizes).
    pub(crate) fn const_int(
        &mut self,
        fr: &mut Frame<'a>,
        e: &'a ast::Expr,
        what: &str,
    ) -> Option<i64> {
        self.const_int_or(
            fr,
            e,
            what,
            "use literals, `const`s and loop variables here",
        )
    }

    /// [`Self::const_int`] with the hint given when `e` is not known at compile time.
    pub(crate) fn const_int_or(
        &mut self,
        fr: &mut Frame<'a>,
        e: &'a ast::Expr,
        what: &str,
        hint: &str,
    ) -> Option<i64> {
        if let Some(v) = quick_number(fr, e)
            && v.fract() == 0.0
            && v.abs() <= 1e15
        {
            return Some(v as i64);
        }
        let t = self.expr(fr, e);
        t.ty?;
        match self.ir.exprs[t.id].kind {
            ExprKind::Const(v) if t.ty == Some(Ty::Num) && v.fract() == 0.0 && v.abs() <= 1e15 => {
                Some(v as i64)
            }
            ExprKind::Const(v) if t.ty == Some(Ty::Num) => {
                self.error(
                    Diagnostic::error(
                        Code::BadIndex,
                        format!("{what} must be an integer, found {v}"),
                        e.span,
                    )
                    .with_label_text("not an integer"),
                );
                None
            }
            _ => {
                self.error(
                    Diagnostic::error(
                        Code::NotConstant,
                        format!("{what} must be known at compile time"),
                        e.span,
                    )
                    .with_label_text("not a compile-time constant")
                    .with_hint(hint),
                );
                None
            }
        }
    }

    pub(super) fn const_len(
        &mut self,
        fr: &mut Frame<'a>,
        e: &'a ast::Expr,
        what: &str,
    ) -> Option<usize> {
        let n = self.const_int(fr, e, what)?;
        if !(0..=MAX_ARRAY_LEN).contains(&n) {
            self.error(
                Diagnostic::error(
                    Code::BadIndex,
                    format!("{what} must be between 0 and {MAX_ARRAY_LEN}, found {n}"),
                    e.span,
                )
                .with_label_text("out of range"),
            );
            return None;
        }
        Some(n as usize)
    }

    pub(crate) fn const_range(
        &mut self,
        fr: &mut Frame<'a>,
        r: &'a ast::Range,
    ) -> Option<(i64, i64)> {
        let lo = self.const_int(fr, &r.start, "a range start")?;
        let hi = self.const_int(fr, &r.end, "a range end")?;
        if hi - lo > MAX_ARRAY_LEN || hi < lo {
            self.error(
                Diagnostic::error(
                    Code::BadIndex,
                    format!("range {lo}..{hi} is empty-backwards or too long"),
                    r.span,
                )
                .with_label_text("bad range"),
            );
            return None;
        }
        Some((lo, hi))
    }

    /// A declaration range `i in 0..N` (must start at 0); returns N.
    pub(super) fn range0(&mut self, fr: &mut Frame<'a>, r: &'a ast::Range) -> Option<usize> {
        let (lo, hi) = self.const_range(fr, r)?;
        if lo != 0 {
            self.error(
                Diagnostic::error(
                    Code::BadIndex,
                    "array declarations are indexed from 0",
                    r.start.span,
                )
                .with_label_text("must be 0"),
            );
            return None;
        }
        Some(hi as usize)
    }

    pub(super) fn index_len(
        &mut self,
        fr: &mut Frame<'a>,
        idx: Option<&'a ast::IndexDim>,
    ) -> Option<Option<usize>> {
        match idx {
            None => Some(None),
            Some(ast::IndexDim::Size(e)) => self.const_len(fr, e, "an array size").map(Some),
            Some(ast::IndexDim::Named { range, .. }) => self.range0(fr, range).map(Some),
        }
    }

    /// The length of a port declaration: `None` for a scalar port, `Some(n)` for `[n]` or
    /// `[i in 0..n]`. A port array needs at least one element (`E0305`); it is then declared
    /// with one so that its uses raise no errors of their own.
    pub(super) fn port_len(
        &mut self,
        fr: &mut Frame<'a>,
        idx: Option<&'a ast::IndexDim>,
    ) -> Option<Option<usize>> {
        let len = self.index_len(fr, idx)?;
        if len == Some(0) {
            let span = match idx {
                Some(ast::IndexDim::Size(e)) => e.span,
                Some(ast::IndexDim::Named { range, .. }) => range.span,
                None => return Some(None),
            };
            self.error(
                Diagnostic::error(
                    Code::BadIndex,
                    "a port array needs at least one element",
                    span,
                )
                .with_label_text("no ports")
                .with_hint("`input x[N]` declares the N ports `x[0]` to `x[N-1]`"),
            );
            return Some(Some(1));
        }
        Some(len)
    }

    /// The element selected by `indices` on a 1-D (or scalar, `len == None`) symbol.
    pub(crate) fn element_index(
        &mut self,
        fr: &mut Frame<'a>,
        name: &ast::Ident,
        indices: &'a [ast::Expr],
        len: Option<usize>,
    ) -> Option<usize> {
        self.element_of(fr, &name.name, name.span, indices, len, None)
    }

    /// [`Self::element_index`] for a name shown as `shown` (e.g. `legs[i].torque`) at `span`;
    /// `port` says how a port array is used, for the error when its index is missing (each
    /// element is its own port, so a whole array is never one value).
    pub(crate) fn element_of(
        &mut self,
        fr: &mut Frame<'a>,
        shown: &str,
        span: Span,
        indices: &'a [ast::Expr],
        len: Option<usize>,
        port: Option<PortUse>,
    ) -> Option<usize> {
        match (len, indices) {
            (None, []) => Some(0),
            (None, [first, ..]) => {
                self.error(
                    Diagnostic::error(
                        Code::NotIndexable,
                        format!("`{shown}` is not an array"),
                        first.span,
                    )
                    .with_label_text("indexed here"),
                );
                None
            }
            (Some(n), []) => {
                let last = n.saturating_sub(1);
                let d = match port {
                    None => Diagnostic::error(
                        Code::NotIndexable,
                        format!("`{shown}` is an array of {n}; index it, e.g. `{shown}[0]`"),
                        span,
                    )
                    .with_label_text("missing index"),
                    Some(PortUse::Read(what)) => Diagnostic::error(
                        Code::NotIndexable,
                        format!(
                            "`{shown}` is an array of {n} {what}; one element is needed here, e.g. `{shown}[0]`"
                        ),
                        span,
                    )
                    .with_label_text("the whole array")
                    .with_hint(format!(
                        "each element is its own port, `{shown}[0]` to `{shown}[{last}]`; index it with a constant or a loop variable: `for i in 0..{n} {{ ... {shown}[i] ... }}`"
                    )),
                    Some(PortUse::Wire) => Diagnostic::error(
                        Code::NotIndexable,
                        format!(
                            "`{shown}` is an array of {n} inputs; wire one element at a time, e.g. `{shown}[0] = ...`"
                        ),
                        span,
                    )
                    .with_label_text("the whole array")
                    .with_hint(format!(
                        "`for i in 0..{n} {{ {shown}[i] = ... }}` wires every element"
                    )),
                };
                self.error(d);
                None
            }
            (Some(n), [i]) => {
                let k = match port {
                    None => self.const_int(fr, i, "an array index")?,
                    Some(_) => {
                        let hint = format!(
                            "each element of `{shown}` is its own port, chosen when the circuit is compiled: use a literal, a `const` or a loop variable; `sum(j in 0..{n}: if k == j then {shown}[j] else 0)` picks element `k` at run time"
                        );
                        self.const_int_or(fr, i, "an array index", &hint)?
                    }
                };
                if k < 0 || k as usize >= n {
                    self.error(
                        Diagnostic::error(
                            Code::BadIndex,
                            format!("index {k} is out of range for `{shown}` (length {n})"),
                            i.span,
                        )
                        .with_label_text(format!("valid indices are 0..{}", n.saturating_sub(1))),
                    );
                    return None;
                }
                Some(k as usize)
            }
            (Some(_), [_, extra, ..]) => {
                self.error(
                    Diagnostic::error(
                        Code::NotIndexable,
                        format!("`{shown}` has one dimension"),
                        extra.span,
                    )
                    .with_label_text("extra index"),
                );
                None
            }
        }
    }
}

/// How a port array is used where an element index is missing.
#[derive(Clone, Copy)]
pub(crate) enum PortUse {
    /// Read as a value; the text says what the elements are (`inputs`, `outputs`, `ports`).
    Read(&'static str),
    /// The target of a wiring.
    Wire,
}

/// The value of `e` when it is built only from numbers, loop variables, constants already
/// evaluated and `+ - * / %` or `-` of them (an index such as `(i + N - 1) % N`): computed by the
/// [`crate::ops`] functions folding uses, so it is the value lowering would fold to, without
/// lowering anything into the IR. `None` for anything else, which is lowered as usual (and
/// reports what is wrong).
fn quick_number(fr: &Frame<'_>, e: &ast::Expr) -> Option<f64> {
    use ast::ExprKind as A;
    match &e.kind {
        A::Number(v) => Some(*v),
        A::Path(p) if p.segments.len() == 1 && p.segments[0].indices.is_empty() => {
            let name = p.segments[0].name.name.as_str();
            if let Some(v) = fr.loop_var(name) {
                return Some(v);
            }
            match fr.syms.get(name).map(|s| &s.0) {
                Some(Sym::Const(i)) => match fr.consts[*i].state {
                    ConstState::Done(v, Ty::Num) => Some(v),
                    _ => None,
                },
                _ => None,
            }
        }
        A::Unary {
            op: ast::UnaryOp::Neg,
            operand,
        } => Some(crate::ops::unary(
            crate::ir::UnaryOp::Neg,
            quick_number(fr, operand)?,
        )),
        A::Binary { op, lhs, rhs } => {
            let op = match op {
                ast::BinaryOp::Add => crate::ir::BinaryOp::Add,
                ast::BinaryOp::Sub => crate::ir::BinaryOp::Sub,
                ast::BinaryOp::Mul => crate::ir::BinaryOp::Mul,
                ast::BinaryOp::Div => crate::ir::BinaryOp::Div,
                ast::BinaryOp::Rem => crate::ir::BinaryOp::Rem,
                _ => return None,
            };
            let (a, b) = (quick_number(fr, lhs)?, quick_number(fr, rhs)?);
            Some(crate::ops::binary(op, a, b))
        }
        _ => None,
    }
}

/// A path segment as written, for messages: `legs[i]`, `legs[2]`, `legs[..]` (other indices).
pub(super) fn written(seg: &ast::Segment) -> String {
    let mut s = seg.name.name.clone();
    for ix in &seg.indices {
        match &ix.kind {
            ast::ExprKind::Number(v) => s.push_str(&format!("[{v}]")),
            ast::ExprKind::Path(p) if p.segments.len() == 1 && p.segments[0].indices.is_empty() => {
                s.push_str(&format!("[{}]", p.segments[0].name.name))
            }
            _ => s.push_str("[..]"),
        }
    }
    s
}
