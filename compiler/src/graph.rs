//! A circuit as a graph, for `spinal graph`: its inputs and outputs at the border, its node
//! instances as boxes (a node array is one box with its count), its `let`s and states as small
//! value nodes, and an edge for every reference, labelled with the wiring it comes from
//! (`feed_e = w_c * osc[...].y_e`). Instances are grouped by the file their circuit comes from
//! (one cluster per import). Built from the ASTs, after the circuit has compiled.
//!
//! [`Graph::to_dot`] writes Graphviz DOT; [`Graph::to_svg`] lays the graph out itself (layers by
//! longest path from the inputs, order within a layer by the mean position of the
//! predecessors) and needs no Graphviz.

use std::collections::BTreeMap;
use std::fmt::Write;

use spinal_grammar::ast::{self, ExprKind, StmtKind};

use crate::lower::ParsedFile;
use crate::sources::SourceMap;

mod svg;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Input,
    Output,
    Instance,
    Value,
}

#[derive(Clone, Debug)]
pub struct GNode {
    pub name: String,
    pub label: String,
    pub kind: Kind,
    /// Index into [`Graph::clusters`] (instances of imported circuits).
    pub cluster: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct GEdge {
    pub from: usize,
    pub to: usize,
    /// What the picture prints: the ports it feeds (`feed_e`), a delay line, the neighbours
    /// a node array reads of itself.
    pub label: String,
    /// The wiring in full (`feed_e = k_tsr * theta[i] + ...`): a tooltip.
    pub detail: String,
}

#[derive(Clone, Debug)]
pub struct Graph {
    pub name: String,
    pub nodes: Vec<GNode>,
    pub edges: Vec<GEdge>,
    /// Cluster labels: the file each group of instances' circuit comes from.
    pub clusters: Vec<String>,
}

/// The longest wiring text shown on an edge.
const LABEL_MAX: usize = 48;

/// Builds the graph of `circuit` (default: the root file's last circuit) from parsed files.
pub fn build(
    sources: &SourceMap,
    files: &[ParsedFile],
    circuit: Option<&str>,
) -> Result<Graph, String> {
    let root = files.first().ok_or("nothing was parsed")?;
    let c = match circuit {
        Some(n) => root.ast.circuits.iter().find(|c| c.name.name == n),
        None => root.ast.circuits.last(),
    }
    .ok_or_else(|| match circuit {
        Some(n) => format!("no circuit `{n}` in {}", root.path.display()),
        None => format!("no circuit in {}", root.path.display()),
    })?;
    // Where each circuit name is defined.
    let mut home: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, f) in files.iter().enumerate().rev() {
        for k in &f.ast.circuits {
            home.insert(&k.name.name, i);
        }
    }
    let mut g = Graph {
        name: c.name.name.clone(),
        nodes: Vec::new(),
        edges: Vec::new(),
        clusters: Vec::new(),
    };
    let mut by_name: BTreeMap<String, usize> = BTreeMap::new();
    let mut cluster_of_file: BTreeMap<usize, usize> = BTreeMap::new();
    declare(
        &c.body,
        &mut g,
        &mut by_name,
        &mut cluster_of_file,
        &home,
        files,
        sources,
    );
    let mut delays = BTreeMap::new();
    delay_lines(&c.body, sources, &mut delays);
    connect(&c.body, &mut g, &by_name, &delays, sources);
    Ok(g)
}

/// A delay line: the names its source reads and its length (source text).
struct DelayLine {
    reads: Vec<String>,
    len: String,
}

/// Every `delay NAME[LEN] = SOURCE` of a body (and its loops), by name.
fn delay_lines(body: &[ast::Stmt], sources: &SourceMap, out: &mut BTreeMap<String, DelayLine>) {
    for s in body {
        match &s.kind {
            StmtKind::Delay {
                name,
                len,
                len_unit,
                source,
                ..
            } => {
                let mut names = Vec::new();
                reads(source, &mut names);
                out.insert(
                    name.name.clone(),
                    DelayLine {
                        reads: names,
                        len: match len_unit {
                            Some(u) => format!("{} {}", snippet(sources, len.span), u.name()),
                            None => snippet(sources, len.span),
                        },
                    },
                );
            }
            StmtKind::For { body, .. } | StmtKind::Then(body) => delay_lines(body, sources, out),
            _ => {}
        }
    }
}

