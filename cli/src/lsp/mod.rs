//! `spinal lsp`: a language server over JSON-RPC (lsp-server's framing, lsp-types' names). It
//! compiles each open document with the compiler's own front end as it changes and publishes
//! every diagnostic with its code and related spans; it answers hover (a declaration's doc
//! comment, its kind and declaration; a built-in's signature), go to definition (names in the
//! circuit, file constants and functions, circuits across imports; the standard library as a
//! cached copy on disk), find references, completion (names in scope, a node's ports after `.`
//! also while the file does not parse, library circuits in `import "`), document symbols and
//! formatting (`spinal fmt`'s layout). [`serve`] runs over any reader and writer: stdio for editors,
//! in-memory buffers for the tests.

use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use lsp_server::{Message, Notification, Request, Response};
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use serde_json::{Value, json};
use spinal_compiler::pipeline::{self, Options};
use spinal_compiler::sources::{Loader, SourceMap};
use spinal_grammar::Span;
use spinal_grammar::ast::{self, StmtKind};

use crate::FsLoader;

mod builtins;
mod complete;
mod frame;
mod std_files;
mod text;
use text::{offset_of, path_to_uri, range, uri_to_path, word_at, word_occurrences};

/// The open documents over the file system: imports of an open file see its unsaved text.
struct Overlay<'a> {
    docs: &'a HashMap<PathBuf, String>,
    fs: FsLoader,
}

impl Loader for Overlay<'_> {
    fn load(&mut self, path: &Path) -> std::io::Result<Vec<u8>> {
        match self.docs.get(path) {
            Some(t) => Ok(t.clone().into_bytes()),
            None => self.fs.load(path),
        }
    }
    fn resolve_import(&mut self, from: &Path, target: &str) -> PathBuf {
        self.fs.resolve_import(from, target)
    }
}

/// The statements (loops and phases flattened) of the root file's circuits and tests that
/// contain byte `off`: what is in scope at the cursor.
fn stmts_around(files: &[spinal_compiler::lower::ParsedFile], off: usize) -> Vec<&ast::Stmt> {
    let Some(root) = files.first() else {
        return Vec::new();
    };
    let within = |sp: Span| (sp.start as usize) <= off && off <= sp.end as usize;
    let bodies = root
        .ast
        .circuits
        .iter()
        .filter(|c| within(c.span))
        .map(|c| &c.body);
    let tests = root
        .ast
        .tests
        .iter()
        .filter(|t| within(t.span))
        .map(|t| &t.body);
    let mut out = Vec::new();
    for body in bodies.chain(tests) {
        collect_stmts(body, &mut out);
    }
    out
}

/// The `d(x)/dt = ...` and `x(t+1) = ...` statements of state `name` in the circuit around `off`.
fn state_equations(
    sources: &SourceMap,
    files: &[spinal_compiler::lower::ParsedFile],
    off: usize,
    name: &str,
) -> Vec<String> {
    stmts_around(files, off)
        .into_iter()
        .filter_map(|s| match &s.kind {
            StmtKind::Ode { target, .. } | StmtKind::Next { target, .. }
                if target.segments[0].name.name == name =>
            {
                Some(first_line(sources, s.span))
            }
            _ => None,
        })
        .collect()
}

/// A declaration: where, what kind, its docs and a one-line summary.
struct Decl {
    source: u32,
    span: Span,
    kind: &'static str,
    docs: Vec<String>,
    summary: String,
}

fn stmt_name(s: &ast::Stmt) -> Option<(&ast::Ident, &'static str)> {
    Some(match &s.kind {
        StmtKind::Param { name, .. } => (name, "param"),
        StmtKind::Const { name, .. } => (name, "const"),
        StmtKind::Input { name, .. } => (name, "input"),
        StmtKind::Output { name, .. } => (name, "output"),
        StmtKind::State { name, .. } => (name, "state"),
        StmtKind::Let { name, .. } => (name, "let"),
        StmtKind::Node { name, .. } => (name, "node"),
        StmtKind::Delay { name, .. } => (name, "delay"),
        StmtKind::Enum { name, .. } => (name, "enum"),
        _ => return None,
    })
}

fn first_line(sources: &SourceMap, span: Span) -> String {
    let text = sources
        .get(span.source)
        .map(|f| f.text.as_str())
        .unwrap_or("");
    let s = text
        .get(span.start as usize..span.end as usize)
        .unwrap_or("");
    s.lines().next().unwrap_or("").trim().to_string()
}

