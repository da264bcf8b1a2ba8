//! Per-node time steps and integrators (docs/language.md, "Per-node rates and integrators").
//!
//! Every instance runs in a *rate context*: the `dt` parameter its expressions read, that
//! step's compile-time value, its integrator, and the sub-stepped block ([`ir::Rate`]) it
//! belongs to, if any. An instance inherits its parent's context unless its circuit declares
//! `dt` / `integrator`, or its `node` declaration gives `{ dt = ..., integrator = ... }` (the
//! declaration wins). A context that differs from the parent's opens a block: the node's own
//! `dt` parameter (`osc.dt`, unless only the integrator differs), `k = parent dt / node dt`
//! inner steps (a whole number, checked exactly on the decimal values), its own integrator.

use spinal_grammar::ast;
use spinal_grammar::{Code, Diagnostic, Span};

use super::Lowerer;
use super::frame::Frame;
use crate::ir::{self, ExprKind, Integrator, ParamId, Ty};

/// The step and integrator an instance runs with.
#[derive(Clone, Debug)]
pub(crate) struct RateCtx {
    pub dt: ParamId,
    /// Compile-time value of `dt` (its default).
    pub dt_value: f64,
    pub integrator: Integrator,
    /// Index into `ir.rates` of the block this instance belongs to.
    pub rate: Option<usize>,
    /// True for the instance that opened `rate` (it closes it).
    pub opened: bool,
}

/// The `dt` asked for at a node's declaration.
#[derive(Clone, Copy, Debug)]
pub(crate) enum DtSetting {
    /// `{ dt = dt }`: the parent's step (and its parameter, so `--dt` moves both).
    Parent,
    Value(f64),
}

/// Settings given at a `node` declaration, lowered in the parent.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct NodeSettings {
    pub dt: Option<(DtSetting, Span)>,
    pub integrator: Option<(Integrator, Span)>,
}

/// `k` with `parent = k * node` for a whole `k >= 1`, decided exactly on the shortest decimal
/// forms of both values (so `0.003 / 0.001` is 3 although the f64 quotient is 2.9999999999999996);
/// `Err(quotient)` otherwise.
pub(crate) fn substeps(parent: f64, node: f64) -> Result<u32, f64> {
    let q = parent / node;
    let exact = match (decimal(parent), decimal(node)) {
        (Some((mp, ep)), Some((mn, en))) => {
            let (num, den) = if ep >= en {
                (pow10(ep - en).and_then(|p| mp.checked_mul(p)), Some(mn))
            } else {
                (Some(mp), pow10(en - ep).and_then(|p| mn.checked_mul(p)))
            };
            match (num, den) {
                (Some(n), Some(d)) if d != 0 => Some((n % d == 0).then(|| n / d)),
                _ => None,
            }
        }
        _ => None,
    };
    let k = match exact {
        Some(Some(k)) => k as f64,
        Some(None) => return Err(q),
        // Too many digits for the exact test: accept a quotient within 1e-9 of a whole number.
        None if (q - q.round()).abs() <= 1e-9 * q.round().max(1.0) => q.round(),
        None => return Err(q),
    };
    if (1.0..=1e6).contains(&k) {
        Ok(k as u32)
    } else {
        Err(q)
    }
}

/// `v = m * 10^e` from the shortest round-trip decimal form of a positive finite `v`.
fn decimal(v: f64) -> Option<(u128, i32)> {
    if !(v.is_finite() && v > 0.0) {
        return None;
    }
    let s = format!("{v:e}"); // e.g. "1.5e-3"
    let (digits, exp) = s.split_once('e')?;
    let exp: i32 = exp.parse().ok()?;
    let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
    let m: u128 = format!("{int}{frac}").parse().ok()?;
    Some((m, exp - frac.len() as i32))
}

fn pow10(e: i32) -> Option<u128> {
    10u128.checked_pow(u32::try_from(e).ok()?)
}

