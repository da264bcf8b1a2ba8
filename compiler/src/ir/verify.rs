//! The IR verifier: checks, on a lowered circuit, every invariant the backends rely on (the
//! list in [`crate::ir`]'s module documentation). A failure is a compiler bug, never a user
//! error: `check::check` runs the verifier after checking in debug builds (so in every test) and
//! panics with the report.
//!
//! | check | guards |
//! |---|---|
//! | `operands` | post-order: every operand id is smaller than its user's (single forward pass evaluates any tree) |
//! | `references` | every entity id an expression or a declaration holds exists |
//! | `static` | parameter defaults, initial values, delay `init` and ODE coefficients read only constants and parameters, and `is_static` flags are truthful |
//! | `updates` | at most one update per state (by construction) with a phase below `n_phases`; every value is defined |
//! | `dt` | parameter 0 is `dt` |
//! | `arrays` | node-array ranges lie inside the arena, instance `k` owns exactly the states and parameters named `path[k].…`, and every instance has instance 0's local names, types and update kinds (what loop rerolling assumes) |
//! | `rates` | a sub-stepped block's `dt` exists, it has at least one inner step and phase, its state and delay ranges lie in the arena and overlap no other block's, its held values are node inputs, its updates' phases are below its `n_phases`, and everything its updates and delay sources read (through values, up to the held inputs) is its own state or delay line, a parameter, a constant or the time: never a root input or another state |
//! | `twins` | an output twin (`Delay::in_outputs`) belongs to no sub-stepped block and is read by no state update, held input or other delay line's source (through values): only by outputs, probes and twins |
//! | `layout` ([`verify_layout`]) | every state and delay slot lies in `1..n_state`, none overlaps another, and every slot is covered |

use cranelift_entity::EntityRef;

use super::{DelayId, ExprId, ExprKind, FlatCircuit, StateId, UpdateKind};
use crate::layout::Layout;

/// One broken invariant: which check, and where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VerifyError {
    pub check: &'static str,
    pub message: String,
}

impl std::fmt::Display for VerifyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "IR invariant `{}` broken: {}", self.check, self.message)
    }
}

struct Report(Vec<VerifyError>);

impl Report {
    fn fail(&mut self, check: &'static str, message: String) {
        if self.0.len() < 100 {
            self.0.push(VerifyError { check, message });
        }
    }
}

/// Verifies a lowered circuit. Returns every broken invariant (up to 100).
pub fn verify(ir: &FlatCircuit) -> Result<(), Vec<VerifyError>> {
    let mut r = Report(Vec::new());
    operands(ir, &mut r);
    references(ir, &mut r);
    statics(ir, &mut r);
    updates(ir, &mut r);
    if ir.params.is_empty() || ir.params[ir.dt_param()].path != "dt" {
        r.fail("dt", "parameter 0 is not `dt`".into());
    }
    arrays(ir, &mut r);
    rates(ir, &mut r);
    twins(ir, &mut r);
    if r.0.is_empty() { Ok(()) } else { Err(r.0) }
}

fn operands(ir: &FlatCircuit, r: &mut Report) {
    for (e, _) in ir.exprs.iter() {
        for op in ir.operands(e) {
            if op >= e {
                r.fail(
                    "operands",
                    format!("{e} has operand {op}, not an earlier expression"),
                );
            }
        }
    }
}

fn references(ir: &FlatCircuit, r: &mut Report) {
    let n_expr = ir.exprs.len();
    let expr_ok = |e: ExprId| e.index() < n_expr;
    for (e, x) in ir.exprs.iter() {
        let ok = match x.kind {
            ExprKind::Param(p) => p.index() < ir.params.len(),
            ExprKind::Input(i) => i.index() < ir.inputs.len(),
            ExprKind::State(s) => s.index() < ir.states.len(),
            ExprKind::Value(v) => v.index() < ir.values.len(),
            ExprKind::DelayRead { delay, .. } => delay.index() < ir.delays.len(),
            _ => true,
        };
        if !ok {
            r.fail(
                "references",
                format!("{e} refers to a missing entity: {:?}", x.kind),
            );
        }
    }
    let mut roots: Vec<(String, ExprId)> = Vec::new();
    for (_, p) in ir.params.iter() {
        roots.push((format!("default of `{}`", p.path), p.default));
    }
    for (_, s) in ir.states.iter() {
        roots.push((format!("init of `{}`", s.path), s.init));
        if let Some(u) = &s.update {
            roots.push((format!("update of `{}`", s.path), u.rhs));
            if let UpdateKind::Ode { coef: Some(c) } = u.kind {
                roots.push((format!("coefficient of `{}`", s.path), c));
            }
            if let Some(r) = u.reset {
                roots.push((format!("reset condition of `{}`", s.path), r.cond));
                roots.push((format!("reset value of `{}`", s.path), r.value));
            }
        }
    }
    for (_, v) in ir.values.iter() {
        if let Some(e) = v.expr {
            roots.push((format!("value `{}`", v.path), e));
        }
    }
    for (_, d) in ir.delays.iter() {
        roots.push((format!("source of delay `{}`", d.path), d.source));
        roots.push((format!("init of delay `{}`", d.path), d.init));
    }
    for (what, e) in roots {
        if !expr_ok(e) {
            r.fail("references", format!("{what} is {e}, which does not exist"));
        }
    }
    for (o, out) in ir.outputs.iter() {
        if out.value.index() >= ir.values.len() {
            r.fail(
                "references",
                format!("output {o} reads a missing value {}", out.value),
            );
        }
    }
}

