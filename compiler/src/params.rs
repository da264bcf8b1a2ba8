//! Parameter values: defaults evaluated in dependency order, with user-pinned overrides; and the
//! static evaluator used for defaults and initial values.

use cranelift_entity::EntityRef;

use crate::check::Checked;
use crate::ir::{ExprId, ExprKind, FlatCircuit};
use crate::ops;

/// Evaluates a static expression (constants and parameters only) without recursion.
/// `scratch` must have one slot per expression; it is reused between calls.
pub fn eval_static(ir: &FlatCircuit, root: ExprId, params: &[f64], scratch: &mut Vec<f64>) -> f64 {
    // Most defaults and initial values are a constant or one parameter.
    match ir.exprs[root].kind {
        ExprKind::Const(v) => return v,
        ExprKind::Param(p) => return params.get(p.index()).copied().unwrap_or(f64::NAN),
        _ => {}
    }
    if scratch.len() < ir.exprs.len() {
        scratch.resize(ir.exprs.len(), 0.0);
    }
    for &e in &static_order(ir, root) {
        let r = |x: ExprId| scratch[x.index()];
        let v = match ir.exprs[e].kind {
            ExprKind::Const(v) => v,
            ExprKind::Param(p) => params.get(p.index()).copied().unwrap_or(f64::NAN),
            ExprKind::Unary { op, arg } => ops::unary(op, r(arg)),
            ExprKind::Binary { op, lhs, rhs } => ops::binary(op, r(lhs), r(rhs)),
            ExprKind::Call1 { func, arg } => ops::call1(func, r(arg)),
            ExprKind::Call2 { func, a, b } => ops::call2(func, r(a), r(b)),
            ExprKind::Clamp { x, lo, hi } => spinal_runtime::math::clamp(r(x), r(lo), r(hi)),
            ExprKind::Select { cond, then, else_ } => ops::select(r(cond), r(then), r(else_)),
            // Not static; check guarantees these never occur here.
            ExprKind::Input(_)
            | ExprKind::State(_)
            | ExprKind::Value(_)
            | ExprKind::Time
            | ExprKind::DelayRead { .. } => f64::NAN,
        };
        scratch[e.index()] = v;
    }
    scratch[root.index()]
}

/// The expressions of `root`'s subtree in the order they are evaluated: by id, each once
/// (operands have smaller ids than their users). Each is visited once, so a subtree read twice
/// (a function's argument) costs once: linear in the DAG, not exponential in its depth.
pub(crate) fn static_order(ir: &FlatCircuit, root: ExprId) -> Vec<ExprId> {
    let mut seen = rustc_hash::FxHashSet::default();
    let mut nodes = Vec::new();
    let mut stack = vec![root];
    while let Some(e) = stack.pop() {
        if seen.insert(e) {
            nodes.push(e);
            stack.extend(ir.operands(e));
        }
    }
    nodes.sort_unstable();
    nodes
}

/// Computes every parameter: pinned ones keep their value, the others follow their defaults.
pub fn compute(checked: &Checked, pinned: &[Option<f64>], out: &mut [f64], scratch: &mut Vec<f64>) {
    let ir = checked.ir();
    for &p in &checked.param_order {
        out[p.index()] = match pinned.get(p.index()).copied().flatten() {
            Some(v) => v,
            None => eval_static(ir, ir.params[p].default, out, scratch),
        };
    }
}

/// Whether parameter values `params` (every parameter, derived ones computed) keep each
/// sub-stepped block's step count and each delay line declared as a duration (`delay h[20 ms]`)
/// its length in steps: a block with its own step runs `k = dt / node.dt` inner steps
/// per step, with `k` fixed when the circuit compiles (docs/language.md, "Per-node rates and
/// integrators"), so a run-time `dt` or `node.dt` must keep that exact ratio. `Err` names the
/// block, both steps and the rule; every place a user changes parameters of an instance checks
/// this (`--dt`, `--set`, robot files, sweeps, Python, the FMU) so a node never runs at another
/// speed silently.
pub fn check_rates(ir: &FlatCircuit, params: &[f64]) -> Result<(), String> {
    let root = params.first().copied().unwrap_or(f64::NAN);
    for r in &ir.rates {
        if r.dt.index() == 0 {
            continue; // only the integrator differs: k = 1 whatever `dt` is
        }
        let node = params.get(r.dt.index()).copied().unwrap_or(f64::NAN);
        let k = crate::lower::substeps_of(root, node);
        if k != Ok(r.substeps) {
            let now = match k {
                Ok(1) => "1 inner step".to_string(),
                Ok(k) => format!("{k} inner steps"),
                Err(q) => format!("{q} inner steps, not a whole number"),
            };
            return Err(format!(
                "`dt` = {root} s and `{}.dt` = {node} s would give node `{}` {now} per step, but it was compiled for {} \
                 (a sub-stepped node's step count k = dt / node dt is fixed when the circuit compiles); \
                 keep dt / {}.dt = {} (e.g. `{}.dt` = {}), or change the steps in the source",
                r.path,
                r.path,
                r.substeps,
                r.path,
                r.substeps,
                r.path,
                root / f64::from(r.substeps),
            ));
        }
    }
    for (d, dl) in ir.delays.iter() {
        let Some((param, seconds)) = timed_delay(ir, d) else {
            continue;
        };
        let dt = params.get(param).copied().unwrap_or(f64::NAN);
        let len = f64::from(dl.len);
        // Written so that a NaN `dt` is refused too.
        let kept = (seconds / dt - len).abs() <= 1e-9 * len;
        if !kept {
            let name = &ir.params[crate::ir::ParamId::new(param)].path;
            return Err(format!(
                "`{name}` = {dt} s would make delay line `{}` ({seconds} s) {} steps long, but it holds {} \
                 (a delay written as a duration is sized in steps when the circuit compiles); keep `{name}` = {} s, \
                 or write the length in steps",
                dl.path,
                seconds / dt,
                dl.len,
                seconds / len,
            ));
        }
    }
    Ok(())
}

/// A delay line declared as a duration: the parameter index of the `dt` it is counted in (the
/// root's, or its sub-stepped node's) and its seconds.
pub fn timed_delay(ir: &FlatCircuit, d: crate::ir::DelayId) -> Option<(usize, f64)> {
    let seconds = ir.delays[d].seconds?;
    let param = ir.rate_of_delay(d).map_or(0, |r| ir.rates[r].dt.index());
    Some((param, seconds))
}
