//! Port attributes: `{ unit, range, limit, mode, safe, stale, slew, ... }` on inputs and outputs,
//! and the checks that a safe value can be sent.

use spinal_grammar::ast;
use spinal_grammar::{Code, Diagnostic, Span};

use super::frame::Frame;
use super::*;
use crate::ir::{ExprKind, Ty};

impl<'a> Lowerer<'a> {
    /// Port attributes: `unit`, `quantity`; inputs `range`, `stale`; outputs `limit`, `mode`,
    /// `safe`, `slew`. Every value must be a constant. An output without `safe` gets
    /// `SafePolicy::default_for(mode)` (`hold` for a position, else `limp`); a safe command that
    /// is a constant (a value, or the 0 of `limp` on a non-position port) must lie inside the
    /// port's `limit` (`E0315`, at the `safe` attribute or, for the default, the port's name).
    pub(super) fn port_meta(
        &mut self,
        fr: &mut Frame<'a>,
        name: &ast::Ident,
        items: &'a [ast::MetaItem],
        is_input: bool,
    ) -> spinal_runtime::PortMeta {
        use spinal_runtime::{CommandMode, PortMeta, SafePolicy};
        let mut m = PortMeta::default();
        // The `safe` attribute's span, and the policy it declared if it was valid.
        let mut safe_span = None;
        let mut declared = None;
        let keys: &[&str] = if is_input {
            &["unit", "quantity", "range", "stale", "invalid"]
        } else {
            &["unit", "quantity", "limit", "mode", "safe", "slew"]
        };
        let mut seen: Vec<&str> = Vec::new();
        for it in items {
            let key = it.key.name.as_str();
            let bad = |l: &mut Self, msg: String, hint: &str| {
                l.error(
                    Diagnostic::error(Code::BadPortMeta, msg, it.span)
                        .with_label_text("bad attribute")
                        .with_hint(hint.to_string()),
                );
            };
            if !keys.contains(&key) {
                let names: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
                let what = if is_input { "an input" } else { "an output" };
                let hint = crate::suggest::hint(key, "attributes", &names).unwrap_or_default();
                bad(
                    self,
                    format!("`{key}` is not an attribute of {what}"),
                    &hint,
                );
                continue;
            }
            if seen.contains(&key) {
                bad(self, format!("`{key}` is given twice"), "keep one");
                continue;
            }
            seen.push(key);
            if key == "safe" {
                safe_span = Some(it.span);
            }
            let num = |l: &mut Self, fr: &mut Frame<'a>, e: &'a ast::Expr| -> Option<f64> {
                let t = l.expr(fr, e);
                match l.ir.exprs[t.id].kind {
                    ExprKind::Const(v) if t.ty == Some(Ty::Num) && v.is_finite() => Some(v),
                    _ => None,
                }
            };
            match (key, &it.value) {
                ("unit", ast::MetaValue::Str(s)) => match crate::units::Unit::parse(s) {
                    Ok(_) => m.unit = Some(s.clone()),
                    Err(e) => self.error(Diagnostic::error(
                        Code::UnitMismatch,
                        format!("unit `{s}`: {e}"),
                        it.span,
                    )),
                },
                ("quantity", ast::MetaValue::Str(s)) => m.quantity = Some(s.clone()),
                ("range" | "limit", ast::MetaValue::Range(r)) => {
                    match (num(self, fr, &r.start), num(self, fr, &r.end)) {
                        (Some(lo), Some(hi)) if lo <= hi => {
                            if key == "range" {
                                m.range = Some((lo, hi));
                            } else {
                                m.limit = Some((lo, hi));
                            }
                        }
                        _ => bad(
                            self,
                            format!("`{key}` needs constant bounds `lo..hi` with lo <= hi"),
                            &format!("e.g. `{key} -1.6..1.6`"),
                        ),
                    }
                }
                ("stale" | "slew", ast::MetaValue::Expr(e)) => match num(self, fr, e) {
                    Some(v) if v > 0.0 => {
                        if key == "stale" {
                            m.stale_s = Some(v);
                        } else {
                            m.slew_per_s = Some(v);
                        }
                    }
                    _ => bad(
                        self,
                        format!("`{key}` needs a positive constant"),
                        if key == "stale" {
                            "seconds, e.g. `stale 0.05`"
                        } else {
                            "units per second, e.g. `slew 20`"
                        },
                    ),
                },
                (
                    "mode",
                    ast::MetaValue::Expr(ast::Expr {
                        kind: ast::ExprKind::Path(p),
                        ..
                    }),
                ) if p.segments.len() == 1 => match CommandMode::parse(&p.segments[0].name.name) {
                    Some(c) => m.mode = c,
                    None => bad(
                        self,
                        format!("unknown command mode `{}`", p.segments[0].name.name),
                        "valid modes: position, velocity, effort",
                    ),
                },
                (
                    "invalid",
                    ast::MetaValue::Expr(ast::Expr {
                        kind: ast::ExprKind::Path(p),
                        ..
                    }),
                ) if p.segments.len() == 1 => match p.segments[0].name.name.as_str() {
                    "default" => m.default_on_invalid = true,
                    "fault" => m.default_on_invalid = false,
                    other => bad(
                        self,
                        format!("`invalid` is `fault` or `default`, not `{other}`"),
                        "`invalid default` replaces bad readings by the default",
                    ),
                },
                ("safe", ast::MetaValue::Expr(e)) => match &e.kind {
                    ast::ExprKind::Path(p)
                        if p.segments.len() == 1 && p.segments[0].name.name == "hold" =>
                    {
                        declared = Some(SafePolicy::Hold)
                    }
                    ast::ExprKind::Path(p)
                        if p.segments.len() == 1 && p.segments[0].name.name == "limp" =>
                    {
                        declared = Some(SafePolicy::Limp)
                    }
                    ast::ExprKind::Path(p)
                        if p.segments.len() == 1
                            && !fr.syms.contains_key(p.segments[0].name.name.as_str()) =>
                    {
                        bad(
                            self,
                            format!(
                                "`safe` is `hold`, `limp` or a constant value, not `{}`",
                                p.segments[0].name.name
                            ),
                            "e.g. `safe hold` or `safe 0`",
                        )
                    }
                    _ => match num(self, fr, e) {
                        Some(v) => declared = Some(SafePolicy::Value(v)),
                        None => bad(
                            self,
                            "`safe` is `hold`, `limp` or a constant value".into(),
                            "e.g. `safe hold` or `safe 0`",
                        ),
                    },
                },
                _ => bad(
                    self,
                    format!("wrong kind of value for `{key}`"),
                    "`unit \"rad\"`, `quantity \"angle\"`, `range -1..1`, `limit -5..5`, `mode effort`, `safe hold`, `stale 0.05`, `slew 20`",
                ),
            }
        }
        if !is_input {
            m.safe = declared.unwrap_or(SafePolicy::default_for(m.mode));
            // A `safe` that failed to parse was reported already.
            if declared.is_some() || safe_span.is_none() {
                self.check_safe_value(&m, name, safe_span);
            }
        }
        m
    }

