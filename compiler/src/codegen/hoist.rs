//! Hoisting: which static subexpressions and integration factors (`dt / tau`) `prepare`
//! computes once per parameter change, and where they live after the parameters.

use std::collections::HashMap;

use cranelift_entity::EntityRef;

use crate::check::Checked;
use crate::ir::{ExprId, ExprKind, Integrator, UpdateKind};
use crate::layout::{Layout, Probe};

use super::reroll::LoopGroup;

/// What the step function reads from the hoisted region of `params`.
#[derive(Default)]
pub(super) struct Hoisted {
    /// Static expressions computed by `prepare`, by slot.
    pub exprs: Vec<ExprId>,
    pub slot_of: HashMap<ExprId, u32>,
    /// `dt / coef` for each Euler coefficient expression (or `dt` alone: key `None`).
    pub euler: HashMap<Option<ExprId>, u32>,
    /// Slots of `dt / 2` and `dt / 6` (RK4).
    pub rk_half: Option<u32>,
    pub rk_sixth: Option<u32>,
    /// Per-instance integration factors `dt / coef` of each loop group, in a strided region.
    pub group_factors: Vec<GroupFactors>,
    /// Number of hoisted slots.
    pub n: u32,
}

/// Hoisted values of one loop group, strided like the array's states: instance `k`'s factor
/// `f` is at hoisted slot `base + f*n + k`, its copy of local parameter `param_locals[i]` at
/// `params_base + i*n + k`.
#[derive(Default)]
pub(super) struct GroupFactors {
    pub base: u32,
    pub params_base: u32,
    /// Instance 0's coefficient expression of each factor.
    pub coefs: Vec<ExprId>,
    /// Factor index of each update of the group (`None`: no coefficient, the factor is `dt`).
    pub of_update: Vec<Option<u32>>,
}

impl Hoisted {
    /// Decides what to hoist for `checked`.
    /// Updates of states in `groups` are computed inside loops and need nothing hoisted.
    pub fn plan(checked: &Checked, layout: &Layout, groups: &[LoopGroup]) -> Hoisted {
        let ir = checked.ir();
        let mut h = Hoisted::default();
        let mut roots: Vec<ExprId> = Vec::new();
        for (sid, st) in ir.states.iter() {
            if groups.iter().any(|g| g.owns_state(sid.index() as u32)) {
                continue;
            }
            if let Some(u) = &st.update {
                roots.push(u.rhs);
                if let UpdateKind::Ode { coef } = u.kind {
                    if ir.integrator == Integrator::Euler {
                        if !h.euler.contains_key(&coef) {
                            h.euler.insert(coef, h.n);
                            h.n += 1;
                        }
                    } else if let Some(c) = coef {
                        roots.push(c);
                    }
                }
            }
        }
        if ir.integrator == Integrator::Rk4
            && ir.states.values().any(|s| {
                matches!(
                    s.update.as_ref().map(|u| u.kind),
                    Some(UpdateKind::Ode { .. })
                )
            })
        {
            h.rk_half = Some(h.n);
            h.rk_sixth = Some(h.n + 1);
            h.n += 2;
        }
        for d in ir.delays.values() {
            roots.push(d.source);
        }
        for o in ir.outputs.values() {
            if let Some(e) = ir.values[o.value].expr {
                roots.push(e);
            }
        }
        for p in &layout.probes {
            if let Probe::Value(v) = p
                && let Some(e) = ir.values[*v].expr
            {
                roots.push(e);
            }
        }
        let n_params = ir.params.len() as u32;
        for g in groups {
            // With an even count, instance `k`'s factor and parameter copies get the parity of
            // its state slots (`1 + state_first + j*n + k`), so the loop's vector loads of both
            // are 16-byte aligned together (the buffers start on a cache line). One pad slot.
            if g.array.n.is_multiple_of(2) && (n_params + h.n) % 2 != (1 + g.array.state_first) % 2
            {
                h.n += 1;
            }
            let mut gf = GroupFactors {
                base: h.n,
                ..GroupFactors::default()
            };
            for u in &g.updates {
                let f = match u.kind {
                    UpdateKind::Ode { coef: Some(c) } => {
                        gf.coefs.push(c);
                        Some(gf.coefs.len() as u32 - 1)
                    }
                    _ => None,
                };
                gf.of_update.push(f);
            }
            h.n += g.array.n * gf.coefs.len() as u32;
            gf.params_base = h.n;
            h.n += g.array.n * g.param_locals.len() as u32;
            h.group_factors.push(gf);
        }
        // Maximal static subtrees that do real work.
        let mut seen = vec![false; ir.exprs.len()];
        let mut stack = roots;
        while let Some(e) = stack.pop() {
            if seen[e.index()] {
                continue;
            }
            seen[e.index()] = true;
            let x = &ir.exprs[e];
            if x.is_static && !matches!(x.kind, ExprKind::Const(_) | ExprKind::Param(_)) {
                if !h.slot_of.contains_key(&e) {
                    h.slot_of.insert(e, h.n);
                    h.exprs.push(e);
                    h.n += 1;
                }
                continue;
            }
            match x.kind {
                ExprKind::Value(v) => stack.extend(ir.values[v].expr),
                ExprKind::DelayRead { delay, index } => {
                    stack.push(index);
                    stack.push(ir.delays[delay].source);
                }
                _ => stack.extend(ir.operands(e)),
            }
        }
        h
    }
}

