//! Events, timers, latches and signal derivatives: `rising(c)`, `falling(c)`, `latch(set,
//! reset)`, `since(c)`, `pulse(c, T)`, `deriv(x)`.
//!
//! Each is sugar over a hidden one-step delay line at the call site (`docs/language.md`,
//! "Events and timers"), so it has exactly the delay-line semantics every backend already
//! reproduces: the memory `m[1]` is the value the expression had one step earlier (sampled at
//! the start of that step, like any `delay`), and before the first step it is the stated
//! initial value. With `c` the condition in the context the call is evaluated in:
//!
//! | call | value | memory (init) |
//! |---|---|---|
//! | `rising(c)` | `c and not m[1]` | `c` (false) |
//! | `falling(c)` | `not c and m[1]` | `c` (false) |
//! | `latch(set, reset)` | `if set then true else if reset then false else m[1]` (set wins) | itself (false) |
//! | `since(c)` | `if c then 0 else m[1] + dt` (seconds; the run's start counts as an event) | itself (`-dt`) |
//! | `pulse(c, T)` | `n > 0` with `n = if rising(c) and m[1] <= 1 then N else max(m[1] - 1, 0)`, `N = max(1, round(T / dt))` steps; an edge while the pulse runs is ignored | `n` (0) |
//! | `deriv(x)` | `(x - m[1]) / dt`, and 0 on the first step | `x` (0), plus a "primed" flag |

use cranelift_entity::EntityRef;
use spinal_grammar::ast;
use spinal_grammar::{Code, Diagnostic, Span};

use super::{Lowerer, Typed};
use crate::ir::{self, BinaryOp, ExprId, ExprKind, Func, Ty, UnaryOp};
use crate::lower::frame::Frame;

/// The names `event_call` handles.
pub(super) const EVENT_FUNCTIONS: &[&str] =
    &["rising", "falling", "latch", "since", "pulse", "deriv"];