fn collect_stmts<'a>(body: &'a [ast::Stmt], out: &mut Vec<&'a ast::Stmt>) {
    for s in body {
        match &s.kind {
            StmtKind::For { body, .. } | StmtKind::Then(body) | StmtKind::On { body, .. } => {
                collect_stmts(body, out)
            }
            StmtKind::If { then, else_, .. } => {
                collect_stmts(then, out);
                collect_stmts(else_, out);
            }
            _ => out.push(s),
        }
    }
}

/// Finds the declaration of `name` as seen from byte `offset` of the root file: a name of the
/// circuit or test around it, else a circuit of any parsed file.
fn find_decl(
    sources: &SourceMap,
    files: &[spinal_compiler::lower::ParsedFile],
    offset: usize,
    name: &str,
) -> Option<Decl> {
    let root = files.first()?;
    // A statement of the circuit around the cursor, else a file-level constant.
    let around = stmts_around(files, offset);
    let declared = around.into_iter().chain(&root.ast.consts).find_map(|s| {
        let (id, kind) = stmt_name(s)?;
        (id.name == name).then(|| Decl {
            source: root.id,
            span: id.span,
            kind,
            docs: s.docs.clone(),
            summary: first_line(sources, s.span),
        })
    });
    if declared.is_some() {
        return declared;
    }
    for f in files {
        if let Some(g) = f.ast.functions.iter().find(|g| g.name.name == name) {
            return Some(Decl {
                source: f.id,
                span: g.name.span,
                kind: "fn",
                docs: g.docs.clone(),
                summary: first_line(sources, g.span),
            });
        }
    }
    for f in files {
        for c in &f.ast.circuits {
            if c.name.name == name {
                return Some(Decl {
                    source: f.id,
                    span: c.name.span,
                    kind: "circuit",
                    docs: c.docs.clone(),
                    summary: format!("circuit {} — {}", c.name.name, f.path.display()),
                });
            }
        }
    }
    None
}

struct Server {
    docs: HashMap<PathBuf, String>,
    std_root: Option<PathBuf>,
    /// The last text of each open document that parsed (completion reads names from it while
    /// the document does not parse).
    good: HashMap<PathBuf, String>,
}

