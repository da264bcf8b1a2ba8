//! Node arrays lowered once. Instance 0 of `node a[i in 0..n] = C(...)` is inlined as usual;
//! every later instance whose parameter overrides and settings lower to the same expressions
//! as instance 0's — up to the values of constants — is a *copy* of instance 0's entities, every
//! id shifted by the distance between the two instances and every path renamed. Lowering an
//! instance depends on its overrides only through their expression ids (a parameter's default
//! is its override, read as `Param`, never folded), so the copy is exactly what inlining would
//! have produced; `tests/ir.rs` checks that on every library circuit. Anything else (an error,
//! a sub-stepped rate block, an override that folds to another shape) inlines the instance.

use std::collections::BTreeMap;

use cranelift_entity::EntityRef;

use super::rates::{DtSetting, NodeSettings};
use super::{InstanceInfo, Lowerer, Overrides, PortRef};
use crate::ir::{
    self, DelayId, ExprId, ExprKind, NodeArray, ParamId, StateId, UpdateKind, ValueId,
};

/// How many entities of each kind the IR (and the lowerer) holds at one moment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Mark {
    exprs: usize,
    params: usize,
    states: usize,
    values: usize,
    delays: usize,
    instances: usize,
    arrays: usize,
    rates: usize,
    diags: usize,
    /// Noise calls lowered so far: an instance with one gets its own streams, so it is never
    /// copied from another.
    noise: usize,
}

impl Mark {
    /// Whether only expressions were added between `self` and `later`.
    fn only_exprs_until(&self, later: &Mark) -> bool {
        Mark {
            exprs: later.exprs,
            ..*self
        } == *later
    }
}

/// Instance 0 of a node array, as the pattern of the others.
pub(super) struct Template<'a> {
    /// Before instance 0's overrides and settings were lowered.
    start: Mark,
    /// Before its body was inlined.
    body: Mark,
    /// After.
    end: Mark,
    overrides: Vec<(&'a str, usize, Option<ir::Ty>)>,
    settings: NodeSettings,
    prefix: String,
}

/// Ids at or above `from` move by `by`; the rest (the parent's, `dt`) stay.
#[derive(Clone, Copy)]
struct Shift {
    from: usize,
    by: usize,
}

impl Shift {
    const NONE: Shift = Shift { from: 0, by: 0 };

    fn apply<E: EntityRef>(self, id: E) -> E {
        if id.index() >= self.from {
            E::new(id.index() + self.by)
        } else {
            id
        }
    }
}

/// The shifts that move instance 0's entities onto a copy's.
struct Shifts {
    exprs: Shift,
    params: Shift,
    states: Shift,
    values: Shift,
    delays: Shift,
}

impl Shifts {
    fn expr(&self, e: ExprId) -> ExprId {
        self.exprs.apply(e)
    }

    fn kind(&self, k: ExprKind) -> ExprKind {
        use ExprKind as K;
        match k.map_operands(|x| self.exprs.apply(x)) {
            K::Param(p) => K::Param(self.params.apply::<ParamId>(p)),
            K::State(s) => K::State(self.states.apply::<StateId>(s)),
            K::Value(v) => K::Value(self.values.apply::<ValueId>(v)),
            K::DelayRead { delay, index } => K::DelayRead {
                delay: self.delays.apply::<DelayId>(delay),
                index,
            },
            other => other,
        }
    }
}

fn same_settings(a: &NodeSettings, b: &NodeSettings) -> bool {
    let dt = match (a.dt, b.dt) {
        (None, None) => true,
        (Some((DtSetting::Parent, _)), Some((DtSetting::Parent, _))) => true,
        (Some((DtSetting::Value(x), _)), Some((DtSetting::Value(y), _))) => {
            x.to_bits() == y.to_bits()
        }
        _ => false,
    };
    dt && a.integrator.map(|x| x.0) == b.integrator.map(|x| x.0)
}