/// The index texts with which `e` reads the instance `name` (`legs[(i + 1) % 4].y` gives
/// `(i + 1) % 4`): a node array's coupling of its own elements.
fn self_indices(e: &ast::Expr, name: &str, sources: &SourceMap, out: &mut Vec<String>) {
    each_path(e, &mut |p| {
        if p.segments[0].name.name == name {
            let ix: Vec<String> = p.segments[0]
                .indices
                .iter()
                .map(|i| snippet(sources, i.span))
                .collect();
            let t = if ix.is_empty() {
                "all".to_string()
            } else {
                ix.join("][")
            };
            if !out.contains(&t) {
                out.push(t);
            }
        }
    });
}

fn add(
    g: &mut Graph,
    by_name: &mut BTreeMap<String, usize>,
    name: &str,
    label: String,
    kind: Kind,
    cluster: Option<usize>,
) {
    if by_name.contains_key(name) {
        return;
    }
    by_name.insert(name.to_string(), g.nodes.len());
    g.nodes.push(GNode {
        name: name.to_string(),
        label,
        kind,
        cluster,
    });
}

fn count_text(index: &Option<ast::IndexDim>, sources: &SourceMap) -> Option<String> {
    index.as_ref().map(|d| match d {
        ast::IndexDim::Size(e) => snippet(sources, e.span),
        ast::IndexDim::Named { range, .. } => {
            let (a, b) = (
                snippet(sources, range.start.span),
                snippet(sources, range.end.span),
            );
            if a == "0" { b } else { format!("{b} - {a}") }
        }
    })
}

fn declare(
    body: &[ast::Stmt],
    g: &mut Graph,
    by_name: &mut BTreeMap<String, usize>,
    cluster_of_file: &mut BTreeMap<usize, usize>,
    home: &BTreeMap<&str, usize>,
    files: &[ParsedFile],
    sources: &SourceMap,
) {
    for s in body {
        match &s.kind {
            StmtKind::Input { name, index, .. } => {
                let label = match count_text(index, sources) {
                    Some(n) => format!("{}[{n}]", name.name),
                    None => name.name.clone(),
                };
                add(g, by_name, &name.name, label, Kind::Input, None);
            }
            StmtKind::Output { name, index, .. } => {
                let label = match count_text(index, sources) {
                    Some(n) => format!("{}[{n}]", name.name),
                    None => name.name.clone(),
                };
                add(
                    g,
                    by_name,
                    &format!("output {}", name.name),
                    label,
                    Kind::Output,
                    None,
                );
            }
            StmtKind::Node {
                name,
                index,
                circuit,
                ..
            } => {
                let cluster = home
                    .get(circuit.name.as_str())
                    .filter(|&&f| f != 0)
                    .map(|&f| {
                        let next = g.clusters.len();
                        *cluster_of_file.entry(f).or_insert_with(|| {
                            g.clusters.push(files[f].path.display().to_string());
                            next
                        })
                    });
                let label = match count_text(index, sources) {
                    Some(n) => format!("{}[{n}]: {} ×{n}", name.name, circuit.name),
                    None => format!("{}: {}", name.name, circuit.name),
                };
                add(g, by_name, &name.name, label, Kind::Instance, cluster);
            }
            StmtKind::Let {
                name, index, cols, ..
            } => {
                let mut label = match count_text(index, sources) {
                    Some(n) => format!("{}[{n}]", name.name),
                    None => name.name.clone(),
                };
                // A table: both of its sizes.
                if let Some(m) = cols
                    .as_ref()
                    .and_then(|c| count_text(&Some((**c).clone()), sources))
                {
                    label.push_str(&format!("[{m}]"));
                }
                add(g, by_name, &name.name, label, Kind::Value, None);
            }
            StmtKind::State { name, index, .. } => {
                let label = match count_text(index, sources) {
                    Some(n) => format!("{}[{n}]", name.name),
                    None => name.name.clone(),
                };
                add(g, by_name, &name.name, label, Kind::Value, None);
            }
            StmtKind::For { body, .. } | StmtKind::Then(body) => {
                declare(body, g, by_name, cluster_of_file, home, files, sources)
            }
            _ => {}
        }
    }
}

/// Calls `f` on every path `e` reads: those in a path's indices first, then the path.
fn each_path(e: &ast::Expr, f: &mut dyn FnMut(&ast::Path)) {
    match &e.kind {
        ExprKind::Path(p) => {
            for s in &p.segments {
                s.indices.iter().for_each(|i| each_path(i, f));
            }
            f(p);
        }
        ExprKind::Call { args, .. } => args.iter().for_each(|a| each_path(a, f)),
        ExprKind::Sum { range, body, .. } => {
            each_path(&range.start, f);
            each_path(&range.end, f);
            each_path(body, f);
        }
        ExprKind::Unary { operand, .. } => each_path(operand, f),
        ExprKind::Binary { lhs, rhs, .. } => {
            each_path(lhs, f);
            each_path(rhs, f);
        }
        ExprKind::If { cond, then, else_ } => {
            each_path(cond, f);
            each_path(then, f);
            each_path(else_, f);
        }
        ExprKind::Number(_) | ExprKind::Bool(_) => {}
    }
}