impl<'a> Lowerer<'a> {
    /// Lowers a call of an event function; `None` if `func` is not one.
    pub(super) fn event_call(
        &mut self,
        fr: &mut Frame<'a>,
        func: &ast::Ident,
        args: &'a [ast::Expr],
        span: Span,
    ) -> Option<Typed> {
        let name = func.name.as_str();
        let want: &[Ty] = match name {
            "rising" | "falling" | "since" => &[Ty::Bool],
            "latch" => &[Ty::Bool, Ty::Bool],
            "pulse" => &[Ty::Bool, Ty::Num],
            "deriv" => &[Ty::Num],
            _ => return None,
        };
        if args.len() != want.len() {
            let n = want.len();
            self.error(
                Diagnostic::error(
                    Code::Arity,
                    format!(
                        "`{name}` takes {n} argument{}, found {}",
                        if n == 1 { "" } else { "s" },
                        args.len()
                    ),
                    span,
                )
                .with_hint(usage(name)),
            );
            return Some(self.poison(span));
        }
        let mut ids = Vec::new();
        let mut ok = true;
        for (a, ty) in args.iter().zip(want) {
            let t = self.expr(fr, a);
            if t.ty.is_some() && t.ty != Some(*ty) {
                let what = if *ty == Ty::Bool {
                    "a condition"
                } else {
                    "a number"
                };
                self.error(
                    Diagnostic::error(
                        Code::TypeMismatch,
                        format!("an argument of `{name}` must be {what}"),
                        a.span,
                    )
                    .with_label_text(format!("not {what}"))
                    .with_hint(usage(name)),
                );
            }
            ok &= t.ty == Some(*ty);
            ids.push(t.id);
        }
        if !ok {
            return Some(self.poison(span));
        }
        // Every memory this call makes (its arguments' own calls were lowered above).
        let first_memory = self.ir.delays.len();
        let value = match name {
            "rising" | "falling" => {
                let c = ids[0];
                let m = self.memory(fr, name, span, c, 0.0, Ty::Bool);
                let (now, before) = if name == "rising" {
                    (c, self.not(m, span))
                } else {
                    (self.not(c, span), m)
                };
                self.op(BinaryOp::And, now, before, Ty::Bool, span)
            }
            "latch" => {
                let (set, reset) = (ids[0], ids[1]);
                let d = self.hidden_delay(fr, name, span, 0.0);
                let m = self.read(d, Ty::Bool, span);
                let f = self.constant(0.0, Ty::Bool, span);
                let t = self.constant(1.0, Ty::Bool, span);
                let held = self.select(reset, f, m, Ty::Bool, span);
                let now = self.select(set, t, held, Ty::Bool, span);
                self.ir.delays[d].source = now;
                Typed {
                    id: now,
                    ty: Some(Ty::Bool),
                }
            }
            "since" => {
                // The memory starts at -dt, so that `since(c)` is 0 at the run's start.
                let c = ids[0];
                let dt0 = self.dt(span);
                let init = self.push(
                    ExprKind::Unary {
                        op: UnaryOp::Neg,
                        arg: dt0,
                    },
                    Ty::Num,
                    span,
                );
                let d = self.hidden_delay_from(fr, name, span, init);
                let m = self.read(d, Ty::Num, span);
                let dt = self.dt(span);
                let later = self.op(BinaryOp::Add, m, dt, Ty::Num, span).id;
                let zero = self.constant(0.0, Ty::Num, span);
                let now = self.select(c, zero, later, Ty::Num, span);
                self.ir.delays[d].source = now;
                // Seconds, for the unit check (`check::units`).
                let id = self.in_seconds(fr, "since", now, span);
                Typed {
                    id,
                    ty: Some(Ty::Num),
                }
            }
            "pulse" => {
                let (c, len) = (ids[0], ids[1]);
                if !self.ir.exprs[len].is_static {
                    self.error(
                        Diagnostic::error(
                            Code::NotStatic,
                            "a pulse length must be built from constants and parameters",
                            args[1].span,
                        )
                        .with_label_text("changes during the run")
                        .with_hint(usage(name)),
                    );
                    return Some(self.poison(span));
                }
                // N = max(1, round(T / dt)) steps; T is a duration (checked in seconds: the
                // hidden value). N reads T itself, not the value, so that it stays static
                // (a value's read is not) and is computed once per parameter change.
                self.in_seconds(fr, "pulse length", len, args[1].span);
                let dt = self.dt(span);
                let ratio = self.op(BinaryOp::Div, len, dt, Ty::Num, span).id;
                let rounded = self.call1(Func::Round, ratio, span);
                let one = self.constant(1.0, Ty::Num, span);
                let steps = self.call2(Func::Max, one, rounded, span);
                let edge = {
                    let m = self.memory(fr, "pulse edge", span, c, 0.0, Ty::Bool);
                    let not_before = self.not(m, span);
                    self.op(BinaryOp::And, c, not_before, Ty::Bool, span).id
                };
                let d = self.hidden_delay(fr, name, span, 0.0);
                let left = self.read(d, Ty::Num, span);
                // Idle when the count would reach 0 now: an edge on the step right after a
                // pulse ends starts a new one.
                let one = self.constant(1.0, Ty::Num, span);
                let idle = self.op(BinaryOp::Le, left, one, Ty::Bool, span).id;
                let start = self.op(BinaryOp::And, edge, idle, Ty::Bool, span).id;
                let one = self.constant(1.0, Ty::Num, span);
                let less = self.op(BinaryOp::Sub, left, one, Ty::Num, span).id;
                let zero = self.constant(0.0, Ty::Num, span);
                let counted = self.call2(Func::Max, less, zero, span);
                let n = self.select(start, steps, counted, Ty::Num, span);
                self.ir.delays[d].source = n;
                let zero = self.constant(0.0, Ty::Num, span);
                self.op(BinaryOp::Gt, n, zero, Ty::Bool, span)
            }
            _ => {
                // deriv(x): 0 on the first step, then the backward difference.
                let x = ids[0];
                let m = self.memory(fr, name, span, x, 0.0, Ty::Num);
                let one = self.constant(1.0, Ty::Num, span);
                let primed = self.memory(fr, "deriv primed", span, one, 0.0, Ty::Num);
                let diff = self.op(BinaryOp::Sub, x, m, Ty::Num, span).id;
                let dt = self.dt(span);
                let slope = self.op(BinaryOp::Div, diff, dt, Ty::Num, span).id;
                let zero = self.constant(0.0, Ty::Num, span);
                let first = self.op(BinaryOp::Gt, primed, zero, Ty::Bool, span).id;
                let zero = self.constant(0.0, Ty::Num, span);
                let v = self.select(first, slope, zero, Ty::Num, span);
                Typed {
                    id: v,
                    ty: Some(Ty::Num),
                }
            }
        };
        for d in first_memory..self.ir.delays.len() {
            self.ir.delays[ir::DelayId::new(d)].call = Some(first_memory as u32);
        }
        Some(value)
    }

