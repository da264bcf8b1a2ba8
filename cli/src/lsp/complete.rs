//! Completion. After `import "`: the standard library's circuits; after `node.` or
//! `node[i].`: that node's ports; elsewhere the names declared around the cursor, the file's
//! constants and functions, the circuits in scope, the built-ins and the keywords.
//!
//! A document being typed rarely parses (`m.` is not a statement yet), so the names come from
//! the text with the cursor's line blanked (offsets kept), else from the last text of the
//! document that parsed.

use std::path::Path;

use serde_json::{Value, json};
use spinal_grammar::ast::StmtKind;

use super::text::{offset_of, uri_to_path};
use super::{Server, builtins, collect_stmts, stmt_name, stmts_around};
use spinal_compiler::lower::ParsedFile;

/// Words that are keywords only where they start something (`dt = ...`, an `on` block), beside
/// the grammar's reserved words.
const CONTEXTUAL_KEYWORDS: &[&str] = &["dt", "on"];

fn item(label: &str, kind: u32, detail: &str) -> Value {
    json!({ "label": label, "kind": kind, "detail": detail })
}

/// `text` with the line holding byte `off` replaced by spaces (so every other offset stays).
fn blank_line_at(text: &str, off: usize) -> String {
    let off = text.floor_char_boundary(off.min(text.len()));
    let start = text[..off].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let end = text[off..]
        .find('\n')
        .map(|i| off + i)
        .unwrap_or(text.len());
    let mut out = String::with_capacity(text.len());
    out.push_str(&text[..start]);
    out.push_str(&" ".repeat(end - start));
    out.push_str(&text[end..]);
    out
}

/// The node name before a `.` the cursor follows: `m.` → `m`, `legs[i + 1].` → `legs`.
fn node_before_dot(before: &str) -> Option<&str> {
    let mut stem = before.strip_suffix('.')?.trim_end();
    // Strip index groups `[...]` from the end, brackets balanced.
    while stem.ends_with(']') {
        let mut depth = 0usize;
        let mut open = None;
        for (i, c) in stem.char_indices().rev() {
            match c {
                ']' => depth += 1,
                '[' => {
                    depth -= 1;
                    if depth == 0 {
                        open = Some(i);
                        break;
                    }
                }
                _ => {}
            }
        }
        stem = stem[..open?].trim_end();
    }
    let start = stem
        .char_indices()
        .rev()
        .take_while(|&(_, c)| c.is_ascii_alphanumeric() || c == '_')
        .last()
        .map(|(i, _)| i)?;
    let name = &stem[start..];
    name.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        .then_some(name)
}

impl Server {
    /// The parsed files of `path` as completion sees them (see the module docs) and whether
    /// the cursor offset is meaningful in them.
    fn parsed_for_completion(&self, path: &Path, off: usize) -> (Vec<ParsedFile>, bool) {
        let (_, files) = self.parsed(path);
        if !files.is_empty() {
            return (files, true);
        }
        let text = self.docs.get(path).cloned().unwrap_or_default();
        let patched = Server {
            docs: {
                let mut d = self.docs.clone();
                d.insert(path.to_path_buf(), blank_line_at(&text, off));
                d
            },
            std_root: self.std_root.clone(),
            good: Default::default(),
        };
        let (_, files) = patched.parsed(path);
        if !files.is_empty() {
            return (files, true);
        }
        let Some(good) = self.good.get(path) else {
            return (Vec::new(), false);
        };
        let last = Server {
            docs: {
                let mut d = self.docs.clone();
                d.insert(path.to_path_buf(), good.clone());
                d
            },
            std_root: self.std_root.clone(),
            good: Default::default(),
        };
        (last.parsed(path).1, false)
    }

