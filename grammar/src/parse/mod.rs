//! Text to AST. **The only module that names pest types**: pest `Pairs` become [`ast`] nodes and
//! pest errors become [`Diagnostic`]s here, and nothing from pest leaves this file.

use pest::Parser as _;
use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;

use crate::ast::*;
use crate::diagnostic::{Code, Diagnostic};
mod rule_names;
use crate::span::{SourceId, Span};
pub use rule_names::RESERVED;

#[derive(pest_derive::Parser)]
#[grammar = "../circuit.pest"]
struct CircuitParser;

/// Largest accepted source file.
pub const MAX_SOURCE_BYTES: usize = 4 << 20;
/// Deepest accepted bracket nesting (`(`, `[`, `{` together).
pub const MAX_BRACKET_DEPTH: usize = 48;
/// Deepest accepted expression tree (operands of one operator chain count one level each).
pub const MAX_EXPR_DEPTH: u32 = 200;
/// Budget of recursive calls of the AST builder.
const MAX_BUILD_DEPTH: u32 = 1000;

/// Parses one `.circuit` file. Stops at the first syntax error.
pub fn parse(source: SourceId, text: &str) -> Result<File, Diagnostic> {
    if text.len() > MAX_SOURCE_BYTES {
        return Err(Diagnostic::error(
            Code::TooLarge,
            format!(
                "source file is {} bytes; the limit is {} bytes",
                text.len(),
                MAX_SOURCE_BYTES
            ),
            Span::new(source, 0, 0),
        ));
    }
    prescan_nesting(source, text)?;
    let mut pairs =
        CircuitParser::parse(Rule::file, text).map_err(|e| convert_error(source, text, e))?;
    let file_pair = pairs.next().ok_or_else(|| {
        Diagnostic::error(Code::Syntax, "empty parse result", Span::new(source, 0, 0))
    })?;
    let mut b = Builder { source, depth: 0 };
    b.file(file_pair)
}

/// Rejects runaway bracket nesting before pest sees it, with a precise span.
fn prescan_nesting(source: SourceId, text: &str) -> Result<(), Diagnostic> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                    i += 1;
                }
                i += 2;
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_BRACKET_DEPTH {
                    return Err(Diagnostic::error(
                        Code::TooDeep,
                        format!("brackets are nested more than {MAX_BRACKET_DEPTH} levels deep"),
                        Span::new(source, i, i + 1),
                    )
                    .with_label_text("too deep here")
                    .with_hint("split the expression into named `let` definitions"));
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

fn convert_error(source: SourceId, text: &str, e: pest::error::Error<Rule>) -> Diagnostic {
    let (start, end) = match e.location {
        InputLocation::Pos(p) => (p, p),
        InputLocation::Span((s, e)) => (s, e),
    };
    let found = describe_found(text, start);
    let tok_end = if end > start {
        end
    } else {
        start + found_len(text, start)
    };
    let span = Span::new(source, start, tok_end);
    match e.variant {
        ErrorVariant::ParsingError {
            positives,
            negatives,
        } => {
            let expected = rule_names::expected_list(&positives);
            let mut msg = if expected.is_empty() {
                format!("unexpected {found}")
            } else {
                format!("expected {expected}, found {found}")
            };
            if !negatives.is_empty() && expected.is_empty() {
                msg = format!("unexpected {found}");
            }
            let mut d = Diagnostic::error(Code::Syntax, msg, span).with_label_text(
                if expected.is_empty() {
                    "not expected here".to_string()
                } else {
                    format!("expected {expected}")
                },
            );
            if let Some(h) = rule_names::hint_for(&positives, text, start) {
                d = d.with_hint(h);
            }
            d
        }
        ErrorVariant::CustomError { message } => Diagnostic::error(
            Code::TooDeep,
            format!("the parser gave up: {message}"),
            span,
        )
        .with_hint("the file is nested too deeply or is pathologically ambiguous"),
    }
}

fn found_len(text: &str, at: usize) -> usize {
    let rest = text.get(at..).unwrap_or("");
    let mut chars = rest.chars();
    match chars.next() {
        None => 0,
        Some(c) if c.is_alphanumeric() || c == '_' => rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len()),
        Some(c) => c.len_utf8(),
    }
}

