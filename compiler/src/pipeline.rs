//! The pipeline from a root file to checked IR: read, parse (with imports), lower, check.

use std::path::{Path, PathBuf};

use spinal_grammar::{Code, Diagnostic, Span, ast};

use crate::check::{self, Checked};
use crate::lower::{self, ParsedFile};
use crate::sources::{Loader, SourceMap, normalize};

/// Most files one compilation may read through imports.
pub const MAX_FILES: usize = 256;

#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The circuit to compile; default: the last circuit of the root file.
    pub circuit: Option<String>,
    /// Inline every instance of a node array on its own instead of copying the first one
    /// (slower; the same IR — the reference the copies are tested against).
    pub inline_every_instance: bool,
}

/// Checked IR and the sources it came from.
#[derive(Debug)]
pub struct Compiled {
    pub sources: SourceMap,
    /// Shared by every instance made from it (the IR is never copied per instance).
    pub checked: std::sync::Arc<Checked>,
    pub times: StageTimes,
}

/// Wall time of each front-end stage, in seconds.
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimes {
    /// Reading and parsing every file.
    pub parse_s: f64,
    pub lower_s: f64,
    pub check_s: f64,
}

/// Diagnostics and the sources they point into.
#[derive(Debug)]
pub struct Failed {
    pub sources: SourceMap,
    pub diags: Vec<Diagnostic>,
}

/// Reads and parses `root` and everything it imports.
pub fn parse_all(
    root: &Path,
    loader: &mut dyn Loader,
) -> (SourceMap, Vec<ParsedFile>, Vec<Diagnostic>) {
    let mut sources = SourceMap::default();
    let mut files: Vec<ParsedFile> = Vec::new();
    let mut diags = Vec::new();
    let root = normalize(root);
    let mut queue: Vec<(PathBuf, Option<(usize, Span)>)> = vec![(root, None)];
    let mut head = 0;
    // The resolved import paths of each parsed file, in `files` order.
    let mut targets_of: Vec<Vec<PathBuf>> = Vec::new();
    while head < queue.len() {
        let (path, from) = queue[head].clone();
        head += 1;
        let bytes = match loader.load(&path) {
            Ok(b) => b,
            Err(e) => {
                let too_large = e.kind() == std::io::ErrorKind::FileTooLarge;
                let not_regular = e.kind() == std::io::ErrorKind::InvalidInput;
                let d = match from {
                    Some((_, span)) if not_regular => Diagnostic::error(
                        Code::MissingImport,
                        format!("cannot import `{}`: {e}", path.display()),
                        span,
                    )
                    .with_label_text("imported here")
                    .with_hint("an import names a `.circuit` file"),
                    Some((_, span)) if too_large => Diagnostic::error(
                        Code::TooLarge,
                        format!("cannot import `{}`: {e}", path.display()),
                        span,
                    )
                    .with_label_text("imported here"),
                    None if too_large => Diagnostic::error(
                        Code::TooLarge,
                        format!("cannot read `{}`: {e}", path.display()),
                        Span::default(),
                    ),
                    Some((_, span)) => {
                        let mut with_ext = path.clone().into_os_string();
                        with_ext.push(".circuit");
                        let with_ext = PathBuf::from(with_ext);
                        let hint = if path.extension().is_none() && loader.load(&with_ext).is_ok() {
                            format!(
                                "`{}` exists: add `.circuit` to the import (a relative import names the file with its extension)",
                                with_ext.display()
                            )
                        } else {
                            "import paths are relative to the importing file; `std/...` names the standard library, and the folders in SPINAL_PATH are searched too".to_string()
                        };
                        Diagnostic::error(
                            Code::MissingImport,
                            format!("cannot import `{}`: {e}", path.display()),
                            span,
                        )
                        .with_label_text("imported here")
                        .with_hint(hint)
                    }
                    None => Diagnostic::error(
                        Code::MissingImport,
                        format!("cannot read `{}`: {e}", path.display()),
                        Span::default(),
                    ),
                };
                diags.push(d);
                continue;
            }
        };
        let id = sources.add(path.clone(), String::new());
        let text = match spinal_grammar::decode(id, &bytes) {
            Ok(t) => t.to_string(),
            Err(d) => {
                sources.files[id as usize].text = String::from_utf8_lossy(&bytes).into_owned();
                diags.push(d);
                continue;
            }
        };
        sources.files[id as usize].text = text;
        let ast = match spinal_grammar::parse(id, &sources.files[id as usize].text) {
            Ok(a) => a,
            Err(d) => {
                diags.push(d);
                continue;
            }
        };
        let index = files.len();
        let mut imports = Vec::new();
        let mut resolved = Vec::new();
        for imp in &ast.imports {
            let target = loader.resolve_import(&path, &imp.path);
            let at = path_span(&sources.files[id as usize].text, imp);
            resolved.push(target.clone());
            // Already parsed, or queued?
            if let Some(i) = files.iter().position(|f| f.path == target) {
                imports.push(i);
                continue;
            }
            if files.len() + queue.len() - head >= MAX_FILES {
                diags.push(Diagnostic::error(
                    Code::TooBig,
                    format!("more than {MAX_FILES} imported files"),
                    at,
                ));
                break;
            }
            if !queue[head..].iter().any(|(p, _)| *p == target) && sources.find(&target).is_none() {
                queue.push((target.clone(), Some((index, at))));
            }
            // Resolved to an index after parsing (see below).
            imports.push(usize::MAX);
        }
        files.push(ParsedFile {
            id,
            path: path.clone(),
            ast,
            imports,
        });
        targets_of.push(resolved);
    }
    // Resolve the imports that were queued when first seen.
    for fi in 0..files.len() {
        files[fi].imports = targets_of[fi]
            .iter()
            .filter_map(|t| files.iter().position(|f| f.path == *t))
            .collect();
    }
    (sources, files, diags)
}