    pub(super) fn completion(&self, params: &Value) -> Value {
        let Some(path) = params["textDocument"]["uri"].as_str().and_then(uri_to_path) else {
            return Value::Null;
        };
        let Some(text) = self.docs.get(&path) else {
            return Value::Null;
        };
        let p = &params["position"];
        let (Some(line), Some(ch)) = (p["line"].as_u64(), p["character"].as_u64()) else {
            return Value::Null;
        };
        let off = offset_of(text, line, ch);
        let line_start = text[..off].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let before = &text[line_start..off];
        // LSP CompletionItemKind: Module 9, Field 5, Variable 6, Class 7, Function 3,
        // Constant 21, Keyword 14.
        if before.trim_start().starts_with("import") && before.matches('"').count() == 1 {
            let items: Vec<Value> = crate::std_lib::circuits()
                .map(|c| item(c.trim_end_matches(".circuit"), 9, "standard library"))
                .collect();
            return Value::Array(items);
        }
        let (files, at_cursor) = self.parsed_for_completion(&path, off);
        if let Some(node) = node_before_dot(before) {
            return Value::Array(
                ports_of(&files, at_cursor.then_some(off), node)
                    .into_iter()
                    .map(|(n, k)| item(&n, 5, k))
                    .collect(),
            );
        }
        let mut items: Vec<Value> = stmts_around(&files, off)
            .into_iter()
            .filter_map(stmt_name)
            .map(|(id, k)| item(&id.name, 6, k))
            .collect();
        if let Some(root) = files.first() {
            for c in &root.ast.consts {
                if let Some((id, _)) = stmt_name(c) {
                    items.push(item(&id.name, 21, "const"));
                }
            }
        }
        for f in &files {
            items.extend(f.ast.functions.iter().map(|g| item(&g.name.name, 3, "fn")));
            items.extend(
                f.ast
                    .circuits
                    .iter()
                    .map(|c| item(&c.name.name, 7, "circuit")),
            );
        }
        items.extend(builtins::names().map(|f| item(f, 3, "built-in")));
        let builtin = |k: &&str| builtins::names().any(|b| b == *k);
        items.extend(
            spinal_grammar::RESERVED
                .iter()
                .filter(|k| !builtin(k))
                .chain(CONTEXTUAL_KEYWORDS)
                .map(|k| item(k, 14, "keyword")),
        );
        Value::Array(items)
    }
}

/// The inputs and outputs of the circuit that node `node` instantiates: the node declared
/// around `off`, or (when the offset does not fit the parsed text) the first of that name.
fn ports_of(files: &[ParsedFile], off: Option<usize>, node: &str) -> Vec<(String, &'static str)> {
    let node_circuit = |s: &spinal_grammar::ast::Stmt| match &s.kind {
        StmtKind::Node { name, circuit, .. } if name.name == node => Some(circuit.name.clone()),
        _ => None,
    };
    let circuit = match off {
        Some(off) => stmts_around(files, off)
            .into_iter()
            .rev()
            .find_map(node_circuit),
        None => files.first().and_then(|root| {
            let mut all = Vec::new();
            for c in &root.ast.circuits {
                collect_stmts(&c.body, &mut all);
            }
            for t in &root.ast.tests {
                collect_stmts(&t.body, &mut all);
            }
            all.into_iter().find_map(node_circuit)
        }),
    };
    let Some(circuit) = circuit else {
        return Vec::new();
    };
    let Some(c) = files
        .iter()
        .flat_map(|f| &f.ast.circuits)
        .find(|c| c.name.name == circuit)
    else {
        return Vec::new();
    };
    let mut stmts = Vec::new();
    collect_stmts(&c.body, &mut stmts);
    stmts
        .into_iter()
        .filter_map(|s| match &s.kind {
            StmtKind::Input { name, .. } => Some((name.name.clone(), "input")),
            StmtKind::Output { name, .. } => Some((name.name.clone(), "output")),
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_node_before_a_dot() {
        assert_eq!(node_before_dot("    m."), Some("m"));
        assert_eq!(node_before_dot("    output y = osc."), Some("osc"));
        assert_eq!(node_before_dot("    legs[i + 1]."), Some("legs"));
        assert_eq!(node_before_dot("    x = legs[3]."), Some("legs"));
        assert_eq!(node_before_dot("    x = 1."), None);
        assert_eq!(node_before_dot("    x = a[b[0]]."), Some("a"));
    }

    #[test]
    fn blanking_keeps_offsets() {
        let t = "a\nbé c.\nd";
        let b = blank_line_at(t, 4);
        assert_eq!(b.len(), t.len());
        assert!(b.starts_with("a\n") && b.ends_with("\nd"));
    }
}