/// Whether the tree under `root` reads only constants and parameters (through values). An
/// explicit stack (trees and value chains can be deep); a node on the current path counts as
/// non-static (only unchecked, cyclic IR has such paths).
fn really_static(ir: &FlatCircuit, root: ExprId, memo: &mut [Option<bool>]) -> bool {
    let n = ir.exprs.len();
    let children = |e: ExprId| -> Vec<ExprId> {
        match ir.exprs[e].kind {
            ExprKind::Value(v) => ir.values.get(v).and_then(|v| v.expr).into_iter().collect(),
            ExprKind::Input(_)
            | ExprKind::State(_)
            | ExprKind::Time
            | ExprKind::DelayRead { .. } => Vec::new(),
            _ => ir.operands(e).collect(),
        }
    };
    let mut stack = vec![(root, false)];
    while let Some((e, expanded)) = stack.pop() {
        if memo[e.index()].is_some() && !expanded {
            continue;
        }
        let kids: Vec<ExprId> = children(e).into_iter().filter(|k| k.index() < n).collect();
        if !expanded {
            memo[e.index()] = Some(false); // on the path: a cycle reads as non-static
            stack.push((e, true));
            stack.extend(
                kids.iter()
                    .filter(|k| memo[k.index()].is_none())
                    .map(|&k| (k, false)),
            );
            continue;
        }
        let v = match ir.exprs[e].kind {
            ExprKind::Const(_) | ExprKind::Param(_) => true,
            ExprKind::Input(_)
            | ExprKind::State(_)
            | ExprKind::Time
            | ExprKind::DelayRead { .. } => false,
            ExprKind::Value(_) if kids.is_empty() => false,
            _ => kids.iter().all(|k| memo[k.index()] == Some(true)),
        };
        memo[e.index()] = Some(v);
    }
    memo[root.index()] == Some(true)
}

fn statics(ir: &FlatCircuit, r: &mut Report) {
    let mut memo = vec![None; ir.exprs.len()];
    let mut must = Vec::new();
    for (_, p) in ir.params.iter() {
        must.push((format!("default of parameter `{}`", p.path), p.default));
    }
    for (_, s) in ir.states.iter() {
        must.push((format!("initial value of `{}`", s.path), s.init));
        if let Some(UpdateKind::Ode { coef: Some(c) }) = s.update.as_ref().map(|u| u.kind) {
            must.push((format!("ODE coefficient of `{}`", s.path), c));
        }
    }
    for (_, d) in ir.delays.iter() {
        must.push((format!("init of delay `{}`", d.path), d.init));
    }
    for (what, e) in must {
        if e.index() < ir.exprs.len() && !really_static(ir, e, &mut memo) {
            r.fail(
                "static",
                format!("the {what} ({e}) reads a run-time signal"),
            );
        }
    }
    for (e, x) in ir.exprs.iter() {
        if x.is_static && !really_static(ir, e, &mut memo) {
            r.fail(
                "static",
                format!("{e} is flagged static but reads a run-time signal"),
            );
        }
    }
}

fn updates(ir: &FlatCircuit, r: &mut Report) {
    if ir.n_phases == 0 {
        r.fail("updates", "the circuit has no phase".into());
    }
    for (_, s) in ir.states.iter() {
        if let Some(u) = &s.update
            && u.phase >= ir.n_phases
        {
            r.fail(
                "updates",
                format!(
                    "`{}` is updated in phase {} of {}",
                    s.path, u.phase, ir.n_phases
                ),
            );
        }
    }
    for (_, v) in ir.values.iter() {
        if v.expr.is_none() {
            r.fail("updates", format!("value `{}` was never defined", v.path));
        }
    }
}

