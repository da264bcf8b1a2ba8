//! The stable text dump of checked IR (`spinal run --emit ir`, and the IR snapshots).
//!
//! Names are printed in full: states and values by path, parameters as `$path`, inputs as
//! `@name`, constants with round-trip precision. Every binary operation is parenthesised, so the
//! dump shows the exact evaluation order the backends follow.

use std::fmt::Write;

use super::{ExprId, ExprKind, FlatCircuit, UnaryOp, UpdateKind};
use crate::check::Checked;

const MAX_PRINT_DEPTH: u32 = 64;
/// Most operations printed of one expression: a subtree read twice (a function's argument) is
/// printed twice, so a DAG of nested calls would otherwise print exponentially many.
const MAX_PRINT_NODES: u32 = 4096;

pub fn dump(checked: &Checked) -> String {
    let ir = checked.ir();
    let mut o = String::new();
    let _ = writeln!(o, "circuit {}", ir.name);
    let _ = writeln!(o, "  integrator {}", ir.integrator.name());
    let _ = writeln!(o, "  phases {}", ir.n_phases);
    for r in &ir.rates {
        let held: Vec<&str> = r.held.iter().map(|&v| ir.values[v].path.as_str()).collect();
        let _ = writeln!(
            o,
            "  rate {}: ${} x{} {}, phases {}, states s{}..s{}, delays dl{}..dl{}, held [{}]",
            r.path,
            ir.params[r.dt].path,
            r.substeps,
            r.integrator.name(),
            r.n_phases,
            r.states.start,
            r.states.end,
            r.delays.start,
            r.delays.end,
            held.join(", ")
        );
    }
    section(&mut o, "params", ir.params.len());
    for &p in &checked.param_order {
        let _ = writeln!(
            o,
            "  {p} ${} = {}",
            ir.params[p].path,
            expr(ir, ir.params[p].default)
        );
    }
    section(&mut o, "inputs", ir.inputs.len());
    for (i, inp) in ir.inputs.iter() {
        let _ = writeln!(
            o,
            "  {i} @{}: {} = {:?}",
            inp.name,
            inp.ty.name(),
            inp.default
        );
    }
    section(&mut o, "states", ir.states.len());
    for (s, st) in ir.states.iter() {
        let _ = writeln!(
            o,
            "  {s} {}: {} = {}",
            st.path,
            st.ty.name(),
            expr(ir, st.init)
        );
    }
    section(&mut o, "delays", ir.delays.len());
    for (d, dl) in ir.delays.iter() {
        let _ = writeln!(
            o,
            "  {d} {}[{}] = {} init {}{}",
            dl.path,
            dl.len,
            expr(ir, dl.source),
            expr(ir, dl.init),
            if dl.in_outputs {
                " (sampled with the outputs)"
            } else {
                ""
            }
        );
    }
    section(&mut o, "values", ir.values.len());
    for &v in &checked.value_order {
        let val = &ir.values[v];
        let rhs = val
            .expr
            .map_or_else(|| "<undefined>".to_string(), |e| expr(ir, e));
        let _ = writeln!(o, "  {v} {}: {} = {}", val.path, val.ty.name(), rhs);
    }
    for p in 0..ir.n_phases {
        let _ = writeln!(o, "phase {p}");
        for (s, st) in ir.states.iter() {
            let Some(u) = &st.update else { continue };
            if u.phase != p {
                continue;
            }
            match u.kind {
                UpdateKind::Next => {
                    let _ = writeln!(o, "  {s} {}(t+1) = {}", st.path, expr(ir, u.rhs));
                }
                UpdateKind::Ode { coef } => {
                    let c = coef
                        .map(|c| format!("{} * ", expr(ir, c)))
                        .unwrap_or_default();
                    let _ = writeln!(o, "  {s} {c}d({})/dt = {}", st.path, expr(ir, u.rhs));
                    if let Some(r) = u.reset {
                        let _ =
                            writeln!(o, "    on {} set {}", expr(ir, r.cond), expr(ir, r.value));
                    }
                }
            }
        }
    }
    section(&mut o, "outputs", ir.outputs.len());
    for (i, out) in ir.outputs.iter() {
        let _ = writeln!(o, "  {i} {} = {}", out.name, ir.values[out.value].path);
    }
    o
}

fn section(o: &mut String, name: &str, n: usize) {
    let _ = writeln!(o, "{name} ({n})");
}

/// An expression in fully parenthesised infix form.
pub fn expr(ir: &FlatCircuit, e: ExprId) -> String {
    let mut s = String::new();
    let mut budget = MAX_PRINT_NODES;
    write_expr(ir, e, &mut s, 0, &mut budget);
    s
}

/// Past `MAX_PRINT_DEPTH` levels or `MAX_PRINT_NODES` operations a subexpression is printed as
/// its id, `<e42>`.
fn write_expr(ir: &FlatCircuit, e: ExprId, s: &mut String, depth: u32, budget: &mut u32) {
    if depth > MAX_PRINT_DEPTH || *budget == 0 {
        let _ = write!(s, "<{e}>");
        return;
    }
    *budget -= 1;
    let mut sub = |x: ExprId, s: &mut String| write_expr(ir, x, s, depth + 1, budget);
    match ir.exprs[e].kind {
        ExprKind::Const(v) => {
            if ir.exprs[e].ty == super::Ty::Bool {
                s.push_str(if v != 0.0 { "true" } else { "false" });
            } else {
                let _ = write!(s, "{v:?}");
            }
        }
        ExprKind::Param(p) => {
            let _ = write!(s, "${}", ir.params[p].path);
        }
        ExprKind::Input(i) => {
            let _ = write!(s, "@{}", ir.inputs[i].name);
        }
        ExprKind::State(st) => s.push_str(&ir.states[st].path),
        ExprKind::Value(v) => s.push_str(&ir.values[v].path),
        ExprKind::Time => s.push('t'),
        ExprKind::DelayRead { delay, index } => {
            let _ = write!(s, "{}[", ir.delays[delay].path);
            sub(index, s);
            s.push(']');
        }
        ExprKind::Unary { op, arg } => {
            s.push_str(match op {
                UnaryOp::Neg => "-",
                UnaryOp::Not => "not ",
            });
            sub(arg, s);
        }
        ExprKind::Binary { op, lhs, rhs } => {
            s.push('(');
            sub(lhs, s);
            let _ = write!(s, " {} ", op.symbol());
            sub(rhs, s);
            s.push(')');
        }
        ExprKind::Call1 { func, arg } => {
            let _ = write!(s, "{}(", func.name());
            sub(arg, s);
            s.push(')');
        }
        ExprKind::Call2 { func, a, b } => {
            let _ = write!(s, "{}(", func.name());
            sub(a, s);
            s.push_str(", ");
            sub(b, s);
            s.push(')');
        }
        ExprKind::Clamp { x, lo, hi } => {
            s.push_str("clamp(");
            sub(x, s);
            s.push_str(", ");
            sub(lo, s);
            s.push_str(", ");
            sub(hi, s);
            s.push(')');
        }
        ExprKind::Select { cond, then, else_ } => {
            s.push_str("(if ");
            sub(cond, s);
            s.push_str(" then ");
            sub(then, s);
            s.push_str(" else ");
            sub(else_, s);
            s.push(')');
        }
    }
}