impl<'a> Lowerer<'a> {
    pub(super) fn mark(&self) -> Mark {
        Mark {
            exprs: self.ir.exprs.len(),
            params: self.ir.params.len(),
            states: self.ir.states.len(),
            values: self.ir.values.len(),
            delays: self.ir.delays.len(),
            instances: self.instances.len(),
            arrays: self.ir.arrays.len(),
            rates: self.ir.rates.len(),
            diags: self.diags.len(),
            noise: self.noise_streams,
        }
    }

    /// Instance 0 as a template, if the others may copy it: it lowered without an error,
    /// opened no rate block, and every path it made starts with its prefix.
    pub(super) fn template(
        &self,
        start: Mark,
        body: Mark,
        overrides: &Overrides<'a>,
        settings: NodeSettings,
        prefix: &str,
    ) -> Option<Template<'a>> {
        let end = self.mark();
        if !self.replicate
            || end.diags != start.diags
            || end.rates != start.rates
            || end.noise != start.noise
            || overrides
                .values()
                .any(|(t, _)| t.ty.is_some() && !self.ir.exprs[t.id].is_static)
            || !start.only_exprs_until(&body)
        {
            return None;
        }
        let ir = &self.ir;
        let paths = (body.params..end.params)
            .map(|p| &ir.params[ParamId::new(p)].path)
            .chain((body.states..end.states).map(|s| &ir.states[StateId::new(s)].path))
            .chain((body.values..end.values).map(|v| &ir.values[ValueId::new(v)].path))
            .chain((body.delays..end.delays).map(|d| &ir.delays[DelayId::new(d)].path))
            .chain(ir.arrays[body.arrays..end.arrays].iter().map(|a| &a.path));
        if !paths.into_iter().all(|p| p.starts_with(prefix)) {
            return None;
        }
        Some(Template {
            start,
            body,
            end,
            overrides: overrides
                .iter()
                .map(|(k, (t, _))| (*k, t.id.index() - start.exprs, t.ty))
                .collect(),
            settings,
            prefix: prefix.to_string(),
        })
    }

    /// Makes the instance whose overrides were lowered since `start` a copy of the template;
    /// `None` (nothing added) when it does not match the template exactly.
    pub(super) fn replicate(
        &mut self,
        t: &Template<'a>,
        start: Mark,
        overrides: &Overrides<'a>,
        settings: &NodeSettings,
        prefix: &str,
    ) -> Option<usize> {
        let now = self.mark();
        if !start.only_exprs_until(&now)
            || now.exprs - start.exprs != t.body.exprs - t.start.exprs
            || !same_settings(settings, &t.settings)
            || overrides.len() != t.overrides.len()
        {
            return None;
        }
        let same_overrides = overrides
            .iter()
            .zip(&t.overrides)
            .all(|((k, (x, _)), o)| *k == o.0 && x.id.index() - start.exprs == o.1 && x.ty == o.2);
        let by_e = start.exprs - t.start.exprs;
        let probe = Shifts {
            exprs: Shift {
                from: t.start.exprs,
                by: by_e,
            },
            params: Shift::NONE,
            states: Shift::NONE,
            values: Shift::NONE,
            delays: Shift::NONE,
        };
        // The overrides (and settings) must lower to the same trees, constants aside.
        let same_trees = (t.start.exprs..t.body.exprs).all(|e| {
            let a = &self.ir.exprs[ExprId::new(e)];
            let b = &self.ir.exprs[ExprId::new(e + by_e)];
            let kinds = match (a.kind, b.kind) {
                (ExprKind::Const(_), ExprKind::Const(_)) => true,
                (ka, kb) => probe.kind(ka) == kb,
            };
            kinds && a.ty == b.ty && a.is_static == b.is_static
        });
        if !same_overrides || !same_trees {
            return None;
        }
        let n_new = (t.end.exprs - t.body.exprs)
            + (t.end.params - t.body.params)
            + (t.end.states - t.body.states)
            + (t.end.values - t.body.values);
        if self.ir.exprs.len() + n_new > super::MAX_ENTITIES {
            return None;
        }
        let sh = Shifts {
            exprs: Shift {
                from: t.start.exprs,
                by: by_e,
            },
            params: Shift {
                from: t.body.params,
                by: now.params - t.body.params,
            },
            states: Shift {
                from: t.body.states,
                by: now.states - t.body.states,
            },
            values: Shift {
                from: t.body.values,
                by: now.values - t.body.values,
            },
            delays: Shift {
                from: t.body.delays,
                by: now.delays - t.body.delays,
            },
        };
        let rename = |p: &str| {
            let mut s = String::with_capacity(prefix.len() + p.len() - t.prefix.len());
            s.push_str(prefix);
            s.push_str(&p[t.prefix.len()..]);
            s
        };
        let ir = &mut self.ir;
        for e in t.body.exprs..t.end.exprs {
            let x = &ir.exprs[ExprId::new(e)];
            let copy = ir::Expr {
                kind: sh.kind(x.kind),
                ..*x
            };
            ir.exprs.push(copy);
        }
        for p in t.body.params..t.end.params {
            let x = &ir.params[ParamId::new(p)];
            let copy = ir::Param {
                path: rename(&x.path),
                default: sh.expr(x.default),
                span: x.span,
                unit: x.unit.clone(),
            };
            ir.params.push(copy);
        }
        for s in t.body.states..t.end.states {
            let x = &ir.states[StateId::new(s)];
            let update = x.update.as_ref().map(|u| ir::Update {
                rhs: sh.expr(u.rhs),
                kind: match u.kind {
                    UpdateKind::Ode { coef } => UpdateKind::Ode {
                        coef: coef.map(|c| sh.expr(c)),
                    },
                    k => k,
                },
                reset: u.reset.map(|r| ir::Reset {
                    cond: sh.expr(r.cond),
                    value: sh.expr(r.value),
                }),
                ..*u
            });
            let copy = ir::State {
                path: rename(&x.path),
                ty: x.ty,
                init: sh.expr(x.init),
                update,
                span: x.span,
                unit: x.unit.clone(),
            };
            ir.states.push(copy);
        }
        for v in t.body.values..t.end.values {
            let x = &ir.values[ValueId::new(v)];
            let copy = ir::Value {
                path: rename(&x.path),
                ty: x.ty,
                kind: x.kind,
                expr: x.expr.map(|e| sh.expr(e)),
                span: x.span,
                unit: x.unit.clone(),
            };
            ir.values.push(copy);
        }
        for d in t.body.delays..t.end.delays {
            let x = &ir.delays[DelayId::new(d)];
            let mut path = rename(&x.path);
            // An event's hidden delay line is named after its own index (`events.rs`).
            let old = format!("#{d}");
            if path.ends_with(&old) {
                path.truncate(path.len() - old.len());
                path.push_str(&format!("#{}", ir.delays.len()));
            }
            let copy = ir::Delay {
                path,
                len: x.len,
                source: sh.expr(x.source),
                init: sh.expr(x.init),
                span: x.span,
                edge: x.edge,
                // The call's first delay line moves with its instance.
                call: x.call.map(|c| c + (ir.delays.len() - d) as u32),
                in_outputs: x.in_outputs,
                seconds: x.seconds,
            };
            ir.delays.push(copy);
        }
        for a in t.body.arrays..t.end.arrays {
            let a = &ir.arrays[a];
            let copy = NodeArray {
                path: rename(&a.path),
                n: a.n,
                state_first: a.state_first + sh.states.by as u32,
                states_per: a.states_per,
                param_first: a.param_first + sh.params.by as u32,
                params_per: a.params_per,
            };
            ir.arrays.push(copy);
        }
        let port = |r: &PortRef| PortRef {
            ids: r.ids.iter().map(|v| sh.values.apply(*v)).collect(),
            ..r.clone()
        };
        let ports = |m: &BTreeMap<&'a str, PortRef>| -> BTreeMap<&'a str, PortRef> {
            m.iter().map(|(k, r)| (*k, port(r))).collect()
        };
        let first = self.instances.len();
        for i in t.body.instances..t.end.instances {
            let info = &self.instances[i];
            let copy = InstanceInfo {
                circuit: info.circuit,
                inputs: ports(&info.inputs),
                outputs: ports(&info.outputs),
                wired: info.wired.clone(),
            };
            self.instances.push(copy);
        }
        Some(first)
    }
}