impl Server {
    fn loader(&self) -> Overlay<'_> {
        Overlay {
            docs: &self.docs,
            fs: match &self.std_root {
                Some(r) => FsLoader::rooted(r.clone()),
                None => FsLoader::from_env(),
            },
        }
    }

    /// Every diagnostic of the document, as LSP diagnostics (those pointing into other files
    /// are shown at the top of the document with their location as related information).
    fn diagnostics(&self, path: &Path) -> Vec<Value> {
        let mut loader = self.loader();
        let Err(f) = pipeline::compile(path, &mut loader, &Options::default()) else {
            return Vec::new();
        };
        let root_text = self.docs.get(path).cloned().unwrap_or_default();
        let mut out = Vec::new();
        for d in &f.diags {
            let primary = d.labels.iter().find(|l| l.primary).or(d.labels.first());
            let in_doc = primary
                .is_some_and(|l| f.sources.get(l.span.source).is_some_and(|s| s.path == path));
            let rng = match (primary, in_doc) {
                (Some(l), true) => range(&root_text, l.span),
                _ => {
                    json!({ "start": { "line": 0, "character": 0 }, "end": { "line": 0, "character": 0 } })
                }
            };
            let related: Vec<Value> = d
                .labels
                .iter()
                .filter(|l| !(l.primary && in_doc))
                .filter_map(|l| {
                    let src = f.sources.get(l.span.source)?;
                    Some(json!({
                        "location": { "uri": path_to_uri(&src.path), "range": range(&src.text, l.span) },
                        "message": if l.message.is_empty() { d.message.clone() } else { l.message.clone() },
                    }))
                })
                .collect();
            let mut message = d.message.clone();
            for h in &d.hints {
                message.push_str(&format!("\nhelp: {h}"));
            }
            out.push(json!({
                "range": rng,
                "severity": if d.severity == spinal_grammar::Severity::Error { 1 } else { 2 },
                "code": d.code.as_str(),
                "source": "spinal",
                "message": message,
                "relatedInformation": related,
            }));
        }
        out
    }

    /// Opens or replaces document `path`.
    fn open(&mut self, path: &Path, text: &str) {
        if spinal_grammar::parse(0, text).is_ok() {
            self.good.insert(path.to_path_buf(), text.to_string());
        }
        self.docs.insert(path.to_path_buf(), text.to_string());
    }

    fn publish(&self, path: &Path, out: &mut dyn Write) -> std::io::Result<()> {
        let n = Notification::new(
            lsp_types::notification::PublishDiagnostics::METHOD.to_string(),
            json!({ "uri": path_to_uri(path), "diagnostics": self.diagnostics(path) }),
        );
        write_msg(out, Message::Notification(n))
    }

    fn parsed(&self, path: &Path) -> (SourceMap, Vec<spinal_compiler::lower::ParsedFile>) {
        let mut loader = self.loader();
        let (sources, files, _) = pipeline::parse_all(path, &mut loader);
        (sources, files)
    }

    fn at(&self, params: &Value) -> Option<(PathBuf, usize, String)> {
        let path = uri_to_path(params["textDocument"]["uri"].as_str()?)?;
        let text = self.docs.get(&path)?;
        let p = &params["position"];
        let off = offset_of(text, p["line"].as_u64()?, p["character"].as_u64()?);
        let word = word_at(text, off)?;
        Some((path, off, word))
    }

    fn hover(&self, params: &Value) -> Value {
        let Some((path, off, word)) = self.at(params) else {
            return Value::Null;
        };
        let (sources, files) = self.parsed(&path);
        let Some(d) = find_decl(&sources, &files, off, &word) else {
            return match builtins::hover(&word) {
                Some(md) => json!({ "contents": { "kind": "markdown", "value": md } }),
                None => Value::Null,
            };
        };
        let mut md = format!("```spinal\n{}\n```\n({})", d.summary, d.kind);
        // A state: its update equations. A parameter: its resolved value.
        if d.kind == "state" {
            for eq in state_equations(&sources, &files, off, &word) {
                md.push_str(&format!("\n\n`{eq}`"));
            }
        }
        if d.kind == "param"
            && let Some(v) = self.param_value(&path, &word)
        {
            md.push_str(&format!("\n\nvalue: `{v}`"));
        }
        if !d.docs.is_empty() {
            md.push_str("\n\n");
            md.push_str(
                &d.docs
                    .iter()
                    .map(|l| l.trim())
                    .collect::<Vec<_>>()
                    .join("\n"),
            );
        }
        json!({ "contents": { "kind": "markdown", "value": md } })
    }

    /// The value a root-circuit parameter resolves to (its default evaluated), if the document
    /// compiles.
    fn param_value(&self, path: &Path, name: &str) -> Option<f64> {
        let mut loader = self.loader();
        let c = pipeline::compile(path, &mut loader, &Options::default()).ok()?;
        let circ = spinal_compiler::instance::instantiate(
            &c.sources,
            &c.checked,
            &[],
            spinal_compiler::instance::Backend::Interp,
        )
        .ok()?;
        let i = circ.params().iter().position(|p| p.name == name)?;
        circ.param_values().get(i).copied()
    }

    fn definition(&self, params: &Value) -> Value {
        let Some((path, off, word)) = self.at(params) else {
            return Value::Null;
        };
        let (sources, files) = self.parsed(&path);
        let Some(d) = find_decl(&sources, &files, off, &word) else {
            return Value::Null;
        };
        let Some(src) = sources.get(d.source) else {
            return Value::Null;
        };
        json!({ "uri": path_to_uri(&std_files::on_disk(&src.path)), "range": range(&src.text, d.span) })
    }

    /// Every whole-word occurrence of the name under the cursor in the open documents and the
    /// files they import, outside comments and strings.
    fn references(&self, params: &Value) -> Value {
        let Some((path, _, word)) = self.at(params) else {
            return Value::Null;
        };
        let (sources, _) = self.parsed(&path);
        let mut out = Vec::new();
        for f in &sources.files {
            let text = self.docs.get(&f.path).unwrap_or(&f.text);
            for (start, end) in word_occurrences(text, &word) {
                let sp = Span::new(0, start, end);
                out.push(json!({ "uri": path_to_uri(&f.path), "range": range(text, sp) }));
            }
        }
        Value::Array(out)
    }

    /// Formatting: one edit replacing the document with `spinal fmt`'s layout (none if the
    /// document does not parse: its diagnostics say why).
    fn formatting(&self, params: &Value) -> Value {
        let Some(path) = params["textDocument"]["uri"].as_str().and_then(uri_to_path) else {
            return Value::Null;
        };
        let Some(text) = self.docs.get(&path) else {
            return Value::Null;
        };
        match spinal_grammar::format::format(text) {
            Ok(f) if f == *text => json!([]),
            Ok(f) => json!([{ "range": range(text, Span::new(0, 0, text.len())), "newText": f }]),
            Err(_) => Value::Null,
        }
    }

    fn symbols(&self, params: &Value) -> Value {
        let Some(path) = params["textDocument"]["uri"].as_str().and_then(uri_to_path) else {
            return Value::Null;
        };
        let (sources, files) = self.parsed(&path);
        let (Some(root), Some(text)) = (files.first(), self.docs.get(&path)) else {
            return json!([]);
        };
        let _ = sources;
        // LSP SymbolKind numbers: Class 5, Method 6, Field 8, Function 12, Variable 13, Constant 14,
        // Object 19.
        let kind_no = |k: &str| match k {
            "param" | "const" => 14,
            "input" | "output" => 8,
            "node" => 19,
            _ => 13,
        };
        let children = |body: &[ast::Stmt]| {
            let mut stmts = Vec::new();
            collect_stmts(body, &mut stmts);
            stmts
                .into_iter()
                .filter_map(|s| stmt_name(s).map(|(id, k)| (s, id, k)))
                .map(|(s, id, k)| {
                    json!({ "name": id.name, "detail": k, "kind": kind_no(k),
                            "range": range(text, s.span), "selectionRange": range(text, id.span) })
                })
                .collect::<Vec<_>>()
        };
        let mut out: Vec<Value> = root
            .ast
            .circuits
            .iter()
            .map(|c| {
                json!({ "name": c.name.name, "detail": "circuit", "kind": 5, "range": range(text, c.span),
                        "selectionRange": range(text, c.name.span), "children": children(&c.body) })
            })
            .collect();
        out.extend(root.ast.consts.iter().filter_map(|c| {
            let (id, _) = stmt_name(c)?;
            Some(json!({ "name": id.name, "detail": "const", "kind": 14, "range": range(text, c.span),
                         "selectionRange": range(text, id.span) }))
        }));
        out.extend(root.ast.functions.iter().map(|g| {
            json!({ "name": g.name.name, "detail": "fn", "kind": 12, "range": range(text, g.span),
                    "selectionRange": range(text, g.name.span) })
        }));
        out.extend(root.ast.tests.iter().map(|t| {
            json!({ "name": t.name.name, "detail": "test", "kind": 6, "range": range(text, t.span),
                    "selectionRange": range(text, t.name.span), "children": children(&t.body) })
        }));
        Value::Array(out)
    }
}

