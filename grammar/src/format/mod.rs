//! The canonical layout of a `.circuit` file (`spinal fmt`): the file is parsed, its syntax
//! tree printed again with four-space indentation, one space around binary operators and after
//! commas, and lines broken at 100 columns (before a binary operator, or after the commas of a
//! call, an argument list or an array, each continuation indented one level), and every comment
//! (`//`, `/* */` and `///`) put back where it was: before the statement it preceded (a comment
//! inside a statement moves before it), or after it on the same line. At most one blank line is
//! kept between items. Numbers keep their spelling. Formatting is idempotent, and the result
//! parses to the same syntax tree (tests/format.rs checks both over the library).

use crate::ast::{self, ExprKind, StmtKind};
use crate::{Diagnostic, parse};

mod doc;
mod settings;
mod trailing;

use doc::{Doc, cat, group, nest, render, text};

// ------------------------------------------------------------------ comments

/// A comment: its byte range in the source (for `//` and `///`, to the end of the line).
#[derive(Clone, Debug)]
struct Comment {
    start: usize,
    end: usize,
}

/// Every comment of `src`, outside strings.
fn comments(src: &str) -> Vec<Comment> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'"' => {
                i = src[i + 1..]
                    .find(['"', '\n'])
                    .map(|k| i + k + 2)
                    .unwrap_or(b.len())
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                let end = src[i..].find('\n').map(|k| i + k).unwrap_or(b.len());
                out.push(Comment { start: i, end });
                i = end;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let end = src[i + 2..]
                    .find("*/")
                    .map(|k| i + k + 4)
                    .unwrap_or(b.len());
                out.push(Comment { start: i, end });
                i = end;
            }
            _ => i += 1,
        }
    }
    out
}

// ------------------------------------------------------------------ the printer

struct Printer<'a> {
    src: &'a str,
    comments: Vec<Comment>,
    /// Comments already printed.
    used: Vec<bool>,
}

/// One item of a sequence (statement, setting, import, circuit, test) with its source range.
struct Item {
    start: usize,
    end: usize,
    doc: Doc,
}

