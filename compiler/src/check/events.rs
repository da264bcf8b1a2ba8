//! Where edges and derivatives can be read (`docs/language.md`, "Events, timers, latches and
//! derivatives"). The memory of `rising`, `falling`, `pulse` and `deriv` is sampled at the start
//! of each step, in the context of the first phase. Read in that context (a state update of the
//! first phase, or a `let` it reads) it compares like with like. An **output** that reads an
//! event of a root input gets the event's output twin (`output_events`), which compares what
//! the output sees tick to tick. Two contexts are errors instead of silently wrong numbers,
//! each reported once per call site:
//! * an output reading an event of a root input inside a **sub-stepped node**, whose memory
//!   counts the node's inner steps;
//! * a **`then` phase** sees states the earlier phases already updated, against a memory from the
//!   previous step's start: an edge of a state would be counted twice.

use spinal_grammar::{Code, Diagnostic, Span};

use crate::ir::{DelayId, ExprId, ExprKind, FlatCircuit};

/// The edge memories read by the trees at `roots` (through values, not through past values of
/// delay lines).
fn edge_reads(ir: &FlatCircuit, roots: &[ExprId]) -> Vec<DelayId> {
    let mut out = Vec::new();
    super::walk::find(
        ir,
        roots,
        |_| false,
        |e| {
            if let ExprKind::DelayRead { delay, .. } = ir.exprs[e].kind
                && ir.delays[delay].edge.is_some()
                && !out.contains(&delay)
            {
                out.push(delay);
            }
            false
        },
    );
    out
}

/// Whether the tree at `root` reads something `hit` selects (through values).
fn reads(ir: &FlatCircuit, root: ExprId, hit: impl Fn(&ExprKind) -> bool) -> bool {
    super::walk::find(ir, &[root], |_| false, |e| hit(&ir.exprs[e].kind)).is_some()
}

pub(super) fn check(
    ir: &FlatCircuit,
    twins: Option<&super::output_events::Plan>,
    diags: &mut Vec<Diagnostic>,
) {
    if !ir.delays.values().any(|d| d.edge.is_some()) {
        return;
    }
    // Outputs: an event of a root input gets an output twin, except inside a sub-stepped node,
    // whose memories count the node's own steps. One diagnostic per call site.
    let mut sites: Vec<(Span, Vec<String>)> = Vec::new();
    for &(o, d) in twins.map(|p| &p.triggers[..]).unwrap_or(&[]) {
        let dl = &ir.delays[d];
        let Some(r) = ir.rate_of_delay(d) else {
            continue;
        };
        let f = dl.edge.unwrap_or("rising");
        let what = if f == "noise" {
            format!(
                "output `{}` reads a noise source in the sub-stepped node `{}`",
                ir.outputs[o].name, ir.rates[r].path
            )
        } else {
            format!(
                "output `{}` reads `{f}(...)` of {} in the sub-stepped node `{}`",
                ir.outputs[o].name,
                super::output_events::input_path(ir, dl.source),
                ir.rates[r].path
            )
        };
        match sites.iter_mut().find(|(s, _)| *s == dl.span) {
            Some((_, list)) => list.push(what),
            None => sites.push((dl.span, vec![what])),
        }
    }
    for (span, list) in sites {
        let more = match list.len() {
            1 => String::new(),
            n => format!(" (and {} more like it)", n - 1),
        };
        diags.push(
            Diagnostic::error(Code::EventContext, format!("{}{more}", list[0]), span)
                .with_label_text("its memory counts the node's own steps, not the outputs' ticks")
                .with_hint("read the event (or draw the noise) in the node's parent and wire it in, or record it through a state of the node and output the state"),
        );
    }
    // `then` phases: one diagnostic per call site, naming the first state and the count.
    let mut sites: Vec<(Span, Span, &'static str, Vec<&str>)> = Vec::new();
    for (_, st) in ir.states.iter() {
        let Some(up) = &st.update else { continue };
        if up.phase == 0 {
            continue;
        }
        let mut roots = vec![up.rhs];
        if let Some(r) = up.reset {
            roots.extend([r.cond, r.value]);
        }
        for d in edge_reads(ir, &roots) {
            let dl = &ir.delays[d];
            if reads(ir, dl.source, |k| matches!(k, ExprKind::State(_))) {
                let f = dl.edge.unwrap_or("rising");
                match sites.iter_mut().find(|s| s.0 == dl.span) {
                    Some(s) => {
                        if !s.3.contains(&st.path.as_str()) {
                            s.3.push(&st.path)
                        }
                    }
                    None => sites.push((dl.span, up.span, f, vec![&st.path])),
                }
            }
        }
    }
    for (span, at, f, states) in sites {
        let more = match states.len() {
            1 => String::new(),
            n => format!(" and {} more", n - 1),
        };
        diags.push(
            Diagnostic::error(
                Code::EventContext,
                format!(
                    "`{f}(...)` of a state is read in a `then` phase (by `{}`{more}), where it would compare values of different steps",
                    states[0]
                ),
                span,
            )
            .with_label_text("sampled at the start of the step")
            .with_secondary(at, "read in a later phase")
            .with_hint("read it in a first-phase update and carry the result into the `then` block through a state"),
        );
    }
}