impl<'a> Lowerer<'a> {
    /// Lowers the `{ dt = ..., integrator = ... }` of a node declaration in the parent's frame.
    pub(super) fn node_settings(
        &mut self,
        fr: &mut Frame<'a>,
        settings: &'a [ast::NodeSetting],
    ) -> NodeSettings {
        let mut out = NodeSettings::default();
        for s in settings {
            match s {
                ast::NodeSetting::Dt { value, span } => {
                    let t = self.expr(fr, value);
                    let parent_dt = self.rate_ctx.last().map(|c| c.dt);
                    let v = match self.ir.exprs[t.id].kind {
                        ExprKind::Param(p) if Some(p) == parent_dt => Some(DtSetting::Parent),
                        ExprKind::Const(v) if v.is_finite() && v > 0.0 => Some(DtSetting::Value(v)),
                        _ if t.ty.is_none() => None,
                        _ => {
                            self.error(
                                Diagnostic::error(
                                    Code::BadSetting,
                                    "a node's `dt` must be a positive constant (seconds) or `dt` (the enclosing circuit's step)",
                                    value.span,
                                )
                                .with_label_text("not a positive constant"),
                            );
                            // Reported: run it with the parent's step rather than report more.
                            Some(DtSetting::Parent)
                        }
                    };
                    if out.dt.is_some() {
                        self.error(twice(*span, "dt"));
                    } else if let Some(v) = v {
                        out.dt = Some((v, *span));
                    }
                }
                ast::NodeSetting::Integrator { name, span } => {
                    match Integrator::parse(&name.name) {
                        Some(m) if out.integrator.is_none() => out.integrator = Some((m, *span)),
                        Some(_) => self.error(twice(*span, "integrator")),
                        None => self.error(unknown_integrator(name)),
                    }
                }
            }
        }
        out
    }

    /// After pass 1 of an instance: decides its rate context and pushes it.
    pub(super) fn enter_rate(
        &mut self,
        fr: &Frame<'a>,
        settings: NodeSettings,
        span: Span,
        start: (u32, u32),
    ) {
        let Some(parent) = self.rate_ctx.last().cloned() else {
            // The root: its own settings (already applied to parameter 0 and the IR).
            let dt = self.ir.dt_param();
            let dt_value = match self.ir.exprs[self.ir.params[dt].default].kind {
                ExprKind::Const(v) => v,
                _ => 0.001,
            };
            self.rate_ctx.push(RateCtx {
                dt,
                dt_value,
                integrator: self.ir.integrator,
                rate: None,
                opened: false,
            });
            return;
        };
        // The declaration's settings win over the circuit's own.
        let dt = match settings.dt {
            Some((DtSetting::Parent, _)) => None,
            Some((DtSetting::Value(v), s)) => Some((v, s)),
            None => fr.own_dt,
        };
        let integrator = settings.integrator.or(fr.own_integrator);
        let node_dt = dt.map_or(parent.dt_value, |(v, _)| v);
        let same_dt = node_dt.to_bits() == parent.dt_value.to_bits();
        let node_int = integrator.map_or(parent.integrator, |(m, _)| m);
        if same_dt && node_int == parent.integrator {
            self.rate_ctx.push(RateCtx {
                opened: false,
                ..parent
            });
            return;
        }
        let node = fr.prefix.trim_end_matches('.').to_string();
        let at = self.stack.get(1).map_or(span, |s| s.1);
        let setting = if same_dt {
            integrator.map_or(span, |(_, s)| s)
        } else {
            dt.map_or(span, |(_, s)| s)
        };
        if let Some(outer) = parent.rate {
            let outer = self.ir.rates[outer].path.clone();
            self.node_setting_error(
                at,
                setting,
                format!(
                    "node `{node}` has its own `dt = {node_dt}` / `integrator = {}`, inside `{outer}`, which already runs with its own",
                    node_int.name()
                ),
                format!(
                    "give `{node}` the settings of `{outer}` (`{{ dt = dt }}` at its declaration keeps the enclosing step): a node with its own rate inside another is not supported"
                ),
            );
            self.rate_ctx.push(RateCtx {
                opened: false,
                ..parent
            });
            return;
        }
        let root = parent.dt_value;
        let k = if same_dt {
            1
        } else {
            match substeps(root, node_dt) {
                Ok(k) => k,
                Err(q) => {
                    let (msg, hint) = if node_dt > root {
                        (
                            format!(
                                "node `{node}` runs at `dt = {node_dt}`, larger than the root's `dt = {root}`"
                            ),
                            format!(
                                "a node can only run faster than the root (`dt = {root} / k` for a whole k, e.g. `{}`), or with the root's step: write `{{ dt = dt }}` at its declaration",
                                root / 2.0
                            ),
                        )
                    } else {
                        let lo = q.floor().max(1.0);
                        (
                            format!(
                                "node `{node}` runs at `dt = {node_dt}`, which does not divide the root's `dt = {root}` ({root} / {node_dt} = {q})"
                            ),
                            format!(
                                "pick the root's step divided by a whole number, e.g. `{{ dt = {} }}` ({lo} inner steps) or `{{ dt = {} }}` ({} inner steps), or `{{ dt = dt }}` for the root's own",
                                root / lo,
                                root / (lo + 1.0),
                                lo + 1.0
                            ),
                        )
                    };
                    self.node_setting_error(at, setting, msg, hint);
                    self.rate_ctx.push(RateCtx {
                        opened: false,
                        ..parent
                    });
                    return;
                }
            }
        };
        let dt_param = if same_dt {
            parent.dt
        } else {
            let d = self.push(ExprKind::Const(node_dt), Ty::Num, setting);
            self.ir.params.push(ir::Param {
                path: format!("{}dt", fr.prefix),
                default: d,
                span: setting,
                unit: Some("s".into()),
            })
        };
        self.ir.rates.push(ir::Rate {
            path: node,
            dt: dt_param,
            substeps: k,
            integrator: node_int,
            n_phases: 1,
            states: start.0..start.0,
            delays: start.1..start.1,
            held: Vec::new(),
            span: at,
        });
        self.rate_ctx.push(RateCtx {
            dt: dt_param,
            dt_value: node_dt,
            integrator: node_int,
            rate: Some(self.ir.rates.len() - 1),
            opened: true,
        });
    }

