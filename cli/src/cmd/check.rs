//! `spinal check PATH...`: compile each file (a folder: every `.circuit` file under it) and every
//! `test` block in it; report diagnostics, rendered (the default) or as JSON objects on stdout
//! (`--message-format json`: one per diagnostic, then one per file).
use std::io::Write;
use std::path::{Path, PathBuf};

use spinal_compiler::pipeline::{self, Options};
use spinal_compiler::sources::{Loader, SourceMap};
use spinal_grammar::{Diagnostic, Severity};

use crate::args::MessageFormat;
use crate::{plural, print_diagnostics};

pub fn check(
    files: &[PathBuf],
    format: MessageFormat,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let files = match crate::circuit_paths::circuit_files(files) {
        Ok(f) => f,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    if files.is_empty() {
        let _ = writeln!(stderr, "error: no .circuit file under the given folders");
        return 1;
    }
    let mut failed = 0;
    for f in &files {
        let errors = check_file(f, format, loader, stdout, stderr);
        if format == MessageFormat::Json {
            let line = serde_json::json!({
                "type": "file",
                "file": f.display().to_string(),
                "ok": errors == 0,
                "errors": errors,
            });
            let _ = writeln!(stdout, "{line}");
        }
        if errors > 0 {
            failed += 1;
        }
    }
    if failed > 0 { 1 } else { 0 }
}

/// Checks one file; returns its number of errors.
fn check_file(
    f: &Path,
    format: MessageFormat,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> usize {
    let mut report = |diags: &[Diagnostic], sources: &SourceMap| match format {
        MessageFormat::Human => print_diagnostics(stderr, diags, sources),
        MessageFormat::Json => {
            for d in diags {
                let _ = writeln!(stdout, "{}", diagnostic_json(d, sources));
            }
        }
    };
    let c = match pipeline::compile(f, loader, &Options::default()) {
        Ok(c) => c,
        Err(e) => {
            report(&e.diags, &e.sources);
            let n = e.diags.len().max(1);
            if format == MessageFormat::Human {
                let _ = writeln!(stderr, "\n{}: {n} error{} found", f.display(), plural(n));
            }
            return n;
        }
    };
    let (n_tests, diags) = check_tests(f, loader, &mut report);
    if diags > 0 {
        if format == MessageFormat::Human {
            let _ = writeln!(
                stderr,
                "\n{}: {diags} error{} found in its tests",
                f.display(),
                plural(diags)
            );
        }
        return diags;
    }
    if format == MessageFormat::Json {
        return 0;
    }
    let ir = c.checked.ir();
    let count = |n: usize, what: &str| format!("{n} {what}{}", plural(n));
    // `dt` is parameter 0 of every circuit; report the circuit's own parameters.
    let _ = writeln!(
        stdout,
        "ok {} (circuit {}: {}, {} + dt, {}, {}, {})",
        f.display(),
        ir.name,
        count(ir.states.len(), "state"),
        count(ir.params.len() - 1, "param"),
        count(ir.inputs.len(), "input"),
        count(ir.outputs.len(), "output"),
        count(n_tests, "test"),
    );
    // Where every import resolved (the root file is source 0).
    for src in c.sources.files.iter().skip(1) {
        let origin = if crate::std_lib::under_std(&src.path).is_some() {
            " (standard library, built into spinal)"
        } else {
            ""
        };
        let _ = writeln!(stdout, "  uses {}{origin}", src.path.display());
    }
    0
}

/// Compiles every `test` block of `file` and checks its settings, as `spinal test` would before
/// running it; reports the diagnostics. Returns the number of tests and of errors.
fn check_tests(
    file: &Path,
    loader: &mut dyn Loader,
    report: &mut dyn FnMut(&[Diagnostic], &SourceMap),
) -> (usize, usize) {
    let names = match pipeline::list_tests(file, loader) {
        Ok(n) => n,
        Err(f) => {
            report(&f.diags, &f.sources);
            return (0, f.diags.len().max(1));
        }
    };
    let mut errors = 0;
    for name in &names {
        let (diags, sources) = match pipeline::compile_test(file, name, loader) {
            Err(f) => (f.diags, f.sources),
            Ok(t) => match spinal_compiler::scenario::plan(&t, file) {
                Ok(_) => continue,
                Err(d) => (d, t.compiled.sources),
            },
        };
        errors += diags.len();
        report(&diags, &sources);
    }
    (names.len(), errors)
}

/// A diagnostic as one JSON object: where it points (the primary label's file, 1-based line
/// and column), every label with its byte span and end, the hints and the rendered text.
fn diagnostic_json(d: &Diagnostic, sources: &SourceMap) -> serde_json::Value {
    let place = |span: spinal_grammar::Span| {
        // No file (a file that could not be read): no line or column either.
        let file = sources.get(span.source);
        let (line, column) = file.map(|f| span.line_col(&f.text)).unzip();
        let (end_line, end_column) = file
            .map(|f| spinal_grammar::span::line_col(&f.text, span.end as usize))
            .unzip();
        serde_json::json!({
            "file": file.map(|f| f.path.display().to_string()),
            "start": span.start,
            "end": span.end,
            "line": line,
            "column": column,
            "end_line": end_line,
            "end_column": end_column,
        })
    };
    let primary = d.labels.iter().find(|l| l.primary).or(d.labels.first());
    let at = primary.map(|l| place(l.span));
    serde_json::json!({
        "type": "diagnostic",
        "severity": match d.severity { Severity::Error => "error", Severity::Warning => "warning" },
        "code": d.code.as_str(),
        "message": d.message,
        "file": at.as_ref().and_then(|a| a["file"].as_str().map(str::to_string)),
        "line": at.as_ref().map(|a| a["line"].clone()),
        "column": at.as_ref().map(|a| a["column"].clone()),
        "labels": d.labels.iter().map(|l| {
            let mut v = place(l.span);
            v["message"] = serde_json::json!(l.message);
            v["primary"] = serde_json::json!(l.primary);
            v
        }).collect::<Vec<_>>(),
        "hints": d.hints,
        "rendered": spinal_compiler::render::render_all(std::slice::from_ref(d), sources),
    })
}