impl Printer<'_> {
    fn slice(&self, sp: crate::Span) -> &str {
        self.src
            .get(sp.start as usize..sp.end as usize)
            .unwrap_or("")
    }

    /// The first byte of code at or after `pos` (skipping whitespace and comments).
    fn code_start(&self, mut pos: usize) -> usize {
        let b = self.src.as_bytes();
        loop {
            while pos < b.len() && b[pos].is_ascii_whitespace() {
                pos += 1;
            }
            match self.comments.iter().find(|c| c.start == pos) {
                Some(c) => pos = c.end,
                None => return pos,
            }
        }
    }

    /// The end of the last code byte before `end` (a span may take in trailing whitespace and
    /// comments that the parser skipped while looking for an optional part).
    fn code_end(&self, start: usize, mut end: usize) -> usize {
        let b = self.src.as_bytes();
        loop {
            while end > start && b[end - 1].is_ascii_whitespace() {
                end -= 1;
            }
            match self
                .comments
                .iter()
                .find(|c| c.end == end && c.start >= start)
            {
                Some(c) => end = c.start,
                None => return end,
            }
        }
    }

    /// Lays out items between byte `lo` and `hi` with the comments there: each on its own line,
    /// comments in front of the item they precede or inside, or trailing on its line; one blank
    /// line kept where the source had at least one.
    fn sequence(&mut self, items: Vec<Item>, lo: usize, hi: usize) -> Vec<Doc> {
        // (start, end, doc, is_comment)
        let mut all: Vec<(usize, usize, Doc, bool)> = Vec::new();
        for (k, c) in self.comments.iter().enumerate() {
            if !self.used[k] && c.start >= lo && c.end <= hi {
                // A comment inside an item goes in front of it.
                let at = items
                    .iter()
                    .find(|it| it.start <= c.start && c.start < it.end)
                    .map(|it| it.start)
                    .unwrap_or(c.start);
                all.push((at, c.end, text(self.src[c.start..c.end].trim_end()), true));
            }
        }
        for (k, c) in self.comments.iter().enumerate() {
            if c.start >= lo && c.end <= hi {
                self.used[k] = true;
            }
        }
        for it in items {
            all.push((it.start, it.end, it.doc, false));
        }
        // Comments hoisted to an item's start sort before it; otherwise by position.
        all.sort_by_key(|(s, e, _, is_c)| (*s, !*is_c, *e));
        let mut out: Vec<Doc> = Vec::new();
        let mut prev_end: Option<usize> = None;
        let mut prev_line_end: Option<usize> = None;
        for (s, e, d, is_comment) in all {
            match prev_end {
                None => {}
                Some(pe) => {
                    let gap = &self.src[pe.min(s)..s.max(pe)];
                    let same_line = is_comment && !gap.contains('\n') && prev_line_end == Some(pe);
                    if same_line {
                        // The space before a trailing comment, marked with whether the source
                        // set it apart (two spaces or more: a column of comments to keep
                        // aligned); `align_trailing_comments` turns the mark into spaces.
                        let apart = gap.chars().filter(|c| *c == ' ' || *c == '\t').count() >= 2;
                        out.push(text(if apart {
                            trailing::ALIGNED
                        } else {
                            trailing::SINGLE
                        }));
                        out.push(d);
                        prev_end = Some(e);
                        continue;
                    }
                    out.push(Doc::Hard);
                    if gap.matches('\n').count() >= 2 {
                        out.push(Doc::Hard);
                    }
                }
            }
            out.push(d);
            prev_line_end = if is_comment { None } else { Some(e) };
            prev_end = Some(e);
        }
        out
    }

    fn block(&mut self, head: Doc, items: Vec<Item>, lo: usize, hi: usize) -> Doc {
        let inner = self.sequence(items, lo, hi);
        if inner.is_empty() {
            return cat(vec![head, text(" {}")]);
        }
        cat(vec![
            head,
            text(" {"),
            nest(cat(vec![Doc::Hard, cat(inner)])),
            Doc::Hard,
            text("}"),
        ])
    }

    fn stmts(&mut self, body: &[ast::Stmt]) -> Vec<Item> {
        body.iter()
            .map(|s| {
                let start = self.code_start(s.span.start as usize);
                let end = self.code_end(start, s.span.end as usize);
                let doc = self.stmt(s, end);
                Item { start, end, doc }
            })
            .collect()
    }

    fn meta(&self, meta: &[ast::MetaItem]) -> Doc {
        if meta.is_empty() {
            return text("");
        }
        // (The leading Line prints as the space before `{` when the group stays flat.)
        let items: Vec<Doc> = meta
            .iter()
            .map(|m| {
                let v = match &m.value {
                    ast::MetaValue::Str(s) => text(format!("\"{s}\"")),
                    ast::MetaValue::Range(r) => self.range(r),
                    ast::MetaValue::Expr(e) => self.expr(e, 0),
                };
                cat(vec![text(format!("{} ", m.key.name)), v])
            })
            .collect();
        // On the statement's line if it fits, else on the next line, one level in.
        group(nest(cat(vec![
            Doc::Line,
            text("{ "),
            group(nest(join(items, cat(vec![text(","), Doc::Line])))),
            text(" }"),
        ])))
    }

    fn index(&self, index: &Option<ast::IndexDim>) -> Doc {
        match index {
            None => text(""),
            Some(ast::IndexDim::Size(e)) => cat(vec![text("["), self.expr(e, 0), text("]")]),
            Some(ast::IndexDim::Named { var, range }) => cat(vec![
                text(format!("[{} in ", var.name)),
                self.range(range),
                text("]"),
            ]),
        }
    }

    fn ty(ty: &Option<ast::Ty>) -> &'static str {
        match ty {
            Some(ast::Ty::Bool) => ": bool",
            Some(ast::Ty::Num) => ": num",
            None => "",
        }
    }

    fn range(&self, r: &ast::Range) -> Doc {
        // `1. ..2` keeps its space: `1...2` would read as `1 .. .2`.
        let start_ends_in_dot = matches!(r.start.kind, ExprKind::Number(_))
            && self.slice(r.start.span).trim_end().ends_with('.');
        cat(vec![
            self.expr(&r.start, 6),
            text(if start_ends_in_dot { " .." } else { ".." }),
            self.expr(&r.end, 6),
        ])
    }

    fn path(&self, p: &ast::Path) -> Doc {
        let mut v = Vec::new();
        for (k, s) in p.segments.iter().enumerate() {
            if k > 0 {
                v.push(text("."));
            }
            v.push(text(s.name.name.clone()));
            for i in &s.indices {
                v.push(text("["));
                v.push(self.expr(i, 0));
                v.push(text("]"));
            }
        }
        cat(v)
    }

    /// `input|output|state|let name[index]: ty = value { meta }`.
    fn port_like(
        &self,
        keyword: &str,
        name: &ast::Ident,
        index: &Option<ast::IndexDim>,
        ty: &Option<ast::Ty>,
        value: Option<&ast::Expr>,
        meta: &[ast::MetaItem],
    ) -> Doc {
        let head = cat(vec![
            text(format!("{keyword} {}", name.name)),
            self.index(index),
            text(Self::ty(ty)),
        ]);
        let decl = match value {
            Some(e) => self.assigned(head, self.expr(e, 0)),
            None => head,
        };
        cat(vec![decl, self.meta(meta)])
    }

    /// `name = value`: a long value breaks inside itself, never right after the `=`.
    fn assigned(&self, head: Doc, value: Doc) -> Doc {
        cat(vec![head, text(" = "), value])
    }

    fn stmt(&mut self, s: &ast::Stmt, end: usize) -> Doc {
        let n = |id: &ast::Ident| id.name.clone();
        match &s.kind {
            StmtKind::Param {
                name,
                dims,
                init,
                meta,
            } => {
                let mut head = vec![text(format!("param {}", n(name)))];
                for d in dims {
                    head.extend([text("["), self.expr(d, 0), text("]")]);
                }
                let value = match init {
                    ast::ParamInit::Expr(e) => self.expr(e, 0),
                    ast::ParamInit::Array(a) => self.array(a),
                    ast::ParamInit::Load { path, .. } => text(format!("load(\"{path}\")")),
                };
                cat(vec![self.assigned(cat(head), value), self.meta(meta)])
            }
            StmtKind::Const { name, value } => {
                self.assigned(text(format!("const {}", n(name))), self.expr(value, 0))
            }
            StmtKind::Input {
                name,
                index,
                ty,
                default,
                meta,
            } => self.port_like("input", name, index, ty, default.as_ref(), meta),
            StmtKind::Output {
                name,
                index,
                value,
                meta,
            } => self.port_like("output", name, index, &None, Some(value), meta),
            StmtKind::State {
                name,
                index,
                ty,
                init,
                meta,
            } => self.port_like("state", name, index, ty, Some(init), meta),
            StmtKind::Let {
                name,
                index,
                cols: None,
                ty,
                value,
                meta,
            } => self.port_like("let", name, index, ty, Some(value), meta),
            StmtKind::Let {
                name,
                index,
                cols: Some(cols),
                ty,
                value,
                meta,
            } => {
                let head = cat(vec![
                    text(format!("let {}", name.name)),
                    self.index(index),
                    self.index(&Some((**cols).clone())),
                    text(Self::ty(ty)),
                ]);
                cat(vec![
                    self.assigned(head, self.expr(value, 0)),
                    self.meta(meta),
                ])
            }
            StmtKind::Node {
                name,
                index,
                circuit,
                args,
                settings,
            } => {
                let head = cat(vec![text(format!("node {}", n(name))), self.index(index)]);
                let args: Vec<Doc> = args
                    .iter()
                    .map(|a| {
                        cat(vec![
                            text(format!("{} = ", a.name.name)),
                            self.expr(&a.value, 0),
                        ])
                    })
                    .collect();
                let call = cat(vec![
                    text(format!("{}(", circuit.name)),
                    self.list(args),
                    text(")"),
                ]);
                let mut v = vec![group(cat(vec![head, text(" = "), call]))];
                if !settings.is_empty() {
                    let s: Vec<Doc> = settings
                        .iter()
                        .map(|s| match s {
                            ast::NodeSetting::Dt { value, .. } => {
                                cat(vec![text("dt = "), self.expr(value, 0)])
                            }
                            ast::NodeSetting::Integrator { name, .. } => {
                                text(format!("integrator = {}", name.name))
                            }
                        })
                        .collect();
                    v.push(text(" { "));
                    v.push(join(s, text(", ")));
                    v.push(text(" }"));
                }
                cat(v)
            }
            StmtKind::Delay {
                name,
                len,
                len_unit,
                source,
                init,
            } => {
                let unit = len_unit.map_or(String::new(), |u| format!(" {}", u.name()));
                let head = cat(vec![
                    text(format!("delay {}[", n(name))),
                    self.expr(len, 0),
                    text(format!("{unit}]")),
                ]);
                let mut v = vec![self.assigned(head, self.expr(source, 0))];
                if let Some(i) = init {
                    v.extend([text(" init "), self.expr(i, 0)]);
                }
                cat(v)
            }
            StmtKind::Enum { name, variants } => {
                let v: Vec<String> = variants.iter().map(|v| v.name.clone()).collect();
                text(format!("enum {} {{ {} }}", n(name), v.join(", ")))
            }
            StmtKind::Dt(e) => cat(vec![text("dt = "), self.expr(e, 0)]),
            StmtKind::Integrator(id) => text(format!("integrator = {}", id.name)),
            StmtKind::For { var, range, body } => {
                let head = cat(vec![
                    text(format!("for {} in ", var.name)),
                    self.range(range),
                ]);
                let items = self.stmts(body);
                let lo = self.code_start(s.span.start as usize);
                self.block(head, items, lo, end)
            }
            StmtKind::Then(body) => {
                let items = self.stmts(body);
                let lo = self.code_start(s.span.start as usize);
                self.block(text("then"), items, lo, end)
            }
            StmtKind::If { cond, then, else_ } => {
                let lo = self.code_start(s.span.start as usize);
                let head = cat(vec![text("if "), self.expr(cond, 0)]);
                let items = self.stmts(then);
                // The `then` block ends at its `}`: a comment after it (before or inside
                // `else {`) belongs to the `else` block.
                let mut after_then = items.last().map_or(cond.span.end as usize, |it| it.end);
                if items.is_empty() {
                    after_then = self.code_start(after_then) + 1; // past the `{`
                }
                let mid = if else_.is_empty() {
                    end
                } else {
                    self.code_start(after_then)
                };
                let first = self.block(head, items, lo, mid);
                if else_.is_empty() {
                    return first;
                }
                let items = self.stmts(else_);
                let second = self.block(text(" else"), items, mid, end);
                cat(vec![first, second])
            }
            StmtKind::On { cond, body } => {
                let items = self.stmts(body);
                let lo = self.code_start(s.span.start as usize);
                let head = cat(vec![text("on "), self.expr(cond, 0)]);
                self.block(head, items, lo, end)
            }
            StmtKind::Ode { coef, target, rhs } => {
                let mut head = Vec::new();
                if let Some(c) = coef {
                    // The grammar takes a primary there (`ode_coef = { primary }`).
                    head.extend([self.expr(c, 10), text(" * ")]);
                }
                head.extend([text("d("), self.path(target), text(")/dt")]);
                self.assigned(cat(head), self.expr(rhs, 0))
            }
            StmtKind::Next { target, rhs } => self.assigned(
                cat(vec![self.path(target), text("(t+1)")]),
                self.expr(rhs, 0),
            ),
            StmtKind::Wire { target, value } => {
                self.assigned(self.path(target), self.expr(value, 0))
            }
        }
    }

    /// Comma-separated, breaking after the commas (all or none) when too long.
    fn list(&self, items: Vec<Doc>) -> Doc {
        if items.is_empty() {
            return text("");
        }
        group(cat(vec![
            nest(cat(vec![
                Doc::Soft,
                join(items, cat(vec![text(","), Doc::Line])),
            ])),
            Doc::Soft,
        ]))
    }

    fn array(&self, a: &ast::ArrayLit) -> Doc {
        let items: Vec<Doc> = a
            .elems
            .iter()
            .map(|e| match e {
                ast::ArrayElem::Array(inner) => self.array(inner),
                ast::ArrayElem::Expr(x) => self.expr(x, 0),
            })
            .collect();
        cat(vec![text("["), self.list(items), text("]")])
    }

    /// Precedence levels: 1 if, 2 or, 3 and, 4 not, 5 comparison, 6 sum, 7 product, 8 unary
    /// minus, 9 power, 10 primary.
    fn expr(&self, e: &ast::Expr, min: u8) -> Doc {
        let (prec, d) = self.expr_inner(e);
        if prec < min {
            cat(vec![text("("), d, text(")")])
        } else {
            d
        }
    }

    fn expr_inner(&self, e: &ast::Expr) -> (u8, Doc) {
        use ast::BinaryOp as B;
        match &e.kind {
            ExprKind::Number(_) => (10, text(self.slice(e.span).trim())),
            ExprKind::Bool(b) => (10, text(if *b { "true" } else { "false" })),
            ExprKind::Path(p) => (10, self.path(p)),
            ExprKind::Call { func, args } => {
                let args: Vec<Doc> = args.iter().map(|a| self.expr(a, 0)).collect();
                (
                    10,
                    cat(vec![
                        text(format!("{}(", func.name)),
                        self.list(args),
                        text(")"),
                    ]),
                )
            }
            ExprKind::Sum { var, range, body } => (
                10,
                group(cat(vec![
                    text(format!("sum({} in ", var.name)),
                    self.range(range),
                    text(":"),
                    nest(cat(vec![Doc::Line, self.expr(body, 0)])),
                    text(")"),
                ])),
            ),
            ExprKind::Unary { op, operand } => match op {
                ast::UnaryOp::Neg => (8, cat(vec![text("-"), self.expr(operand, 9)])),
                ast::UnaryOp::Not => (4, cat(vec![text("not "), self.expr(operand, 5)])),
            },
            ExprKind::If { cond, then, else_ } => {
                // `if a then x else if b then y else z`: the else-if chain stays at one level.
                // An `if` inside a `then` keeps its parentheses (the parser does not need them).
                let branch = |x: &ast::Expr| match x.kind {
                    ExprKind::If { .. } => cat(vec![text("("), self.expr(x, 0), text(")")]),
                    _ => self.expr(x, 0),
                };
                if !matches!(else_.kind, ExprKind::If { .. }) {
                    let body = vec![
                        Doc::Line,
                        text("then "),
                        branch(then),
                        Doc::Line,
                        text("else "),
                        self.expr(else_, 0),
                    ];
                    return (
                        1,
                        group(cat(vec![text("if "), self.expr(cond, 0), nest(cat(body))])),
                    );
                }
                // An else-if chain: one line per `else if c then x`.
                let mut head = vec![
                    text("if "),
                    self.expr(cond, 0),
                    text(" then "),
                    branch(then),
                ];
                let mut body = Vec::new();
                let mut rest = else_;
                while let ExprKind::If { cond, then, else_ } = &rest.kind {
                    body.extend([
                        Doc::Line,
                        text("else if "),
                        self.expr(cond, 0),
                        text(" then "),
                        branch(then),
                    ]);
                    rest = else_;
                }
                body.extend([Doc::Line, text("else "), self.expr(rest, 0)]);
                head.push(nest(cat(body)));
                (1, group(cat(head)))
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let p = match op {
                    B::Or => 2,
                    B::And => 3,
                    B::Eq | B::Ne | B::Lt | B::Le | B::Gt | B::Ge => 5,
                    B::Add | B::Sub => 6,
                    B::Mul | B::Div | B::Rem => 7,
                    B::Pow => 9,
                };
                if *op == B::Pow {
                    // power = primary ^ unary
                    return (
                        9,
                        cat(vec![self.expr(lhs, 10), text(" ^ "), self.expr(rhs, 8)]),
                    );
                }
                // Left-associative chains print flat; the right operand needs a higher level.
                // A comparison takes sums on both sides (no chains).
                let (lmin, rmin) = if p == 5 { (6, 6) } else { (p, p + 1) };
                let chain = self.chain(e, *op, p, lmin, rmin);
                (p, chain)
            }
        }
    }

    /// `a + b - c`: one group, breaking before each operator of this level.
    fn chain(&self, e: &ast::Expr, _op: ast::BinaryOp, p: u8, lmin: u8, rmin: u8) -> Doc {
        let mut parts: Vec<(Option<&'static str>, Doc)> = Vec::new();
        let mut cur = e;
        let mut rights = Vec::new();
        // Walk down the left spine while it is the same precedence level (left associative).
        loop {
            match &cur.kind {
                ExprKind::Binary { op, lhs, rhs } if level(*op) == p && p != 5 && p != 9 => {
                    rights.push((op.symbol(), rhs));
                    cur = lhs;
                }
                ExprKind::Binary { op, lhs, rhs }
                    if p == 5 && level(*op) == 5 && rights.is_empty() =>
                {
                    rights.push((op.symbol(), rhs));
                    cur = lhs;
                    break;
                }
                _ => break,
            }
        }
        parts.push((None, self.expr(cur, lmin)));
        for (sym, r) in rights.into_iter().rev() {
            parts.push((Some(sym), self.expr(r, rmin)));
        }
        // A sum that does not fit breaks before every one of its top-level `+` and `-`: one
        // term per line, as coupling terms are written (never in the middle of a term).
        if p == 6 {
            let mut it = parts.into_iter();
            let head = it.next().map(|(_, d)| d).unwrap_or_else(|| text(""));
            let mut v = Vec::new();
            for (sym, d) in it {
                v.extend([Doc::Line, text(format!("{} ", sym.unwrap_or("+"))), d]);
            }
            return group(cat(vec![head, nest(cat(v))]));
        }
        // Fill: each operator breaks only when its operand does not fit on the line.
        let mut v = Vec::new();
        for (sym, d) in parts {
            match sym {
                None => v.push(d),
                Some(s) => v.push(Doc::Op(s.to_string(), Box::new(d))),
            }
        }
        let head = v.remove(0);
        cat(vec![head, nest(cat(v))])
    }
}

