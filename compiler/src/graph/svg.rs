//! [`Graph::to_svg`]: a layered layout of its own, for machines without Graphviz. Layers by
//! longest path from the inputs (feedback edges found by a depth-first search do not count),
//! order within a layer by the mean position of the predecessors, edges as curves (feedback
//! around below). An edge label is printed only where it overlaps no node and no label
//! printed before it; every edge keeps its full wiring as a tooltip (`<title>`).

use std::fmt::Write;

use super::{Graph, Kind, xml};

/// An axis-aligned box (x0, y0, x1, y1).
type Boxed = (f64, f64, f64, f64);

fn overlaps(a: Boxed, b: Boxed) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

impl Graph {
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
        // Where nothing else may be printed: every node's box, then each label printed.
        let mut taken: Vec<Boxed> = (0..self.nodes.len())
            .map(|i| {
                let (cx, cy) = centre[i];
                let w = width_of(i) / 2.0;
                (cx - w, cy - 14.0, cx + w, cy + 14.0)
            })
            .collect();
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
                xml(if e.detail.is_empty() {
                    &e.label
                } else {
                    &e.detail
                })
            );
            if !e.label.is_empty() {
                let (lx, ly) = if e.from == e.to {
                    (x1 + 10.0, y1 - 36.0)
                } else {
                    ((x1 + x2) / 2.0, (y1 + y2) / 2.0 - 3.0)
                };
                let half = e.label.chars().count() as f64 * 4.4 / 2.0;
                let b = (lx - half, ly - 8.0, lx + half, ly + 2.0);
                if !taken.iter().any(|&t| overlaps(t, b)) {
                    taken.push(b);
                    let _ = writeln!(
                        s,
                        "<text x=\"{lx:.1}\" y=\"{ly:.1}\" font-size=\"8\" fill=\"#444\" text-anchor=\"middle\">{}</text>",
                        xml(&e.label)
                    );
                }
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
