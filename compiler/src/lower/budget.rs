//! The layout budget: a circuit whose state buffer would exceed [`MAX_SLOTS`] is refused
//! (`E0313`) after lowering, from the IR's counts alone, before any buffer or slot name exists.
//! The diagnostic names what takes the room: delay lines and states grouped by path, with the
//! indices of node arrays folded (`c[*].h`), largest first.

use std::collections::HashMap;

use spinal_grammar::{Code, Diagnostic, Span};

use crate::ir::FlatCircuit;
use crate::layout::{MAX_SLOTS, state_slot_count};

/// The states or delay lines of one path with node-array indices folded.
struct Group {
    slots: u64,
    count: u64,
    /// The first one's declaration.
    span: Span,
}

/// `Some(diagnostic)` when `ir` needs more state slots than [`MAX_SLOTS`].
pub(super) fn check(ir: &FlatCircuit, root_span: Span) -> Option<Diagnostic> {
    let total = state_slot_count(ir);
    if total <= MAX_SLOTS as u64 {
        return None;
    }
    let mut groups: HashMap<(String, &'static str), Group> = HashMap::new();
    let mut add = |path: &str, what: &'static str, slots: u64, span: Span| {
        let g = groups.entry((fold_indices(path), what)).or_insert(Group {
            slots: 0,
            count: 0,
            span,
        });
        g.slots += slots;
        g.count += 1;
    };
    for d in ir.delays.values() {
        add(&d.path, "delay line", 1 + u64::from(d.len), d.span);
    }
    for s in ir.states.values() {
        add(&s.path, "state", 1, s.span);
    }
    let mut groups: Vec<((String, &'static str), Group)> = groups.into_iter().collect();
    groups.sort_by(|a, b| b.1.slots.cmp(&a.1.slots).then_with(|| a.0.cmp(&b.0)));
    let describe = |((path, what), g): &((String, &'static str), Group)| {
        let plural = if g.count == 1 { "" } else { "s" };
        format!("`{path}`: {} {what}{plural}, {} slots", g.count, g.slots)
    };
    let largest = &groups[0];
    let span = if largest.1.span == Span::default() {
        root_span
    } else {
        largest.1.span
    };
    let mut d = Diagnostic::error(
        Code::TooBig,
        format!("the circuit needs {total} state slots, more than the limit of {MAX_SLOTS}"),
        span,
    )
    .with_label_text(describe(largest));
    let rest: Vec<String> = groups.iter().skip(1).take(2).map(describe).collect();
    let mut hint = String::from(
        "every state takes one slot and every delay line its length plus one (edges, `pulse`, `since` and `deriv` keep hidden lines too)",
    );
    if !rest.is_empty() {
        hint.push_str(&format!("; next largest: {}", rest.join(", ")));
    }
    d = d.with_hint(hint);
    Some(d)
}

/// `c[12].legs[3].h` → `c[*].legs[*].h`.
fn fold_indices(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut in_index = false;
    for ch in path.chars() {
        match ch {
            '[' => {
                in_index = true;
                out.push_str("[*");
            }
            ']' => {
                in_index = false;
                out.push(']');
            }
            _ if in_index => {}
            _ => out.push(ch),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn indices_fold() {
        assert_eq!(super::fold_indices("c[12].legs[3].h"), "c[*].legs[*].h");
        assert_eq!(super::fold_indices("x"), "x");
    }
}