fn level(op: ast::BinaryOp) -> u8 {
    use ast::BinaryOp as B;
    match op {
        B::Or => 2,
        B::And => 3,
        B::Eq | B::Ne | B::Lt | B::Le | B::Gt | B::Ge => 5,
        B::Add | B::Sub => 6,
        B::Mul | B::Div | B::Rem => 7,
        B::Pow => 9,
    }
}

fn join(items: Vec<Doc>, sep: Doc) -> Doc {
    let mut v = Vec::new();
    for (k, d) in items.into_iter().enumerate() {
        if k > 0 {
            v.push(sep.clone());
        }
        v.push(d);
    }
    cat(v)
}

/// Formats a whole file. A file that does not parse is the parser's diagnostic.
pub fn format(src: &str) -> Result<String, Diagnostic> {
    let file = parse(0, src)?;
    let comments = comments(src);
    let mut p = Printer {
        src,
        used: vec![false; comments.len()],
        comments,
    };
    let mut items: Vec<Item> = Vec::new();
    for i in &file.imports {
        let start = p.code_start(i.span.start as usize);
        let end = p.code_end(start, i.span.end as usize);
        items.push(Item {
            start,
            end,
            doc: text(format!("import \"{}\"", i.path)),
        });
    }
    for s in &file.consts {
        let start = p.code_start(s.span.start as usize);
        let end = p.code_end(start, s.span.end as usize);
        let doc = p.stmt(s, end);
        items.push(Item { start, end, doc });
    }
    for f in &file.functions {
        let start = p.code_start(f.span.start as usize);
        let end = p.code_end(start, f.span.end as usize);
        let params: Vec<&str> = f.params.iter().map(|x| x.name.as_str()).collect();
        let head = text(format!("fn {}({})", f.name.name, params.join(", ")));
        let body = p.expr(&f.body, 0);
        let doc = p.assigned(head, body);
        items.push(Item { start, end, doc });
    }
    for c in &file.circuits {
        let start = p.code_start(c.span.start as usize);
        let end = c.span.end as usize;
        let body = p.stmts(&c.body);
        let doc = p.block(text(format!("circuit {}", c.name.name)), body, start, end);
        items.push(Item { start, end, doc });
    }
    for t in &file.tests {
        let start = p.code_start(t.span.start as usize);
        let end = t.span.end as usize;
        let mut body = p.stmts(&t.body);
        for s in &t.settings {
            let (a, b, doc) = p.setting(s);
            let a = p.code_start(a);
            let b = p.code_end(a, b);
            body.push(Item {
                start: a,
                end: b,
                doc,
            });
        }
        body.sort_by_key(|it| it.start);
        let doc = p.block(text(format!("test {}", t.name.name)), body, start, end);
        items.push(Item { start, end, doc });
    }
    items.sort_by_key(|it| it.start);
    // Top-level items keep the blank lines the source had between them (at most one).
    let seq = p.sequence(items, 0, src.len());
    let out = render(&cat(seq), 0);
    let lines: Vec<&str> = out.lines().map(str::trim_end).collect();
    let mut out = trailing::align_trailing_comments(&lines).join("\n");
    out.push('\n');
    Ok(out)
}
