//! `spinal fmt`'s layout of a test block's settings (`steps`, `expect`, `snapshot`,
//! `tolerance`, `inputs`).

use super::Printer;
use super::doc::{Doc, cat, text};
use crate::ast::{self, TestSetting};

impl Printer<'_> {
    pub(super) fn setting(&self, s: &TestSetting) -> (usize, usize, Doc) {
        let expr_range = |e: &ast::Expr| (e.span.start as usize, e.span.end as usize);
        match s {
            TestSetting::Steps(e) => {
                let (a, b) = expr_range(e);
                (a, b, cat(vec![text("steps = "), self.expr(e, 0)]))
            }
            TestSetting::Expect {
                measure,
                event,
                signals,
                from,
                to,
                at,
                range,
                range_units,
                equals,
                span,
            } => {
                let sig = signals
                    .iter()
                    .map(|s| s.name.clone())
                    .collect::<Vec<_>>()
                    .join(", ");
                let arg = match event {
                    Some(ev) => format!("{}({sig})", ev.name),
                    None => sig,
                };
                let mut v = vec![text(format!("expect {}({arg})", measure.name))];
                if let Some(a) = at {
                    v.extend([text(" at "), self.expr(a, 0)]);
                }
                if let Some(f) = from {
                    v.extend([text(" from "), self.expr(f, 0)]);
                }
                if let Some(t) = to {
                    v.extend([text(" to "), self.expr(t, 0)]);
                }
                let unit =
                    |u: &Option<ast::Ident>| text(u.as_ref().map_or("", |u| u.name.as_str()));
                if let Some(r) = range {
                    v.extend([
                        text(" in "),
                        self.expr(&r.start, 6),
                        unit(&range_units[0]),
                        text(".."),
                        self.expr(&r.end, 6),
                        unit(&range_units[1]),
                    ]);
                }
                if let Some(eq) = equals {
                    v.push(text(" == "));
                    if let Some((m, sigs)) = &eq.other {
                        let sigs: Vec<&str> = sigs.iter().map(|s| s.name.as_str()).collect();
                        v.push(text(format!("{}({})", m.name, sigs.join(", "))));
                    }
                    if let Some((e, u)) = &eq.value {
                        v.extend([self.expr(e, 6), unit(u)]);
                    }
                    v.extend([text(" within "), self.expr(&eq.within, 6)]);
                    if eq.percent {
                        v.push(text("%"));
                    }
                }
                (span.start as usize, span.end as usize, cat(v))
            }
            TestSetting::Snapshot(every, span) => {
                let d = match every {
                    Some(e) => cat(vec![text("snapshot every "), self.expr(e, 0)]),
                    None => text("snapshot none"),
                };
                (span.start as usize, span.end as usize, d)
            }
            TestSetting::Tolerance { kind, value } => {
                let (a, b) = expr_range(value);
                (
                    kind.span.start as usize,
                    b.max(a),
                    cat(vec![
                        text(format!("tolerance {} ", kind.name)),
                        self.expr(value, 0),
                    ]),
                )
            }
            TestSetting::Inputs { path, span } => (
                span.start as usize,
                span.end as usize,
                text(format!("inputs = \"{path}\"")),
            ),
        }
    }
}