/// Whether static expression `e` reads a parameter marked in `free` (each expression visited
/// once: a subtree read twice is not walked twice).
pub(super) fn reads_free(ir: &crate::ir::FlatCircuit, e: ExprId, free: &[bool]) -> bool {
    let mut seen = rustc_hash::FxHashSet::default();
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        if !seen.insert(e) {
            continue;
        }
        match ir.exprs[e].kind {
            ExprKind::Param(p) if free.get(p.index()) == Some(&true) => return true,
            ExprKind::Value(v) => stack.extend(ir.values[v].expr),
            _ => stack.extend(ir.operands(e)),
        }
    }
    false
}

/// The whole parameter buffer `prepare` leaves for the specialisation's values (the
/// parameters, then every hoisted slot), computed here with the static evaluator — the
/// interpreter's operations, so the same bits as `prepare`'s instructions — and which slots
/// are fixed (folded into the code): those that read no free parameter.
pub(super) fn buffer_values(
    checked: &Checked,
    h: &Hoisted,
    groups: &[LoopGroup],
    spec: &super::Specialization,
) -> (Vec<f64>, Vec<bool>) {
    let ir = checked.ir();
    let params = &spec.values[..];
    let free = &spec.free[..];
    let n = params.len();
    let mut out = params.to_vec();
    out.resize(n + h.n as usize, 0.0);
    let mut fixed: Vec<bool> = free.iter().map(|f| !f).collect();
    fixed.resize(n + h.n as usize, false);
    let mut scratch = Vec::new();
    let mut eval = |e: ExprId| crate::params::eval_static(ir, e, params, &mut scratch);
    let fixed_expr = |e: ExprId| !reads_free(ir, e, free);
    let dt = params.first().copied().unwrap_or(0.0);
    let dt_fixed = !free.first().copied().unwrap_or(true);
    for (&coef, &slot) in &h.euler {
        out[n + slot as usize] = match coef {
            Some(c) => dt / eval(c),
            None => dt,
        };
        fixed[n + slot as usize] = dt_fixed && coef.is_none_or(fixed_expr);
    }
    if let (Some(half), Some(sixth)) = (h.rk_half, h.rk_sixth) {
        out[n + half as usize] = dt / 2.0;
        out[n + sixth as usize] = dt / 6.0;
        fixed[n + half as usize] = dt_fixed;
        fixed[n + sixth as usize] = dt_fixed;
    }
    for (g, gf) in groups.iter().zip(&h.group_factors) {
        let a = &g.array;
        for (u, f) in g.updates.iter().zip(&gf.of_update) {
            let Some(f) = f else { continue };
            for q in 0..a.n {
                let s =
                    crate::ir::StateId::new((a.state_first + q * a.states_per + u.local) as usize);
                let coef = match ir.states[s].update.as_ref().map(|x| x.kind) {
                    Some(UpdateKind::Ode { coef: Some(c) }) => c,
                    _ => unreachable!("the loop plan checked every instance's update"),
                };
                let i = n + (gf.base + f * a.n + q) as usize;
                out[i] = dt / eval(coef);
                fixed[i] = dt_fixed && fixed_expr(coef);
            }
        }
        for (pi, &j) in g.param_locals.iter().enumerate() {
            for q in 0..a.n {
                let p = (a.param_first + q * a.params_per + j) as usize;
                let i = n + (gf.params_base + pi as u32 * a.n + q) as usize;
                out[i] = params[p];
                fixed[i] = !free[p];
            }
        }
    }
    for &e in &h.exprs {
        let i = n + h.slot_of[&e] as usize;
        out[i] = eval(e);
        fixed[i] = fixed_expr(e);
    }
    (out, fixed)
}