/// Compiles the file at `root` to checked IR.
pub fn compile(root: &Path, loader: &mut dyn Loader, opts: &Options) -> Result<Compiled, Failed> {
    let t0 = std::time::Instant::now();
    let (sources, files, mut diags) = parse_all(root, loader);
    let mut times = StageTimes {
        parse_s: t0.elapsed().as_secs_f64(),
        ..StageTimes::default()
    };
    if !diags.is_empty() || files.is_empty() {
        return Err(Failed { sources, diags });
    }
    check_duplicate_circuits(&files, &mut diags);
    let root_ast = &files[0].ast;
    let circuit: Option<&ast::Circuit> = match &opts.circuit {
        Some(name) => root_ast.circuits.iter().find(|c| c.name.name == *name),
        None => root_ast.circuits.last(),
    };
    let Some(circuit) = circuit else {
        let known: Vec<String> = root_ast
            .circuits
            .iter()
            .map(|c| c.name.name.clone())
            .collect();
        let mut d = match &opts.circuit {
            Some(n) => Diagnostic::error(
                Code::NoCircuit,
                format!("no circuit `{n}` in this file"),
                Span::default(),
            ),
            None => Diagnostic::error(
                Code::NoCircuit,
                "this file defines no circuit",
                Span::default(),
            )
            .with_hint("a file needs at least one `circuit Name { ... }`"),
        };
        if let Some(h) =
            crate::suggest::hint(opts.circuit.as_deref().unwrap_or(""), "circuits", &known)
        {
            d = d.with_hint(h);
        }
        diags.push(d);
        return Err(Failed { sources, diags });
    };
    if !diags.is_empty() {
        return Err(Failed { sources, diags });
    }
    let t1 = std::time::Instant::now();
    let ir = match lower::lower_with(&files, 0, circuit, loader, !opts.inline_every_instance) {
        Ok(ir) => ir,
        Err(d) => return Err(Failed { sources, diags: d }),
    };
    times.lower_s = t1.elapsed().as_secs_f64();
    let t2 = std::time::Instant::now();
    let checked = check::check(ir);
    times.check_s = t2.elapsed().as_secs_f64();
    match checked {
        Ok(checked) => Ok(Compiled {
            sources,
            checked: std::sync::Arc::new(checked),
            times,
        }),
        Err(d) => Err(Failed { sources, diags: d }),
    }
}