fn arrays(ir: &FlatCircuit, r: &mut Report) {
    for a in &ir.arrays {
        let (sf, sp, pf, pp, n) = (
            a.state_first as usize,
            a.states_per as usize,
            a.param_first as usize,
            a.params_per as usize,
            a.n as usize,
        );
        if sf + n * sp > ir.states.len() || pf + n * pp > ir.params.len() {
            r.fail(
                "arrays",
                format!("node array `{}` reaches past the arena", a.path),
            );
            continue;
        }
        let local = |path: &str, k: usize| -> Option<String> {
            path.strip_prefix(&format!("{}[{k}].", a.path))
                .map(str::to_string)
        };
        let states: Vec<_> = ir.states.values().collect();
        let params: Vec<_> = ir.params.values().collect();
        for k in 0..n {
            for j in 0..sp {
                let (s0, sk) = (states[sf + j], states[sf + k * sp + j]);
                let same_kind = match (&s0.update, &sk.update) {
                    (None, None) => true,
                    (Some(u0), Some(uk)) => {
                        u0.phase == uk.phase
                            && std::mem::discriminant(&u0.kind) == std::mem::discriminant(&uk.kind)
                    }
                    _ => false,
                };
                if local(&sk.path, k).is_none()
                    || local(&sk.path, k) != local(&s0.path, 0)
                    || sk.ty != s0.ty
                    || !same_kind
                {
                    r.fail(
                        "arrays",
                        format!(
                            "state {} of node array `{}` is `{}`, not instance {k}'s copy of `{}`",
                            sf + k * sp + j,
                            a.path,
                            sk.path,
                            s0.path
                        ),
                    );
                }
            }
            for j in 0..pp {
                let (p0, pk) = (params[pf + j], params[pf + k * pp + j]);
                if local(&pk.path, k).is_none() || local(&pk.path, k) != local(&p0.path, 0) {
                    r.fail(
                        "arrays",
                        format!(
                            "parameter {} of node array `{}` is `{}`, not instance {k}'s copy of `{}`",
                            pf + k * pp + j,
                            a.path,
                            pk.path,
                            p0.path
                        ),
                    );
                }
            }
        }
    }
}

/// Verifies that `layout` gives every state and delay slot of `ir` its own place in the state
/// buffer, after the tick slot, and that no slot is left over.
pub fn verify_layout(ir: &FlatCircuit, layout: &Layout) -> Result<(), Vec<VerifyError>> {
    /// Who claimed a slot: a state, or slot `k` of a delay line (named only in a report).
    #[derive(Clone, Copy)]
    enum Owner {
        State(StateId),
        Delay(DelayId, usize),
    }
    let name = |o: Owner| match o {
        Owner::State(s) => format!("state `{}`", ir.states[s].path),
        Owner::Delay(d, k) => format!("delay `{}` slot {k}", ir.delays[d].path),
    };
    let mut r = Report(Vec::new());
    let mut owner: Vec<Option<Owner>> = vec![None; layout.n_state];
    let mut claim = |slot: usize, what: Owner, r: &mut Report| {
        if slot == crate::layout::TICK_SLOT || slot >= layout.n_state {
            r.fail(
                "layout",
                format!(
                    "{} is at slot {slot}, outside 1..{}",
                    name(what),
                    layout.n_state
                ),
            );
        } else if let Some(other) = owner[slot] {
            r.fail(
                "layout",
                format!("{} and {} share slot {slot}", name(what), name(other)),
            );
        } else {
            owner[slot] = Some(what);
        }
    };
    for (s, _) in ir.states.iter() {
        claim(layout.state_slot[s] as usize, Owner::State(s), &mut r);
    }
    for (d, dl) in ir.delays.iter() {
        let h = layout.delay_head[d] as usize;
        for k in 0..=dl.len as usize {
            claim(h + k, Owner::Delay(d, k), &mut r);
        }
    }
    for (slot, o) in owner.iter().enumerate().skip(1) {
        if o.is_none() {
            r.fail("layout", format!("slot {slot} belongs to nothing"));
        }
    }
    if layout.slot_names.len() != layout.n_state {
        r.fail(
            "layout",
            format!(
                "{} slot names for {} slots",
                layout.slot_names.len(),
                layout.n_state
            ),
        );
    }
    if r.0.is_empty() { Ok(()) } else { Err(r.0) }
}

