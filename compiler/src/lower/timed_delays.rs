//! Delay lines whose length is a duration (`delay h[20 ms] = x`, docs/language.md "Delay
//! lines"): the duration is a compile-time number, converted to whole steps of the instance's
//! `dt` (a node's own `dt` inside a sub-stepped node) once that is known. A duration that is
//! not a whole number of steps is an error naming the two nearest that are, never rounded
//! silently.

use spinal_grammar::{Code, Diagnostic, ast};

use super::frame::Frame;
use super::*;
use crate::ir::ExprKind;

impl<'a> Lowerer<'a> {
    /// The seconds a delay length written in `unit` stands for, if it is a compile-time
    /// number above zero (else the error is reported).
    pub(super) fn const_seconds(
        &mut self,
        fr: &mut Frame<'a>,
        e: &'a ast::Expr,
        unit: ast::TimeUnit,
    ) -> Option<f64> {
        let t = self.expr(fr, e);
        t.ty?;
        match self.ir.exprs[t.id].kind {
            ExprKind::Const(v) if t.ty == Some(Ty::Num) && v.is_finite() && v > 0.0 => {
                Some(v * unit.seconds())
            }
            ExprKind::Const(v) if t.ty == Some(Ty::Num) => {
                self.error(
                    Diagnostic::error(
                        Code::BadDelay,
                        format!(
                            "a delay line needs a duration above zero, found {v} {}",
                            unit.name()
                        ),
                        e.span,
                    )
                    .with_label_text("not a duration"),
                );
                None
            }
            _ => {
                self.error(
                    Diagnostic::error(
                        Code::NotConstant,
                        "a delay length must be known at compile time",
                        e.span,
                    )
                    .with_label_text("not a compile-time constant")
                    .with_hint("use literals and `const`s here"),
                );
                None
            }
        }
    }

    /// Sizes this instance's timed delay lines in steps of its `dt`.
    pub(super) fn resolve_timed_delays(&mut self, fr: &mut Frame<'a>) {
        let Some(dt) = self.rate_ctx.last().map(|c| c.dt_value) else {
            return;
        };
        for (id, seconds, span) in std::mem::take(&mut fr.timed_delays) {
            let steps = seconds / dt;
            let n = steps.round();
            let whole = (steps - n).abs() <= 1e-9 * n.max(1.0);
            if !whole || n < 1.0 {
                let ms = |k: f64| format!("{} ms", trim(k * dt * 1e3));
                // Short, unless the short form would not be whole steps again.
                let exact = |k: f64| {
                    let short = trim(k * dt * 1e3);
                    let back = short.parse::<f64>().unwrap_or(f64::NAN) * 1e-3 / dt;
                    if (back - k).abs() <= 1e-9 * k.max(1.0) {
                        format!("{short} ms")
                    } else {
                        format!("{} ms", k * dt * 1e3)
                    }
                };
                let (lo, hi) = (steps.floor().max(1.0), steps.ceil().max(1.0));
                let hint = if lo == hi {
                    format!("write `{}` or `[{lo}]` ({lo} step)", exact(lo))
                } else {
                    format!(
                        "write `{}` ({lo} steps) or `{}` ({hi} steps), or the steps themselves: `[{lo}]`, `[{hi}]`",
                        exact(lo),
                        exact(hi)
                    )
                };
                if !self
                    .diags
                    .iter()
                    .any(|d| d.code == Code::BadDelay && d.primary_span() == span)
                {
                    self.error(
                        Diagnostic::error(
                            Code::BadDelay,
                            format!(
                                "a delay of {} is {} steps of dt = {}; a delay line holds whole steps",
                                ms(steps),
                                trim(steps),
                                ms(1.0)
                            ),
                            span,
                        )
                        .with_label_text("not a whole number of steps")
                        .with_hint(hint),
                    );
                }
                // Sized as the nearest so that its reads are not reported as well.
                self.ir.delays[id].len = n.clamp(1.0, MAX_ARRAY_LEN as f64) as u32;
                continue;
            }
            if n > MAX_ARRAY_LEN as f64 {
                self.error(
                    Diagnostic::error(
                        Code::BadIndex,
                        format!(
                            "a delay length must be at most {MAX_ARRAY_LEN} steps, found {n} ({} s at dt = {dt} s)",
                            trim(seconds)
                        ),
                        span,
                    )
                    .with_label_text("too long"),
                );
                continue;
            }
            self.ir.delays[id].len = n as u32;
            self.ir.delays[id].seconds = Some(seconds);
        }
    }
}

/// A number as people write it: `21`, `6.67`, `0.5`.
fn trim(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}