    /// A one-step delay line named after the call site (its path shows in reports).
    fn hidden_delay(&mut self, fr: &Frame<'a>, what: &str, span: Span, init: f64) -> ir::DelayId {
        let init = self.constant(init, Ty::Num, span);
        self.hidden_delay_from(fr, what, span, init)
    }

    /// [`Self::hidden_delay`] with a static initial value.
    fn hidden_delay_from(
        &mut self,
        fr: &Frame<'a>,
        what: &str,
        span: Span,
        init: ExprId,
    ) -> ir::DelayId {
        // Unique even when a `for` loop lowers the same call several times.
        let n = self.ir.delays.len();
        self.ir.delays.push(ir::Delay {
            path: format!("{}{what}@{}#{n}", fr.prefix, span.start),
            len: 1,
            source: init,
            init,
            span,
            edge: None,
            call: None,
            in_outputs: false,
            seconds: None,
        })
    }

    /// The value of `source` one step earlier (`init` before the first step).
    fn memory(
        &mut self,
        fr: &Frame<'a>,
        what: &str,
        span: Span,
        source: ExprId,
        init: f64,
        ty: Ty,
    ) -> ExprId {
        let d = self.hidden_delay(fr, what, span, init);
        self.ir.delays[d].source = source;
        self.ir.delays[d].edge = Some(match what {
            "rising" => "rising",
            "falling" => "falling",
            "pulse edge" => "pulse",
            _ => "deriv",
        });
        self.read(d, ty, span)
    }

    fn read(&mut self, delay: ir::DelayId, ty: Ty, span: Span) -> ExprId {
        let index = self.constant(1.0, Ty::Num, span);
        self.push(ExprKind::DelayRead { delay, index }, ty, span)
    }

    fn constant(&mut self, v: f64, ty: Ty, span: Span) -> ExprId {
        self.push(ExprKind::Const(v), ty, span)
    }

    /// `e` through a hidden value declared in seconds: the unit check sees a duration there
    /// (a `since` result is in s; a pulse length must be).
    fn in_seconds(&mut self, fr: &Frame<'a>, what: &str, e: ExprId, span: Span) -> ExprId {
        // Named after the call site only: a node array's copied instances rename it by prefix.
        let v = self.ir.values.push(ir::Value {
            path: format!("{}{what}@{}", fr.prefix, span.start),
            ty: Ty::Num,
            kind: ir::ValueKind::Let,
            expr: Some(e),
            span,
            unit: Some("s".into()),
        });
        self.push(ExprKind::Value(v), Ty::Num, span)
    }

    fn dt(&mut self, span: Span) -> ExprId {
        let p = self.dt_param_here();
        self.push(ExprKind::Param(p), Ty::Num, span)
    }

    fn not(&mut self, a: ExprId, span: Span) -> ExprId {
        self.push(
            ExprKind::Unary {
                op: UnaryOp::Not,
                arg: a,
            },
            Ty::Bool,
            span,
        )
    }

    pub(super) fn op(
        &mut self,
        op: BinaryOp,
        lhs: ExprId,
        rhs: ExprId,
        ty: Ty,
        span: Span,
    ) -> Typed {
        Typed {
            id: self.push(ExprKind::Binary { op, lhs, rhs }, ty, span),
            ty: Some(ty),
        }
    }

    pub(super) fn select(
        &mut self,
        cond: ExprId,
        then: ExprId,
        else_: ExprId,
        ty: Ty,
        span: Span,
    ) -> ExprId {
        self.push(ExprKind::Select { cond, then, else_ }, ty, span)
    }

    fn call1(&mut self, func: Func, arg: ExprId, span: Span) -> ExprId {
        self.push(ExprKind::Call1 { func, arg }, Ty::Num, span)
    }

    fn call2(&mut self, func: Func, a: ExprId, b: ExprId, span: Span) -> ExprId {
        self.push(ExprKind::Call2 { func, a, b }, Ty::Num, span)
    }
}

fn usage(name: &str) -> String {
    match name {
        "rising" | "falling" => format!("`{name}(c)` takes a condition, e.g. `{name}(force > 1.5)`"),
        "latch" => "`latch(set, reset)` takes two conditions; `set` wins when both hold".into(),
        "since" => "`since(c)` takes a condition and gives the seconds since it was last true".into(),
        "pulse" => "`pulse(c, T)`: a one-shot of T seconds (a constant or parameter) started by a rising edge of the condition c".into(),
        _ => "`deriv(x)` takes a number and gives its backward difference per second".into(),
    }
}