/// The names an expression reads (first path segments), in order, without repeats.
fn reads(e: &ast::Expr, out: &mut Vec<String>) {
    each_path(e, &mut |p| {
        let n = &p.segments[0].name.name;
        if !out.contains(n) {
            out.push(n.clone());
        }
    });
}

fn connect(
    body: &[ast::Stmt],
    g: &mut Graph,
    by_name: &BTreeMap<String, usize>,
    delays: &BTreeMap<String, DelayLine>,
    sources: &SourceMap,
) {
    let text = |e: &ast::Expr| snippet(sources, e.span);
    for s in body {
        let (to, value, port, detail) = match &s.kind {
            StmtKind::Output { name, value, .. } => (
                format!("output {}", name.name),
                value,
                String::new(),
                String::new(),
            ),
            StmtKind::Let { name, value, .. } => {
                (name.name.clone(), value, String::new(), String::new())
            }
            StmtKind::Wire { target, value } => {
                let port = target
                    .segments
                    .last()
                    .map(|s| s.name.name.clone())
                    .unwrap_or_default();
                let detail = format!("{port} = {}", text(value));
                (target.segments[0].name.name.clone(), value, port, detail)
            }
            StmtKind::Ode { target, rhs, .. } | StmtKind::Next { target, rhs } => (
                target.segments[0].name.name.clone(),
                rhs,
                String::new(),
                String::new(),
            ),
            StmtKind::For { body, .. } | StmtKind::Then(body) => {
                connect(body, g, by_name, delays, sources);
                continue;
            }
            StmtKind::If { then, else_, .. } => {
                // Either block may be the one compiled: both are drawn.
                connect(then, g, by_name, delays, sources);
                connect(else_, g, by_name, delays, sources);
                continue;
            }
            StmtKind::On { cond, body } => {
                // A reset: the state it sets reads its condition and its value.
                for w in body {
                    if let StmtKind::Wire { target, value } = &w.kind {
                        let state = target.segments[0].name.name.clone();
                        let detail = format!("on {}: {state} = {}", text(cond), text(value));
                        if let Some(&to) = by_name.get(&state) {
                            let reset = format!("on {}", text(cond));
                            let reads = [cond];
                            edges_into(
                                g, by_name, delays, sources, to, value, &reads, &reset, &detail,
                            );
                        }
                    }
                }
                continue;
            }
            _ => continue,
        };
        let Some(&to) = by_name.get(&to) else {
            continue;
        };
        edges_into(g, by_name, delays, sources, to, value, &[], &port, &detail);
    }
}

/// The edges into node `to` from every name `value` and `also` read (through delay lines to
/// what they delay), labelled with `port` (the port fed, or a reset's condition), merged with
/// an edge already there.
#[allow(clippy::too_many_arguments)]
fn edges_into(
    g: &mut Graph,
    by_name: &BTreeMap<String, usize>,
    delays: &BTreeMap<String, DelayLine>,
    sources: &SourceMap,
    to: usize,
    value: &ast::Expr,
    also: &[&ast::Expr],
    port: &str,
    detail: &str,
) {
    {
        let mut names = Vec::new();
        for e in also.iter().copied().chain([value]) {
            reads(e, &mut names);
        }
        // A delay line is an edge from what it delays, labelled with its length.
        let mut read: Vec<(String, String)> = Vec::new();
        for n in names {
            match delays.get(&n) {
                Some(d) => read.extend(
                    d.reads
                        .iter()
                        .map(|r| (r.clone(), format!("delay {n}[{}]", d.len))),
                ),
                None => read.push((n, String::new())),
            }
        }
        for (n, via) in read {
            let Some(&from) = by_name.get(&n) else {
                continue;
            };
            if from == to && g.nodes[to].kind != Kind::Instance {
                continue;
            }
            let label = if from == to {
                // A node array's own elements coupled: which neighbours feed which port.
                let mut ix = Vec::new();
                self_indices(value, &n, sources, &mut ix);
                // (The ports it feeds are in the tooltip.)
                format!("{n}[{}]", ix.join("], ["))
            } else {
                [via.as_str(), port]
                    .iter()
                    .filter(|t| !t.is_empty())
                    .copied()
                    .collect::<Vec<_>>()
                    .join(": ")
            };
            let join = |a: &str, b: &str| match (a.is_empty(), b.is_empty() || a.contains(b)) {
                (_, true) => a.to_string(),
                (true, false) => b.to_string(),
                (false, false) => format!("{a}, {b}"),
            };
            if let Some(e) = g.edges.iter_mut().find(|e| e.from == from && e.to == to) {
                e.label = shorten(&join(&e.label, &label));
                e.detail = join(&e.detail, detail);
                continue;
            }
            g.edges.push(GEdge {
                from,
                to,
                label: shorten(&label),
                detail: detail.to_string(),
            });
        }
    }
}