fn twins(ir: &FlatCircuit, r: &mut Report) {
    if !ir.delays.values().any(|d| d.in_outputs) {
        return;
    }
    for (d, dl) in ir.delays.iter() {
        if dl.in_outputs && ir.rate_of_delay(d).is_some() {
            r.fail(
                "twins",
                format!("output twin `{}` lies in a sub-stepped block", dl.path),
            );
        }
    }
    let mut roots: Vec<(String, ExprId)> = Vec::new();
    for (_, st) in ir.states.iter() {
        if let Some(u) = &st.update {
            roots.push((format!("the update of `{}`", st.path), u.rhs));
            if let Some(r) = u.reset {
                roots.push((format!("the reset of `{}`", st.path), r.cond));
                roots.push((format!("the reset of `{}`", st.path), r.value));
            }
        }
    }
    for (_, dl) in ir.delays.iter().filter(|(_, d)| !d.in_outputs) {
        roots.push((format!("the source of `{}`", dl.path), dl.source));
    }
    for rate in &ir.rates {
        for &v in &rate.held {
            if let Some(e) = ir.values[v].expr {
                roots.push((format!("held input `{}`", ir.values[v].path), e));
            }
        }
    }
    let mut seen = vec![false; ir.exprs.len()];
    for (what, root) in roots {
        let mut stack = vec![root];
        while let Some(e) = stack.pop() {
            if e.index() >= seen.len() || std::mem::replace(&mut seen[e.index()], true) {
                continue;
            }
            match ir.exprs[e].kind {
                ExprKind::DelayRead { delay, .. } if ir.delays[delay].in_outputs => {
                    let path = &ir.delays[delay].path;
                    r.fail("twins", format!("{what} reads the output twin `{path}`"));
                }
                ExprKind::Value(v) => stack.extend(ir.values[v].expr),
                _ => stack.extend(ir.operands(e)),
            }
        }
    }
}

fn rates(ir: &FlatCircuit, r: &mut Report) {
    use super::{DelayId, StateId, ValueKind};
    for (i, rate) in ir.rates.iter().enumerate() {
        let name = &rate.path;
        if rate.dt.index() >= ir.params.len() || rate.substeps == 0 || rate.n_phases == 0 {
            r.fail(
                "rates",
                format!("block `{name}`: bad dt, substeps or phases"),
            );
            continue;
        }
        if rate.states.start > rate.states.end
            || rate.states.end as usize > ir.states.len()
            || rate.delays.start > rate.delays.end
            || rate.delays.end as usize > ir.delays.len()
        {
            r.fail("rates", format!("block `{name}`: range outside the arena"));
            continue;
        }
        for other in &ir.rates[i + 1..] {
            let meet = |a: &std::ops::Range<u32>, b: &std::ops::Range<u32>| {
                a.start < b.end && b.start < a.end
            };
            if meet(&rate.states, &other.states) || meet(&rate.delays, &other.delays) {
                r.fail(
                    "rates",
                    format!("blocks `{name}` and `{}` overlap", other.path),
                );
            }
        }
        if rate
            .held
            .iter()
            .any(|v| v.index() >= ir.values.len() || ir.values[*v].kind != ValueKind::NodeInput)
        {
            r.fail(
                "rates",
                format!("block `{name}`: a held value is not a node input"),
            );
            continue;
        }
        let mut roots = Vec::new();
        for s in rate.states.clone() {
            if let Some(u) = &ir.states[StateId::from_u32(s)].update {
                if u.phase >= rate.n_phases {
                    r.fail(
                        "rates",
                        format!("block `{name}`: an update in phase {}", u.phase),
                    );
                }
                roots.push(u.rhs);
                if let UpdateKind::Ode { coef: Some(c) } = u.kind {
                    roots.push(c);
                }
                if let Some(rs) = u.reset {
                    roots.extend([rs.cond, rs.value]);
                }
            }
        }
        for d in rate.delays.clone() {
            roots.push(ir.delays[DelayId::from_u32(d)].source);
        }
        let mut seen = std::collections::HashSet::new();
        while let Some(e) = roots.pop() {
            if e.index() >= ir.exprs.len() || !seen.insert(e) {
                continue;
            }
            let bad = match ir.exprs[e].kind {
                ExprKind::Input(i) => Some(format!("root input {i}")),
                ExprKind::State(s) if !rate.owns_state(s) => Some(format!("state {s}")),
                ExprKind::DelayRead { delay, .. } if !rate.owns_delay(delay) => {
                    Some(format!("delay line {delay}"))
                }
                ExprKind::Value(v) if !rate.held.contains(&v) && v.index() < ir.values.len() => {
                    roots.extend(ir.values[v].expr);
                    None
                }
                _ => None,
            };
            if let Some(what) = bad {
                r.fail(
                    "rates",
                    format!("block `{name}` reads {what}, outside the block"),
                );
                break;
            }
            roots.extend(ir.operands(e));
        }
    }
}
