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
    pub label: String,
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
    let text = |e: &ast::Expr| snippet(sources, e.span);
    connect(&c.body, &mut g, &by_name, &text);
    Ok(g)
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
            StmtKind::Let { name, index, .. } | StmtKind::State { name, index, .. } => {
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

/// The names an expression reads (first path segments), in order, without repeats.
fn reads(e: &ast::Expr, out: &mut Vec<String>) {
    match &e.kind {
        ExprKind::Path(p) => {
            for s in &p.segments {
                s.indices.iter().for_each(|i| reads(i, out));
            }
            let n = &p.segments[0].name.name;
            if !out.contains(n) {
                out.push(n.clone());
            }
        }
        ExprKind::Call { args, .. } => args.iter().for_each(|a| reads(a, out)),
        ExprKind::Sum { range, body, .. } => {
            reads(&range.start, out);
            reads(&range.end, out);
            reads(body, out);
        }
        ExprKind::Unary { operand, .. } => reads(operand, out),
        ExprKind::Binary { lhs, rhs, .. } => {
            reads(lhs, out);
            reads(rhs, out);
        }
        ExprKind::If { cond, then, else_ } => {
            reads(cond, out);
            reads(then, out);
            reads(else_, out);
        }
        ExprKind::Number(_) | ExprKind::Bool(_) => {}
    }
}

fn connect(
    body: &[ast::Stmt],
    g: &mut Graph,
    by_name: &BTreeMap<String, usize>,
    text: &dyn Fn(&ast::Expr) -> String,
) {
    for s in body {
        let (to, value, label) = match &s.kind {
            StmtKind::Output { name, value, .. } => {
                (format!("output {}", name.name), value, String::new())
            }
            StmtKind::Let { name, value, .. } => (name.name.clone(), value, String::new()),
            StmtKind::Wire { target, value } => {
                let port = target
                    .segments
                    .last()
                    .map(|s| s.name.name.as_str())
                    .unwrap_or("");
                let label = format!("{port} = {}", text(value));
                (target.segments[0].name.name.clone(), value, label)
            }
            StmtKind::Ode { target, rhs, .. } | StmtKind::Next { target, rhs } => {
                (target.segments[0].name.name.clone(), rhs, String::new())
            }
            StmtKind::For { body, .. } | StmtKind::Then(body) => {
                connect(body, g, by_name, text);
                continue;
            }
            _ => continue,
        };
        let Some(&to) = by_name.get(&to) else {
            continue;
        };
        let mut names = Vec::new();
        reads(value, &mut names);
        for n in names {
            let Some(&from) = by_name.get(&n) else {
                continue;
            };
            if from == to && g.nodes[to].kind != Kind::Instance {
                continue;
            }
            if let Some(e) = g.edges.iter_mut().find(|e| e.from == from && e.to == to) {
                if !label.is_empty() && !e.label.contains(&label) {
                    e.label = shorten(&format!("{}; {label}", e.label));
                }
                continue;
            }
            g.edges.push(GEdge {
                from,
                to,
                label: shorten(&label),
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
            if e.label.is_empty() {
                let _ = writeln!(s, "  n{} -> n{};", e.from, e.to);
            } else {
                let _ = writeln!(
                    s,
                    "  n{} -> n{} [label=\"{}\"];",
                    e.from,
                    e.to,
                    esc(&e.label)
                );
            }
        }
        s.push_str("}\n");
        s
    }

    /// Edges that close a cycle, found by a depth-first search from the inputs (then from any
    /// node not yet reached), in node order: these are drawn as feedback edges.
    fn back_edges(&self) -> Vec<bool> {
        let n = self.nodes.len();
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (k, e) in self.edges.iter().enumerate() {
            out[e.from].push(k);
        }
        let mut back = vec![false; self.edges.len()];
        // 0 unvisited, 1 on the stack, 2 done.
        let mut state = vec![0u8; n];
        let mut roots: Vec<usize> = (0..n)
            .filter(|&i| self.nodes[i].kind == Kind::Input)
            .collect();
        roots.extend((0..n).filter(|&i| self.nodes[i].kind != Kind::Input));
        for r in roots {
            if state[r] != 0 {
                continue;
            }
            let mut stack = vec![(r, 0usize)];
            state[r] = 1;
            while let Some((v, next)) = stack.pop() {
                if next < out[v].len() {
                    stack.push((v, next + 1));
                    let k = out[v][next];
                    let w = self.edges[k].to;
                    match state[w] {
                        0 => {
                            state[w] = 1;
                            stack.push((w, 0));
                        }
                        1 => back[k] = true,
                        _ => {}
                    }
                } else {
                    state[v] = 2;
                }
            }
        }
        back
    }

    /// Layers: inputs at 0, everything else one past its furthest predecessor over the edges
    /// that close no cycle, outputs in the last layer.
    fn layers(&self) -> Vec<usize> {
        let n = self.nodes.len();
        let back = self.back_edges();
        let mut layer = vec![0usize; n];
        for _ in 0..n {
            let mut changed = false;
            for (k, e) in self.edges.iter().enumerate() {
                if back[k] || self.nodes[e.to].kind == Kind::Input {
                    continue;
                }
                let want = layer[e.from] + 1;
                if want > layer[e.to] {
                    layer[e.to] = want;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let last = (0..n)
            .filter(|&i| self.nodes[i].kind != Kind::Output)
            .map(|i| layer[i])
            .max()
            .unwrap_or(0)
            + 1;
        for (i, nd) in self.nodes.iter().enumerate() {
            if nd.kind == Kind::Output {
                layer[i] = last;
            }
        }
        layer
    }

    /// A self-contained SVG of the layered layout (no Graphviz needed).
    pub fn to_svg(&self) -> String {
        let layer = self.layers();
        let n_layers = layer.iter().copied().max().unwrap_or(0) + 1;
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); n_layers];
        for (i, &l) in layer.iter().enumerate() {
            rows[l].push(i);
        }
        // Order within a layer by the mean row of the predecessors (two sweeps).
        let mut pos = vec![0.0f64; self.nodes.len()];
        for row in &rows {
            for (k, &i) in row.iter().enumerate() {
                pos[i] = k as f64;
            }
        }
        for _ in 0..2 {
            for row in rows.iter_mut().skip(1) {
                let key = |i: usize| {
                    let preds: Vec<f64> = self
                        .edges
                        .iter()
                        .filter(|e| e.to == i && e.from != i)
                        .map(|e| pos[e.from])
                        .collect();
                    if preds.is_empty() {
                        pos[i]
                    } else {
                        preds.iter().sum::<f64>() / preds.len() as f64
                    }
                };
                let mut keyed: Vec<(f64, usize)> = row.iter().map(|&i| (key(i), i)).collect();
                keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                *row = keyed.into_iter().map(|(_, i)| i).collect();
                for (k, &i) in row.iter().enumerate() {
                    pos[i] = k as f64;
                }
            }
        }
        let width_of =
            |i: usize| (self.nodes[i].label.chars().count() as f64 * 6.6 + 20.0).max(50.0);
        let col_w: Vec<f64> = rows
            .iter()
            .map(|r| r.iter().map(|&i| width_of(i)).fold(60.0, f64::max))
            .collect();
        let (gap_x, row_h, margin) = (90.0, 46.0, 20.0);
        let mut x0 = vec![margin; n_layers];
        for l in 1..n_layers {
            x0[l] = x0[l - 1] + col_w[l - 1] + gap_x;
        }
        let tallest = rows.iter().map(Vec::len).max().unwrap_or(1) as f64;
        let height = margin * 2.0 + tallest * row_h;
        let width = x0[n_layers - 1] + col_w[n_layers - 1] + margin;
        let mut centre = vec![(0.0, 0.0); self.nodes.len()];
        for (l, row) in rows.iter().enumerate() {
            let offset = (tallest - row.len() as f64) * row_h / 2.0;
            for (k, &i) in row.iter().enumerate() {
                centre[i] = (
                    x0[l] + col_w[l] / 2.0,
                    margin + offset + (k as f64 + 0.5) * row_h,
                );
            }
        }
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"Helvetica, Arial, sans-serif\">"
        );
        let _ = writeln!(
            s,
            "<title>{}</title>\n<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#555\"/></marker></defs>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>",
            xml(&self.name)
        );
        for e in &self.edges {
            let ((x1, y1), (x2, y2)) = (centre[e.from], centre[e.to]);
            let (w1, w2) = (width_of(e.from) / 2.0, width_of(e.to) / 2.0);
            let d = if e.from == e.to {
                format!("M{:.1},{:.1} c 30,-40 -30,-40 0,-14", x1 + 10.0, y1 - 14.0)
            } else if x2 > x1 {
                let (sx, tx) = (x1 + w1, x2 - w2);
                format!(
                    "M{sx:.1},{y1:.1} C{:.1},{y1:.1} {:.1},{y2:.1} {tx:.1},{y2:.1}",
                    (sx + tx) / 2.0,
                    (sx + tx) / 2.0
                )
            } else {
                // A feedback edge: around below.
                let (sx, tx) = (x1 + w1, x2 - w2);
                let low = y1.max(y2) + row_h * 0.6;
                format!(
                    "M{sx:.1},{y1:.1} C{:.1},{low:.1} {:.1},{low:.1} {tx:.1},{y2:.1}",
                    sx + 40.0,
                    tx - 40.0
                )
            };
            let _ = writeln!(
                s,
                "<path d=\"{d}\" fill=\"none\" stroke=\"#777\" stroke-width=\"1\" marker-end=\"url(#arrow)\"><title>{}</title></path>",
                xml(&e.label)
            );
            if !e.label.is_empty() && e.from != e.to {
                let (lx, ly) = ((x1 + x2) / 2.0, (y1 + y2) / 2.0 - 3.0);
                let _ = writeln!(
                    s,
                    "<text x=\"{lx:.1}\" y=\"{ly:.1}\" font-size=\"8\" fill=\"#444\" text-anchor=\"middle\">{}</text>",
                    xml(&e.label)
                );
            }
        }
        for (i, nd) in self.nodes.iter().enumerate() {
            let (cx, cy) = centre[i];
            let w = width_of(i);
            let (fill, rx) = match nd.kind {
                Kind::Input | Kind::Output => ("#e8f0fe", 2.0),
                Kind::Instance => ("#fff4e0", 8.0),
                Kind::Value => ("#f4f4f4", 14.0),
            };
            let dash = if nd.cluster.is_some() {
                " stroke-dasharray=\"4 2\""
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{w:.1}\" height=\"28\" rx=\"{rx}\" fill=\"{fill}\" stroke=\"#333\"{dash}/>",
                cx - w / 2.0,
                cy - 14.0
            );
            let _ = writeln!(
                s,
                "<text x=\"{cx:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
                cy + 4.0,
                xml(&nd.label)
            );
        }
        for (ci, label) in self.clusters.iter().enumerate() {
            let members: Vec<usize> = (0..self.nodes.len())
                .filter(|&i| self.nodes[i].cluster == Some(ci))
                .collect();
            if let Some(&first) = members.first() {
                let (cx, cy) = centre[first];
                let _ = writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"8\" fill=\"#888\">{}</text>",
                    cx - width_of(first) / 2.0,
                    cy - 17.0,
                    xml(label)
                );
            }
        }
        s.push_str("</svg>\n");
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
        let mut stack = vec![root];
        while let Some(e) = stack.pop() {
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