fn snippet(sources: &SourceMap, span: spinal_grammar::Span) -> String {
    let text = sources
        .get(span.source)
        .map(|f| f.text.as_str())
        .unwrap_or("");
    let s = text
        .get(span.start as usize..span.end as usize)
        .unwrap_or("");
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn shorten(s: &str) -> String {
    let s = s.trim_start_matches("; ");
    if s.chars().count() <= LABEL_MAX {
        return s.to_string();
    }
    let mut t: String = s.chars().take(LABEL_MAX - 1).collect();
    t.push('…');
    t
}

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Graph {
    /// Marks the instances that run sub-stepped or with their own integrator, from the checked
    /// circuit (its rate blocks): `legs[4]: Matsuoka ×4 (4 inner steps)`. A node array is marked
    /// when its elements are; a node with a sub-stepped node inside it is marked as containing
    /// one.
    pub fn mark_rates(&mut self, checked: &crate::check::Checked) {
        for r in &checked.ir().rates {
            let top_end = r.path.find(['[', '.']).unwrap_or(r.path.len());
            let top = &r.path[..top_end];
            let Some(n) = self
                .nodes
                .iter_mut()
                .find(|n| n.kind == Kind::Instance && n.name == top)
            else {
                continue;
            };
            let nested = r.path[top_end..]
                .trim_start_matches(|c: char| c == '[' || c.is_ascii_digit() || c == ']')
                .contains('.');
            let mut what = Vec::new();
            if r.substeps > 1 {
                what.push(format!("{} inner steps", r.substeps));
            }
            if r.integrator != crate::ir::Integrator::Euler {
                what.push(format!("{:?}", r.integrator).to_lowercase());
            }
            if what.is_empty() {
                continue;
            }
            let mark = if nested {
                format!(" (a node inside: {})", what.join(", "))
            } else {
                format!(" ({})", what.join(", "))
            };
            if !n.label.ends_with(&mark) {
                n.label.push_str(&mark);
            }
        }
    }

    /// Graphviz DOT, left to right: inputs on the left, outputs on the right.
    pub fn to_dot(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "digraph \"{}\" {{", esc(&self.name));
        let _ = writeln!(
            s,
            "  rankdir=LR;\n  node [fontname=\"Helvetica\", fontsize=10];\n  edge [fontname=\"Helvetica\", fontsize=8];"
        );
        let line = |n: &GNode, i: usize| {
            let shape = match n.kind {
                Kind::Input | Kind::Output => "shape=cds, style=filled, fillcolor=\"#e8f0fe\"",
                Kind::Instance => "shape=box, style=\"rounded,filled\", fillcolor=\"#fff4e0\"",
                Kind::Value => "shape=ellipse, fontsize=9",
            };
            format!("n{i} [label=\"{}\", {shape}];", esc(&n.label))
        };
        let border = |s: &mut String, kind: Kind, rank: &str| {
            let ids: Vec<String> = self
                .nodes
                .iter()
                .enumerate()
                .filter(|(_, n)| n.kind == kind)
                .map(|(i, n)| format!("    {}", line(n, i)))
                .collect();
            if !ids.is_empty() {
                let _ = writeln!(s, "  {{ rank={rank};\n{}\n  }}", ids.join("\n"));
            }
        };
        border(&mut s, Kind::Input, "source");
        border(&mut s, Kind::Output, "sink");
        for (ci, label) in self.clusters.iter().enumerate() {
            let _ = writeln!(
                s,
                "  subgraph cluster_{ci} {{\n    label=\"{}\"; style=dashed; fontsize=9;",
                esc(label)
            );
            for (i, n) in self
                .nodes
                .iter()
                .enumerate()
                .filter(|(_, n)| n.cluster == Some(ci))
            {
                let _ = writeln!(s, "    {}", line(n, i));
            }
            let _ = writeln!(s, "  }}");
        }
        for (i, n) in self.nodes.iter().enumerate() {
            if !matches!(n.kind, Kind::Input | Kind::Output) && n.cluster.is_none() {
                let _ = writeln!(s, "  {}", line(n, i));
            }
        }
        for e in &self.edges {
            let mut attrs = Vec::new();
            if !e.label.is_empty() {
                attrs.push(format!("label=\"{}\"", esc(&e.label)));
            }
            if !e.detail.is_empty() {
                attrs.push(format!("tooltip=\"{}\"", esc(&e.detail)));
            }
            if attrs.is_empty() {
                let _ = writeln!(s, "  n{} -> n{};", e.from, e.to);
            } else {
                let _ = writeln!(s, "  n{} -> n{} [{}];", e.from, e.to, attrs.join(", "));
            }
        }
        s.push_str("}\n");
        s
    }
}