    /// At the end of an instance: closes the block it opened (its entities are now known).
    pub(super) fn leave_rate(&mut self, info: usize) {
        let Some(ctx) = self.rate_ctx.pop() else {
            return;
        };
        let (true, Some(r)) = (ctx.opened, ctx.rate) else {
            return;
        };
        let held = self.instances[info]
            .inputs
            .values()
            .flat_map(|p| p.ids.iter().copied())
            .collect();
        let (ns, nd) = (self.ir.states.len() as u32, self.ir.delays.len() as u32);
        let rate = &mut self.ir.rates[r];
        rate.states.end = ns;
        rate.delays.end = nd;
        rate.held = held;
        let phases = (rate.states.start..ns)
            .filter_map(|s| {
                self.ir.states[ir::StateId::from_u32(s)]
                    .update
                    .as_ref()
                    .map(|u| u.phase)
            })
            .max()
            .unwrap_or(0);
        self.ir.rates[r].n_phases = phases + 1;
    }

    /// The `dt` parameter expressions of the current instance read.
    pub(super) fn dt_param_here(&self) -> ParamId {
        self.rate_ctx.last().map_or(self.ir.dt_param(), |c| c.dt)
    }

    fn node_setting_error(&mut self, at: Span, setting: Span, msg: String, hint: String) {
        if self
            .diags
            .iter()
            .any(|d| d.code == Code::NodeSetting && d.primary_span() == at)
        {
            return; // one report per node declaration (a node array has many instances)
        }
        let d = Diagnostic::error(Code::NodeSetting, msg, at).with_label_text("this node");
        let d = if setting != at {
            d.with_secondary(setting, "the node's setting")
        } else {
            d
        };
        self.error(d.with_hint(hint));
    }
}

fn twice(span: Span, what: &str) -> Diagnostic {
    Diagnostic::error(
        Code::DuplicateName,
        format!("`{what}` is set twice for this node"),
        span,
    )
    .with_label_text("second setting")
}

pub(super) fn unknown_integrator(id: &ast::Ident) -> Diagnostic {
    Diagnostic::error(
        Code::BadSetting,
        format!("unknown integrator `{}`", id.name),
        id.span,
    )
    .with_label_text("unknown")
    .with_hint("valid integrators: euler, rk4")
}