    /// `E0315`: the command a safe stop sends must be one the port may send.
    pub(super) fn check_safe_value(
        &mut self,
        m: &spinal_runtime::PortMeta,
        name: &ast::Ident,
        safe_span: Option<Span>,
    ) {
        use spinal_runtime::SafePolicy;
        let (Some(v), Some((lo, hi))) = (m.safe.constant(m.mode), m.limit) else {
            return;
        };
        if (lo..=hi).contains(&v) {
            return;
        }
        let what = match (m.safe, safe_span) {
            (SafePolicy::Value(v), _) => format!("`safe {v}` is"),
            (_, Some(_)) => format!("`safe limp` sends {v},"),
            (_, None) => format!("the default `safe limp` sends {v},"),
        };
        let label = if safe_span.is_some() {
            "the safe command"
        } else {
            "this output's default safe command"
        };
        self.error(
            Diagnostic::error(
                Code::SafeOutsideLimit,
                format!("{what} outside the port's limit {lo}..{hi}"),
                safe_span.unwrap_or(name.span),
            )
            .with_label_text(label)
            .with_hint(format!(
                "a safe stop sends a command the port could send: give `safe VALUE` with a value in {lo}..{hi}, or `safe hold` (the last good command)"
            )),
        );
    }
}

/// The `unit` attribute of a declaration, without checking the others (ports check theirs).
pub(super) fn meta_unit(meta: &[ast::MetaItem]) -> Option<String> {
    meta.iter().find_map(|m| match (&*m.key.name, &m.value) {
        ("unit", ast::MetaValue::Str(s)) => Some(s.clone()),
        _ => None,
    })
}

impl Lowerer<'_> {
    /// The `{ unit "..." }` of a parameter, state or `let`: the only attribute they take.
    pub(super) fn unit_attr(&mut self, meta: &[ast::MetaItem], what: &str) -> Option<String> {
        for m in meta {
            let ok = m.key.name == "unit" && matches!(m.value, ast::MetaValue::Str(_));
            if !ok {
                self.error(
                    Diagnostic::error(
                        Code::BadPortMeta,
                        format!("{what} takes only a `unit` attribute"),
                        m.span,
                    )
                    .with_label_text("not allowed here")
                    .with_hint(
                        "write `{ unit \"rad\" }`; ranges, limits and safety belong to ports",
                    ),
                );
            }
        }
        let unit = meta_unit(meta)?;
        if self.valid_units.contains(&unit) {
            return Some(unit);
        }
        if let Err(e) = crate::units::Unit::parse(&unit) {
            let span = meta
                .iter()
                .find(|m| m.key.name == "unit")
                .map_or(Span::default(), |m| m.span);
            self.error(Diagnostic::error(
                Code::UnitMismatch,
                format!("unit `{unit}`: {e}"),
                span,
            ));
            return None;
        }
        self.valid_units.insert(unit.clone());
        Some(unit)
    }
}