/// The instance a flattened path belongs to: `legs[2].cx` -> `legs[2]`; a root-level name is
/// its own node.
fn owner(path: &str) -> String {
    match path.rfind('.') {
        Some(i) => path[..i].to_string(),
        None => path.to_string(),
    }
}

/// The expanded graph: every element of every node array its own node, from the flattened IR
/// (`spinal graph --expand`); an edge wherever one instance reads another's states or values.
pub fn expanded(checked: &crate::check::Checked) -> Graph {
    use crate::ir::ExprKind as E;
    let ir = checked.ir();
    let mut g = Graph {
        name: ir.name.clone(),
        nodes: Vec::new(),
        edges: Vec::new(),
        clusters: Vec::new(),
    };
    let mut by_name: BTreeMap<String, usize> = BTreeMap::new();
    let node =
        |g: &mut Graph, by: &mut BTreeMap<String, usize>, name: String, kind: Kind| -> usize {
            if let Some(&i) = by.get(&name) {
                return i;
            }
            by.insert(name.clone(), g.nodes.len());
            g.nodes.push(GNode {
                label: name.clone(),
                name,
                kind,
                cluster: None,
            });
            g.nodes.len() - 1
        };
    let kind_of = |p: &str| {
        if p.contains('.') {
            Kind::Instance
        } else {
            Kind::Value
        }
    };
    for i in ir.inputs.values() {
        node(&mut g, &mut by_name, i.name.clone(), Kind::Input);
    }
    // What an expression reads, not looking inside other values.
    let reads = |root: crate::ir::ExprId| {
        let mut out: Vec<String> = Vec::new();
        let mut seen = rustc_hash::FxHashSet::default();
        let mut stack = vec![root];
        while let Some(e) = stack.pop() {
            if !seen.insert(e) {
                continue;
            }
            let name = match ir.exprs[e].kind {
                E::State(s) => Some(owner(&ir.states[s].path)),
                E::Value(v) => Some(owner(&ir.values[v].path)),
                E::Input(i) => Some(ir.inputs[i].name.clone()),
                _ => None,
            };
            match name {
                Some(n) => {
                    if !out.contains(&n) {
                        out.push(n);
                    }
                }
                None => stack.extend(ir.operands(e)),
            }
        }
        out
    };
    let link = |g: &mut Graph,
                by: &mut BTreeMap<String, usize>,
                to: String,
                to_kind: Kind,
                e: crate::ir::ExprId| {
        let t = node(g, by, to, to_kind);
        for src in reads(e) {
            let k = if by.contains_key(&src) {
                g.nodes[by[&src]].kind
            } else {
                kind_of(&src)
            };
            let f = node(g, by, src, k);
            if f != t && !g.edges.iter().any(|x| x.from == f && x.to == t) {
                g.edges.push(GEdge {
                    from: f,
                    to: t,
                    label: String::new(),
                    detail: String::new(),
                });
            }
        }
    };
    for s in ir.states.values() {
        if let Some(u) = &s.update {
            link(
                &mut g,
                &mut by_name,
                owner(&s.path),
                kind_of(&s.path),
                u.rhs,
            );
        }
    }
    // An output's own value is drawn as the output port.
    let of_outputs: Vec<crate::ir::ValueId> = ir.outputs.values().map(|o| o.value).collect();
    for (id, v) in ir.values.iter() {
        if let (Some(e), false) = (v.expr, of_outputs.contains(&id)) {
            link(&mut g, &mut by_name, owner(&v.path), kind_of(&v.path), e);
        }
    }
    for o in ir.outputs.values() {
        let name = format!("output {}", o.name);
        match ir.values[o.value].expr {
            Some(e) => link(&mut g, &mut by_name, name.clone(), Kind::Output, e),
            None => {
                node(&mut g, &mut by_name, name.clone(), Kind::Output);
            }
        }
        let t = by_name[&name];
        g.nodes[t].label = o.name.clone();
    }
    g
}