fn describe_found(text: &str, at: usize) -> String {
    let rest = text.get(at..).unwrap_or("");
    match rest.chars().next() {
        None => "end of file".to_string(),
        Some('\n') | Some('\r') => "end of line".to_string(),
        Some(c) if c.is_control() => format!("the control character {c:?}"),
        Some(_) => {
            let tok: String = rest[..found_len(text, at)].chars().take(24).collect();
            format!("`{tok}`")
        }
    }
}

struct Builder {
    source: SourceId,
    depth: u32,
}

type R<T> = Result<T, Diagnostic>;

fn is_punct(r: Rule) -> bool {
    matches!(
        r,
        Rule::lbrace
            | Rule::rbrace
            | Rule::lparen
            | Rule::rparen
            | Rule::lbracket
            | Rule::rbracket
            | Rule::comma
            | Rule::dotdot
            | Rule::dot
            | Rule::colon
            | Rule::semicolon
            | Rule::assign
            | Rule::EOI
    ) || rule_names::is_keyword(r)
}

/// The meaningful children of a pair: punctuation and keywords dropped.
fn kids(p: Pair<'_, Rule>) -> Vec<Pair<'_, Rule>> {
    p.into_inner().filter(|c| !is_punct(c.as_rule())).collect()
}

impl Builder {
    fn span(&self, p: &Pair<'_, Rule>) -> Span {
        let s = p.as_span();
        Span::new(self.source, s.start(), s.end())
    }

    fn enter(&mut self, span: Span) -> R<()> {
        self.depth += 1;
        if self.depth > MAX_BUILD_DEPTH {
            return Err(too_deep(span));
        }
        Ok(())
    }

    fn file(&mut self, p: Pair<'_, Rule>) -> R<File> {
        let mut file = File {
            imports: Vec::new(),
            consts: Vec::new(),
            functions: Vec::new(),
            circuits: Vec::new(),
            tests: Vec::new(),
        };
        for item in kids(p) {
            match item.as_rule() {
                Rule::import => {
                    let span = self.span(&item);
                    let (docs, rest) = self.docs(item);
                    let path = rest
                        .into_iter()
                        .find(|c| c.as_rule() == Rule::string)
                        .map(string_value);
                    file.imports.push(Import {
                        docs,
                        path: path.unwrap_or_default(),
                        span,
                    });
                }
                Rule::circuit => file.circuits.push(self.circuit(item)?),
                Rule::test_block => file.tests.push(self.test_block(item)?),
                Rule::file_const => file.consts.push(self.stmt(item)?),
                Rule::fn_decl => file.functions.push(self.function(item)?),
                _ => {}
            }
        }
        Ok(file)
    }

    fn docs<'a>(&self, p: Pair<'a, Rule>) -> (Vec<String>, Vec<Pair<'a, Rule>>) {
        let mut docs = Vec::new();
        let mut rest = Vec::new();
        for c in kids(p) {
            if c.as_rule() == Rule::doc {
                let text = c.into_inner().next().map(|t| t.as_str()).unwrap_or("");
                docs.push(
                    text.strip_prefix(' ')
                        .unwrap_or(text)
                        .trim_end()
                        .to_string(),
                );
            } else {
                rest.push(c);
            }
        }
        (docs, rest)
    }

    fn ident(&self, p: Pair<'_, Rule>) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(&p),
        }
    }

    fn circuit(&mut self, p: Pair<'_, Rule>) -> R<Circuit> {
        let span = self.span(&p);
        let (docs, rest) = self.docs(p);
        let mut it = rest.into_iter();
        let name = self.ident(it.next().ok_or_else(|| internal(span))?);
        let body = it.map(|s| self.stmt(s)).collect::<R<Vec<_>>>()?;
        Ok(Circuit {
            docs,
            name,
            body,
            span,
        })
    }

    fn function(&mut self, p: Pair<'_, Rule>) -> R<Function> {
        let span = self.span(&p);
        let (docs, rest) = self.docs(p);
        let mut it = rest.into_iter().filter(|c| {
            !matches!(
                c.as_rule(),
                Rule::kw_fn
                    | Rule::lparen
                    | Rule::rparen
                    | Rule::comma
                    | Rule::assign
                    | Rule::semicolon
            )
        });
        let name = self.ident(it.next().ok_or_else(|| internal(span))?);
        let mut params = Vec::new();
        let mut body = None;
        for c in it {
            match c.as_rule() {
                Rule::ident => params.push(self.ident(c)),
                Rule::expr => body = Some(self.expr(c)?),
                _ => {}
            }
        }
        Ok(Function {
            docs,
            name,
            params,
            body: body.ok_or_else(|| internal(span))?,
            span,
        })
    }

    fn test_block(&mut self, p: Pair<'_, Rule>) -> R<Test> {
        let span = self.span(&p);
        let (docs, rest) = self.docs(p);
        let mut it = rest.into_iter();
        let name = self.ident(it.next().ok_or_else(|| internal(span))?);
        let mut body = Vec::new();
        let mut settings = Vec::new();
        for c in it {
            match c.as_rule() {
                Rule::stmt => body.push(self.stmt(c)?),
                Rule::test_setting => settings.push(self.test_setting(c)?),
                _ => {}
            }
        }
        Ok(Test {
            docs,
            name,
            body,
            settings,
            span,
        })
    }

    fn test_setting(&mut self, p: Pair<'_, Rule>) -> R<TestSetting> {
        let outer = self.span(&p);
        let (_, rest) = self.docs(p);
        let s = rest.into_iter().next().ok_or_else(|| internal(outer))?;
        let span = self.span(&s);
        let rule = s.as_rule();
        let raw: Vec<Pair<'_, Rule>> = s.into_inner().collect();
        let has = |r: Rule| raw.iter().any(|c| c.as_rule() == r);
        let mut k = raw.iter().filter(|c| !is_punct(c.as_rule())).cloned();
        Ok(match rule {
            Rule::steps_setting => {
                TestSetting::Steps(self.expr(k.next().ok_or_else(|| internal(span))?)?)
            }
            Rule::expect_stmt => {
                let measure = self.ident(k.next().ok_or_else(|| internal(span))?);
                let mut signals = Vec::new();
                let (mut event, mut from, mut to, mut at, mut range) =
                    (None, None, None, None, None);
                let mut range_units = [None, None];
                let mut equals = None;
                let mut seen_measure = false;
                for c in raw.iter() {
                    match c.as_rule() {
                        Rule::ident if !seen_measure => seen_measure = true,
                        Rule::signal => signals.push(self.ident(c.clone())),
                        Rule::expect_event => {
                            for p in c.clone().into_inner() {
                                match p.as_rule() {
                                    Rule::ident => event = Some(self.ident(p)),
                                    Rule::signal => signals.push(self.ident(p)),
                                    _ => {}
                                }
                            }
                        }
                        Rule::expect_window => {
                            let mut last_kw = None;
                            for w in c.clone().into_inner() {
                                match w.as_rule() {
                                    Rule::expr | Rule::sum => {
                                        let e = Some(self.expr(w)?);
                                        match last_kw {
                                            Some(Rule::kw_from) => from = e,
                                            Some(Rule::kw_to) => to = e,
                                            _ => at = e,
                                        }
                                    }
                                    r => last_kw = Some(r),
                                }
                            }
                        }
                        Rule::expect_range => {
                            let rs = self.span(c);
                            let mut bounds = Vec::new();
                            for b in c.clone().into_inner() {
                                if b.as_rule() == Rule::expect_bound {
                                    let (e, u) = self.expect_bound(b)?;
                                    range_units[bounds.len().min(1)] = u;
                                    bounds.push(e);
                                }
                            }
                            let mut it = bounds.into_iter();
                            let (Some(start), Some(end)) = (it.next(), it.next()) else {
                                return Err(internal(rs));
                            };
                            range = Some(Range {
                                start,
                                end,
                                span: rs,
                            });
                        }
                        Rule::expect_equals => equals = Some(self.expect_equals(c.clone())?),
                        _ => {}
                    }
                }
                if range.is_none() && equals.is_none() {
                    return Err(internal(span));
                }
                TestSetting::Expect {
                    measure,
                    event,
                    signals,
                    from,
                    to,
                    at,
                    range,
                    range_units,
                    equals,
                    span,
                }
            }
            Rule::snapshot_setting => {
                if has(Rule::kw_none) {
                    TestSetting::Snapshot(None, span)
                } else {
                    TestSetting::Snapshot(
                        Some(self.expr(k.next().ok_or_else(|| internal(span))?)?),
                        span,
                    )
                }
            }
            Rule::tolerance_setting => {
                let kind = self.ident(k.next().ok_or_else(|| internal(span))?);
                TestSetting::Tolerance {
                    kind,
                    value: self.expr(k.next().ok_or_else(|| internal(span))?)?,
                }
            }
            Rule::inputs_setting => {
                let path = k.next().map(string_value).unwrap_or_default();
                TestSetting::Inputs { path, span }
            }
            _ => return Err(internal(span)),
        })
    }

    fn stmts<'a>(&mut self, pairs: impl Iterator<Item = Pair<'a, Rule>>) -> R<Vec<Stmt>> {
        pairs
            .filter(|p| p.as_rule() == Rule::stmt)
            .map(|s| self.stmt(s))
            .collect()
    }

    fn stmt(&mut self, p: Pair<'_, Rule>) -> R<Stmt> {
        let outer = self.span(&p);
        self.enter(outer)?;
        let (docs, rest) = self.docs(p);
        let body = rest.into_iter().next().ok_or_else(|| internal(outer))?;
        let span = self.span(&body);
        let rule = body.as_rule();
        let mut k = kids(body).into_iter();
        let mut next = || k.next().ok_or_else(|| internal(span));
        let kind = match rule {
            Rule::param_decl => {
                let name = self.ident(next()?);
                let dims = kids(next()?)
                    .into_iter()
                    .map(|e| self.expr(e))
                    .collect::<R<Vec<_>>>()?;
                let init = next()?;
                if init.as_rule() == Rule::ty_annot {
                    return Err(Diagnostic::error(
                        Code::TypeMismatch,
                        format!("parameters are numbers: `param {}` cannot have a type", name.name),
                        self.span(&init),
                    )
                    .with_label_text("parameters take no type")
                    .with_hint(
                        "write `param on = 1` and test `on != 0` (a switch), or use an `input` of type `bool`",
                    ));
                }
                let init = match init.as_rule() {
                    Rule::load_call => {
                        let s = self.span(&init);
                        let path = kids(init)
                            .into_iter()
                            .next()
                            .map(string_value)
                            .unwrap_or_default();
                        ParamInit::Load { path, span: s }
                    }
                    Rule::array_lit => ParamInit::Array(self.array(init)?),
                    _ => ParamInit::Expr(self.expr(init)?),
                };
                let meta = match k.next() {
                    Some(m) => self.port_meta(m)?,
                    None => Vec::new(),
                };
                StmtKind::Param {
                    name,
                    dims,
                    init,
                    meta,
                }
            }
            Rule::const_decl => StmtKind::Const {
                name: self.ident(next()?),
                value: self.expr(next()?)?,
            },
            Rule::input_decl => {
                let name = self.ident(next()?);
                let index = self.index_dims(next()?)?;
                let mut ty = None;
                let mut default = None;
                let mut meta = Vec::new();
                for c in k.by_ref() {
                    match c.as_rule() {
                        Rule::ty_annot => ty = Some(ty_of(c)),
                        Rule::port_meta => meta = self.port_meta(c)?,
                        _ => default = Some(self.expr(c)?),
                    }
                }
                StmtKind::Input {
                    name,
                    index,
                    ty,
                    default,
                    meta,
                }
            }
            Rule::output_decl => {
                let name = self.ident(next()?);
                let index = self.index_dims(next()?)?;
                let value = self.expr(next()?)?;
                let meta = match k.next() {
                    Some(m) => self.port_meta(m)?,
                    None => Vec::new(),
                };
                StmtKind::Output {
                    name,
                    index,
                    value,
                    meta,
                }
            }
            Rule::state_decl | Rule::let_decl => {
                let name = self.ident(next()?);
                let index = self.index_dims(next()?)?;
                let mut ty = None;
                let mut value = None;
                let mut meta = Vec::new();
                let mut cols = None;
                for c in k.by_ref() {
                    match c.as_rule() {
                        Rule::ty_annot => ty = Some(ty_of(c)),
                        Rule::let_cols => cols = self.index_dims(c)?.map(Box::new),
                        Rule::port_meta => meta = self.port_meta(c)?,
                        _ => value = Some(self.expr(c)?),
                    }
                }
                let value = value.ok_or_else(|| internal(span))?;
                if rule == Rule::state_decl {
                    StmtKind::State {
                        name,
                        index,
                        ty,
                        init: value,
                        meta,
                    }
                } else {
                    StmtKind::Let {
                        name,
                        index,
                        cols,
                        ty,
                        value,
                        meta,
                    }
                }
            }
            Rule::node_decl => {
                let name = self.ident(next()?);
                let index = self.index_dims(next()?)?;
                let circuit = self.ident(next()?);
                let mut args = Vec::new();
                let mut settings = Vec::new();
                for a in k.by_ref() {
                    if a.as_rule() == Rule::node_settings {
                        for st in kids(a) {
                            let sspan = self.span(&st);
                            let rule = st.as_rule();
                            let Some(v) = kids(st).into_iter().next() else {
                                return Err(internal(span));
                            };
                            settings.push(if rule == Rule::dt_setting {
                                NodeSetting::Dt {
                                    value: self.expr(v)?,
                                    span: sspan,
                                }
                            } else {
                                NodeSetting::Integrator {
                                    name: self.ident(v),
                                    span: sspan,
                                }
                            });
                        }
                        continue;
                    }
                    let mut ak = kids(a).into_iter();
                    let an = self.ident(ak.next().ok_or_else(|| internal(span))?);
                    let av = self.expr(ak.next().ok_or_else(|| internal(span))?)?;
                    args.push(Arg {
                        name: an,
                        value: av,
                    });
                }
                StmtKind::Node {
                    name,
                    index,
                    circuit,
                    args,
                    settings,
                }
            }
            Rule::delay_decl => {
                let name = self.ident(next()?);
                let len_pair = next()?;
                let (len, len_unit) = if len_pair.as_rule() == Rule::delay_time {
                    let mut parts = len_pair.into_inner();
                    let e = parts.next().ok_or_else(|| internal(span))?;
                    let u = parts.next().ok_or_else(|| internal(span))?;
                    let unit = if u.as_str() == "ms" {
                        crate::ast::TimeUnit::Ms
                    } else {
                        crate::ast::TimeUnit::S
                    };
                    (self.expr(e)?, Some(unit))
                } else {
                    (self.expr(len_pair)?, None)
                };
                let source = self.expr(next()?)?;
                let init = match k.next() {
                    Some(e) => Some(self.expr(e)?),
                    None => None,
                };
                StmtKind::Delay {
                    name,
                    len,
                    len_unit,
                    source,
                    init,
                }
            }
            Rule::enum_decl => {
                let name = self.ident(next()?);
                let variants = k.by_ref().map(|v| self.ident(v)).collect();
                StmtKind::Enum { name, variants }
            }
            Rule::dt_setting => StmtKind::Dt(self.expr(next()?)?),
            Rule::integrator_setting => StmtKind::Integrator(self.ident(next()?)),
            Rule::for_stmt => {
                let var = self.ident(next()?);
                let range = self.range(next()?)?;
                let body = self.stmts(k.by_ref())?;
                StmtKind::For { var, range, body }
            }
            Rule::then_block => StmtKind::Then(self.stmts(k.by_ref())?),
            Rule::if_block => {
                let cond = self.expr(next()?)?;
                let (mut then, mut else_) = (Vec::new(), Vec::new());
                for c in k.by_ref() {
                    match c.as_rule() {
                        Rule::if_then => then = self.stmts(c.into_inner())?,
                        Rule::if_else => else_ = self.stmts(c.into_inner())?,
                        _ => {}
                    }
                }
                StmtKind::If { cond, then, else_ }
            }
            Rule::on_block => {
                let first = next()?;
                let first = if first.as_rule() == Rule::kw_on {
                    next()?
                } else {
                    first
                };
                let cond = self.expr(first)?;
                StmtKind::On {
                    cond,
                    body: self.stmts(k.by_ref())?,
                }
            }
            Rule::ode_eq => {
                let first = next()?;
                let (coef, target) = if first.as_rule() == Rule::ode_coef {
                    let c = kids(first)
                        .into_iter()
                        .next()
                        .ok_or_else(|| internal(span))?;
                    (Some(self.expr(c)?), self.path(next()?)?)
                } else {
                    (None, self.path(first)?)
                };
                StmtKind::Ode {
                    coef,
                    target,
                    rhs: self.expr(next()?)?,
                }
            }
            Rule::next_eq => StmtKind::Next {
                target: self.path(next()?)?,
                rhs: self.expr(next()?)?,
            },
            Rule::wire_stmt => StmtKind::Wire {
                target: self.path(next()?)?,
                value: self.expr(next()?)?,
            },
            _ => return Err(internal(span)),
        };
        self.depth -= 1;
        Ok(Stmt { docs, kind, span })
    }

    fn port_meta(&mut self, p: Pair<'_, Rule>) -> R<Vec<MetaItem>> {
        let mut items = Vec::new();
        for item in kids(p) {
            let span = self.span(&item);
            let mut it = kids(item).into_iter();
            let key = self.ident(it.next().ok_or_else(|| internal(span))?);
            let v = it.next().ok_or_else(|| internal(span))?;
            let value = match v.as_rule() {
                Rule::string => MetaValue::Str(string_value(v)),
                Rule::range => MetaValue::Range(self.range(v)?),
                _ => MetaValue::Expr(self.expr(v)?),
            };
            items.push(MetaItem { key, value, span });
        }
        Ok(items)
    }

    fn index_dims(&mut self, p: Pair<'_, Rule>) -> R<Option<IndexDim>> {
        let Some(dim) = kids(p).into_iter().next() else {
            return Ok(None);
        };
        let span = self.span(&dim);
        let ks = kids(dim);
        if ks.len() == 2 {
            let mut it = ks.into_iter();
            let var = self.ident(it.next().ok_or_else(|| internal(span))?);
            let range = self.range(it.next().ok_or_else(|| internal(span))?)?;
            Ok(Some(IndexDim::Named { var, range }))
        } else {
            let e = ks.into_iter().next().ok_or_else(|| internal(span))?;
            Ok(Some(IndexDim::Size(self.expr(e)?)))
        }
    }

    /// A bound of an expectation: `0.9s` (a number with its unit) or an expression.
    fn expect_bound(&mut self, p: Pair<'_, Rule>) -> R<(Expr, Option<Ident>)> {
        let span = self.span(&p);
        let inner = p.into_inner().next().ok_or_else(|| internal(span))?;
        if inner.as_rule() != Rule::unit_number {
            return Ok((self.expr(inner)?, None));
        }
        let mut it = inner.into_inner();
        let n = it.next().ok_or_else(|| internal(span))?;
        let u = it.next().ok_or_else(|| internal(span))?;
        Ok((self.expr(n)?, Some(self.ident(u))))
    }

    fn expect_equals(&mut self, p: Pair<'_, Rule>) -> R<ExpectEquals> {
        let span = self.span(&p);
        let (mut other, mut value, mut within, mut percent) = (None, None, None, false);
        let mut seen_within = false;
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::expect_other => {
                    let mut it = c
                        .into_inner()
                        .filter(|x| matches!(x.as_rule(), Rule::ident | Rule::signal));
                    let m = self.ident(it.next().ok_or_else(|| internal(span))?);
                    let sigs = it.map(|x| self.ident(x)).collect();
                    other = Some((m, sigs));
                }
                Rule::kw_within => seen_within = true,
                Rule::expect_bound => value = Some(self.expect_bound(c)?),
                Rule::sum | Rule::expr if seen_within => within = Some(self.expr(c)?),
                Rule::percent => {
                    let n = c.into_inner().next().ok_or_else(|| internal(span))?;
                    within = Some(self.expr(n)?);
                    percent = true;
                }
                _ => {}
            }
        }
        Ok(ExpectEquals {
            other,
            value,
            within: within.ok_or_else(|| internal(span))?,
            percent,
            span,
        })
    }

    fn range(&mut self, p: Pair<'_, Rule>) -> R<Range> {
        let span = self.span(&p);
        let mut it = kids(p).into_iter();
        let start = self.expr(it.next().ok_or_else(|| internal(span))?)?;
        let end = self.expr(it.next().ok_or_else(|| internal(span))?)?;
        Ok(Range { start, end, span })
    }

    fn array(&mut self, p: Pair<'_, Rule>) -> R<ArrayLit> {
        let span = self.span(&p);
        self.enter(span)?;
        let mut elems = Vec::new();
        for c in kids(p) {
            elems.push(if c.as_rule() == Rule::array_lit {
                ArrayElem::Array(self.array(c)?)
            } else {
                ArrayElem::Expr(self.expr(c)?)
            });
        }
        self.depth -= 1;
        Ok(ArrayLit { elems, span })
    }

    fn path(&mut self, p: Pair<'_, Rule>) -> R<Path> {
        let span = self.span(&p);
        let mut segments: Vec<Segment> = Vec::new();
        for c in kids(p) {
            match c.as_rule() {
                Rule::ident => segments.push(Segment {
                    name: self.ident(c),
                    indices: Vec::new(),
                }),
                Rule::index => {
                    let e = kids(c).into_iter().next().ok_or_else(|| internal(span))?;
                    let e = self.expr(e)?;
                    segments
                        .last_mut()
                        .ok_or_else(|| internal(span))?
                        .indices
                        .push(e);
                }
                _ => return Err(internal(span)),
            }
        }
        Ok(Path { segments, span })
    }

    /// Builds an expression from any expression-level rule.
    fn expr(&mut self, mut p: Pair<'_, Rule>) -> R<Expr> {
        // Skip wrapper levels with a single child (an `or_expr` without `or`, a `sum` without
        // `+`, ...) in a loop: recursion then follows the expression's real nesting only.
        while matches!(
            p.as_rule(),
            Rule::expr
                | Rule::or_expr
                | Rule::and_expr
                | Rule::not_expr
                | Rule::cmp_expr
                | Rule::sum
                | Rule::product
                | Rule::unary
                | Rule::power
        ) {
            let mut inner = p.clone().into_inner();
            match (inner.next(), inner.next()) {
                (Some(only), None) => p = only,
                _ => break,
            }
        }
        let span = self.span(&p);
        self.enter(span)?;
        let e = self.expr_inner(p, span)?;
        self.depth -= 1;
        if depth_of(&e) > MAX_EXPR_DEPTH {
            return Err(too_deep(span));
        }
        Ok(e)
    }

    fn expr_inner(&mut self, p: Pair<'_, Rule>, span: Span) -> R<Expr> {
        let rule = p.as_rule();
        match rule {
            Rule::expr | Rule::paren => {
                let inner = kids(p).into_iter().next().ok_or_else(|| internal(span))?;
                let mut e = self.expr(inner)?;
                if rule == Rule::paren {
                    e.span = span;
                }
                Ok(e)
            }
            Rule::cond_expr => {
                let mut it = kids(p).into_iter();
                let mut n = || it.next().ok_or_else(|| internal(span));
                let cond = Box::new(self.expr(n()?)?);
                let then = Box::new(self.expr(n()?)?);
                let else_ = Box::new(self.expr(n()?)?);
                Ok(Expr {
                    kind: ExprKind::If { cond, then, else_ },
                    span,
                })
            }
            Rule::or_expr | Rule::and_expr => {
                let op = if rule == Rule::or_expr {
                    BinaryOp::Or
                } else {
                    BinaryOp::And
                };
                let mut it = kids(p).into_iter();
                let mut acc = self.expr(it.next().ok_or_else(|| internal(span))?)?;
                for rhs in it {
                    let rhs = self.expr(rhs)?;
                    acc = binary(op, acc, rhs);
                }
                Ok(acc)
            }
            Rule::sum | Rule::product | Rule::cmp_expr => {
                let mut it = p.into_inner();
                let mut acc = self.expr(it.next().ok_or_else(|| internal(span))?)?;
                while let Some(op) = it.next() {
                    let op = binop(op.as_str());
                    let rhs = self.expr(it.next().ok_or_else(|| internal(span))?)?;
                    acc = binary(op, acc, rhs);
                    if depth_of(&acc) > MAX_EXPR_DEPTH {
                        return Err(too_deep(span));
                    }
                }
                Ok(acc)
            }
            Rule::not_expr | Rule::unary => {
                let parts: Vec<_> = p.into_inner().collect();
                let (ops, operand) = parts.split_at(parts.len().saturating_sub(1));
                let mut e = self.expr(operand.first().cloned().ok_or_else(|| internal(span))?)?;
                for op in ops.iter().rev() {
                    let s = self.span(op).to(e.span);
                    let op = match op.as_str() {
                        "-" => UnaryOp::Neg,
                        "+" => continue,
                        _ => UnaryOp::Not,
                    };
                    e = Expr {
                        kind: ExprKind::Unary {
                            op,
                            operand: Box::new(e),
                        },
                        span: s,
                    };
                    if depth_of(&e) > MAX_EXPR_DEPTH {
                        return Err(too_deep(span));
                    }
                }
                Ok(e)
            }
            Rule::power => {
                let mut it = p.into_inner();
                let base = self.expr(it.next().ok_or_else(|| internal(span))?)?;
                match it.next() {
                    None => Ok(base),
                    Some(exp) => {
                        let exp = self.expr(exp)?;
                        Ok(binary(BinaryOp::Pow, base, exp))
                    }
                }
            }
            Rule::number => {
                let v: f64 = p.as_str().parse().map_err(|_| internal(span))?;
                if !v.is_finite() {
                    return Err(Diagnostic::error(
                        Code::BadNumber,
                        "number literal is too large",
                        span,
                    )
                    .with_label_text("overflows a 64-bit float"));
                }
                Ok(Expr {
                    kind: ExprKind::Number(v),
                    span,
                })
            }
            Rule::bool_lit => Ok(Expr {
                kind: ExprKind::Bool(p.as_str().starts_with('t')),
                span,
            }),
            Rule::path => Ok(Expr {
                kind: ExprKind::Path(self.path(p)?),
                span,
            }),
            Rule::call => {
                let mut it = kids(p).into_iter();
                let name_pair = it.next().ok_or_else(|| internal(span))?;
                let ident = kids(name_pair)
                    .into_iter()
                    .next()
                    .ok_or_else(|| internal(span))?;
                let func = self.ident(ident);
                let args = it.map(|a| self.expr(a)).collect::<R<Vec<_>>>()?;
                Ok(Expr {
                    kind: ExprKind::Call { func, args },
                    span,
                })
            }
            Rule::sum_call => {
                let mut it = kids(p).into_iter();
                let mut n = || it.next().ok_or_else(|| internal(span));
                let var = self.ident(n()?);
                let range = Box::new(self.range(n()?)?);
                let body = Box::new(self.expr(n()?)?);
                Ok(Expr {
                    kind: ExprKind::Sum { var, range, body },
                    span,
                })
            }
            _ => Err(internal(span)),
        }
    }
}