fn write_msg(out: &mut dyn Write, m: Message) -> std::io::Result<()> {
    struct W<'a>(&'a mut dyn Write);
    impl Write for W<'_> {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.write(b)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            self.0.flush()
        }
    }
    m.write(&mut W(out))
}

fn respond(out: &mut dyn Write, req: &Request, result: Value) -> std::io::Result<()> {
    write_msg(
        out,
        Message::Response(Response::new_ok(req.id.clone(), result)),
    )
}

/// How a session ended: the exit code `spinal lsp` returns (the LSP asks for 1 when `exit`
/// comes without a `shutdown` first).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ended {
    /// `exit` after `shutdown`, or the end of the input.
    Clean,
    /// `exit` without `shutdown`.
    ExitWithoutShutdown,
}

/// Serves until `exit` (or the end of the input). `std_root`: resolve files relative to this
/// folder (tests); `None`: the file system as the CLI sees it. No input ends the session early:
/// a malformed frame is answered with a JSON-RPC error (`frame`) and the next one is read; only
/// an error of the streams themselves is returned.
pub fn serve(
    input: &mut dyn BufRead,
    output: &mut dyn Write,
    std_root: Option<PathBuf>,
) -> Result<Ended, String> {
    let mut initialized = false;
    let mut shut_down = false;
    let mut s = Server {
        docs: HashMap::new(),
        std_root,
        good: HashMap::new(),
    };
    let io = |e: std::io::Error| e.to_string();
    while let Some(frame) = frame::read(input).map_err(io)? {
        let msg = match frame {
            frame::Frame::Message(m) => m,
            frame::Frame::Bad(code, why) => {
                output
                    .write_all(&frame::error_reply(code, &why))
                    .map_err(io)?;
                output.flush().map_err(io)?;
                continue;
            }
        };
        match msg {
            Message::Request(req)
                if initialized && req.method == lsp_types::request::Initialize::METHOD =>
            {
                let r = Response::new_err(
                    req.id.clone(),
                    lsp_server::ErrorCode::InvalidRequest as i32,
                    "the server is already initialized".into(),
                );
                write_msg(output, Message::Response(r)).map_err(io)?;
            }
            Message::Request(req) => {
                let is_init = req.method == lsp_types::request::Initialize::METHOD;
                if !initialized && !is_init {
                    let r = Response::new_err(
                        req.id.clone(),
                        lsp_server::ErrorCode::ServerNotInitialized as i32,
                        "the first request must be `initialize`".into(),
                    );
                    write_msg(output, Message::Response(r)).map_err(io)?;
                    output.flush().map_err(io)?;
                    continue;
                }
                initialized |= is_init;
                let result = match req.method.as_str() {
                    lsp_types::request::Initialize::METHOD => json!({
                        "capabilities": {
                            "textDocumentSync": 1,
                            "hoverProvider": true,
                            "definitionProvider": true,
                            "documentSymbolProvider": true,
                            "referencesProvider": true,
                            "documentFormattingProvider": true,
                            "completionProvider": { "triggerCharacters": [".", "\""] },
                        },
                        "serverInfo": { "name": "spinal", "version": env!("CARGO_PKG_VERSION") },
                    }),
                    lsp_types::request::HoverRequest::METHOD => s.hover(&req.params),
                    lsp_types::request::GotoDefinition::METHOD => s.definition(&req.params),
                    lsp_types::request::DocumentSymbolRequest::METHOD => s.symbols(&req.params),
                    lsp_types::request::Completion::METHOD => s.completion(&req.params),
                    lsp_types::request::References::METHOD => s.references(&req.params),
                    lsp_types::request::Formatting::METHOD => s.formatting(&req.params),
                    lsp_types::request::Shutdown::METHOD => {
                        shut_down = true;
                        Value::Null
                    }
                    _ => {
                        let r = Response::new_err(
                            req.id.clone(),
                            lsp_server::ErrorCode::MethodNotFound as i32,
                            format!("spinal lsp does not handle `{}`", req.method),
                        );
                        write_msg(output, Message::Response(r)).map_err(io)?;
                        continue;
                    }
                };
                respond(output, &req, result).map_err(io)?;
            }
            Message::Notification(n) => match n.method.as_str() {
                lsp_types::notification::Exit::METHOD => {
                    return Ok(if shut_down {
                        Ended::Clean
                    } else {
                        Ended::ExitWithoutShutdown
                    });
                }
                lsp_types::notification::DidOpenTextDocument::METHOD => {
                    let doc = &n.params["textDocument"];
                    if let (Some(p), Some(t)) = (
                        doc["uri"].as_str().and_then(uri_to_path),
                        doc["text"].as_str(),
                    ) {
                        s.open(&p, t);
                        s.publish(&p, output).map_err(io)?;
                    }
                }
                lsp_types::notification::DidChangeTextDocument::METHOD => {
                    let p = n.params["textDocument"]["uri"]
                        .as_str()
                        .and_then(uri_to_path);
                    let t = n.params["contentChanges"]
                        .as_array()
                        .and_then(|c| c.last())
                        .and_then(|c| c["text"].as_str());
                    if let (Some(p), Some(t)) = (p, t) {
                        s.open(&p, t);
                        s.publish(&p, output).map_err(io)?;
                    }
                }
                lsp_types::notification::DidCloseTextDocument::METHOD => {
                    if let Some(p) = n.params["textDocument"]["uri"]
                        .as_str()
                        .and_then(uri_to_path)
                    {
                        s.docs.remove(&p);
                        s.good.remove(&p);
                    }
                }
                _ => {}
            },
            Message::Response(_) => {}
        }
        output.flush().map_err(io)?;
    }
    Ok(Ended::Clean)
}