fn check_duplicate_circuits(files: &[ParsedFile], diags: &mut Vec<Diagnostic>) {
    for f in files {
        for (i, c) in f.ast.circuits.iter().enumerate() {
            if let Some(first) = f.ast.circuits[..i]
                .iter()
                .find(|o| o.name.name == c.name.name)
            {
                diags.push(
                    Diagnostic::error(
                        Code::DuplicateName,
                        format!("circuit `{}` is defined twice", c.name.name),
                        c.name.span,
                    )
                    .with_label_text("second definition")
                    .with_secondary(first.name.span, "first defined here"),
                );
            }
        }
    }
}

/// Compiles source text held in memory (tests, tools); `name` is the file name shown in messages.
pub fn compile_str(name: &str, text: &str, opts: &Options) -> Result<Compiled, Failed> {
    let mut loader = crate::sources::MemLoader::default().with(name, text);
    compile(Path::new(name), &mut loader, opts)
}

/// The names of the tests a file declares (after reading and parsing it and its imports).
pub fn list_tests(root: &Path, loader: &mut dyn Loader) -> Result<Vec<String>, Failed> {
    let (sources, files, diags) = parse_all(root, loader);
    if !diags.is_empty() || files.is_empty() {
        return Err(Failed { sources, diags });
    }
    Ok(files[0]
        .ast
        .tests
        .iter()
        .map(|t| t.name.name.clone())
        .collect())
}

/// A test compiled to a circuit (its harness), with its settings.
#[derive(Debug)]
pub struct CompiledTest {
    pub compiled: Compiled,
    pub test: ast::Test,
}

/// Compiles test `name` of the file at `root`: its body becomes a circuit that sees every
/// circuit of the file and of its imports.
pub fn compile_test(
    root: &Path,
    name: &str,
    loader: &mut dyn Loader,
) -> Result<CompiledTest, Failed> {
    let (sources, files, mut diags) = parse_all(root, loader);
    if !diags.is_empty() || files.is_empty() {
        return Err(Failed { sources, diags });
    }
    let Some(test) = files[0]
        .ast
        .tests
        .iter()
        .find(|t| t.name.name == name)
        .cloned()
    else {
        diags.push(Diagnostic::error(
            Code::NoCircuit,
            format!("no test `{name}` in this file"),
            Span::default(),
        ));
        return Err(Failed { sources, diags });
    };
    let harness = ast::Circuit {
        docs: test.docs.clone(),
        name: test.name.clone(),
        body: test.body.clone(),
        span: test.span,
    };
    let ir = match lower::lower(&files, 0, &harness, loader) {
        Ok(ir) => ir,
        Err(d) => return Err(Failed { sources, diags: d }),
    };
    match check::check(ir) {
        Ok(checked) => Ok(CompiledTest {
            compiled: Compiled {
                sources,
                checked: std::sync::Arc::new(checked),
                times: StageTimes::default(),
            },
            test,
        }),
        Err(d) => Err(Failed { sources, diags: d }),
    }
}

/// The span of an import's path literal (its doc comment and keyword left out), or the whole
/// import where the literal cannot be found.
fn path_span(text: &str, imp: &ast::Import) -> Span {
    let (start, end) = (imp.span.start as usize, imp.span.end as usize);
    let quoted = format!("\"{}\"", imp.path);
    match text.get(start..end).and_then(|t| t.rfind(&quoted)) {
        Some(off) => Span {
            start: (start + off) as u32,
            end: (start + off + quoted.len()) as u32,
            ..imp.span
        },
        None => imp.span,
    }
}