fn binary(op: BinaryOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.to(rhs.span);
    Expr {
        kind: ExprKind::Binary {
            op,
            lhs: Box::new(lhs),
            rhs: Box::new(rhs),
        },
        span,
    }
}

fn binop(s: &str) -> BinaryOp {
    match s {
        "+" => BinaryOp::Add,
        "-" => BinaryOp::Sub,
        "*" => BinaryOp::Mul,
        "/" => BinaryOp::Div,
        "%" => BinaryOp::Rem,
        "==" => BinaryOp::Eq,
        "!=" => BinaryOp::Ne,
        "<" => BinaryOp::Lt,
        "<=" => BinaryOp::Le,
        ">" => BinaryOp::Gt,
        _ => BinaryOp::Ge,
    }
}

/// Depth of an expression tree, computed without recursion beyond the tree's own (bounded) depth.
pub fn depth_of(e: &Expr) -> u32 {
    match &e.kind {
        ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Path(_) => 1,
        ExprKind::Call { args, .. } => 1 + args.iter().map(depth_of).max().unwrap_or(0),
        ExprKind::Sum { body, .. } => 1 + depth_of(body),
        ExprKind::Unary { operand, .. } => 1 + depth_of(operand),
        ExprKind::Binary { lhs, rhs, .. } => 1 + depth_of(lhs).max(depth_of(rhs)),
        ExprKind::If { cond, then, else_ } => {
            1 + depth_of(cond).max(depth_of(then)).max(depth_of(else_))
        }
    }
}

fn ty_of(p: Pair<'_, Rule>) -> Ty {
    if p.as_str().contains("bool") {
        Ty::Bool
    } else {
        Ty::Num
    }
}

fn string_value(p: Pair<'_, Rule>) -> String {
    p.into_inner()
        .next()
        .map(|s| s.as_str().to_string())
        .unwrap_or_default()
}

fn too_deep(span: Span) -> Diagnostic {
    Diagnostic::error(
        Code::TooDeep,
        format!("expression is nested too deeply (more than {MAX_EXPR_DEPTH} levels)"),
        span,
    )
    .with_hint("split it into named `let` definitions")
}

fn internal(span: Span) -> Diagnostic {
    Diagnostic::error(
        Code::Syntax,
        "internal error: unexpected parse tree shape",
        span,
    )
}
