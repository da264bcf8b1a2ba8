//! `spinal test [PATH...]`: run the `test` scenarios of circuit files, compare with (or write)
//! their snapshot files beside the file.
use crate::print_diagnostics;
use std::io::Write;
use std::path::{Path, PathBuf};

use spinal_compiler::instance::Backend;
use spinal_compiler::pipeline::{self};
use spinal_compiler::scenario;
use spinal_compiler::sources::Loader;
use spinal_compiler::trace::{self};

use crate::args::*;

pub fn test_cmd(
    a: TestArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let backend = backend_of(a.backend, OptArg::Speed);
    let write_pending = std::env::var_os("CI").is_none();
    let (mut passed, mut failed) = (0usize, 0usize);
    let paths = if a.paths.is_empty() {
        vec![PathBuf::from(".")]
    } else {
        a.paths.clone()
    };
    let files = match crate::circuit_paths::circuit_files(&paths) {
        Ok(f) => f,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    for file in files {
        let names = match pipeline::list_tests(&file, loader) {
            Ok(n) => n,
            Err(f) => {
                print_diagnostics(stderr, &f.diags, &f.sources);
                let _ = writeln!(
                    stdout,
                    "test {} ... FAILED (does not parse)",
                    file.display()
                );
                failed += 1;
                continue;
            }
        };
        let mut reported: Vec<spinal_grammar::Diagnostic> = Vec::new();
        for name in names {
            let label = format!("{}::{name}", file.display());
            if a.filter
                .as_ref()
                .is_some_and(|f| !label.contains(f.as_str()))
            {
                continue;
            }
            let compiled = match pipeline::compile_test(&file, &name, loader) {
                Ok(c) => c,
                Err(f) => {
                    // An error in a file every test imports is the same for each test: print
                    // each diagnostic once per file.
                    let fresh: Vec<_> = f
                        .diags
                        .iter()
                        .filter(|d| !reported.contains(*d))
                        .cloned()
                        .collect();
                    print_diagnostics(stderr, &fresh, &f.sources);
                    reported.extend(fresh);
                    let _ = writeln!(stdout, "test {label} ... FAILED (does not compile)");
                    failed += 1;
                    continue;
                }
            };
            let plan = match spinal_compiler::scenario::plan(&compiled, &file) {
                Ok(p) => p,
                Err(d) => {
                    print_diagnostics(stderr, &d, &compiled.compiled.sources);
                    let _ = writeln!(stdout, "test {label} ... FAILED (bad settings)");
                    failed += 1;
                    continue;
                }
            };
            let outcome = run_one(
                &file,
                &compiled,
                &plan,
                backend,
                loader,
                a.accept,
                write_pending,
            );
            if outcome.failures.is_empty() {
                passed += 1;
                let _ = writeln!(stdout, "test {label} ... ok ({} steps)", plan.steps);
            } else {
                failed += 1;
                let _ = writeln!(stdout, "test {label} ... FAILED");
                for f in &outcome.failures {
                    let _ = writeln!(stdout, "    {f}");
                }
            }
            for n in &outcome.notes {
                let _ = writeln!(stdout, "    {n}");
            }
        }
    }
    let _ = writeln!(stdout, "{passed} passed, {failed} failed");
    if failed > 0 { 1 } else { 0 }
}

/// Runs one test and settles its snapshot file: compare with the stored one (writing a
/// `.snap.new` beside it on a difference when `write_pending`), or write it with `accept`.
fn run_one(
    file: &Path,
    t: &spinal_compiler::pipeline::CompiledTest,
    plan: &scenario::Plan,
    backend: Backend,
    loader: &mut dyn Loader,
    accept: bool,
    write_pending: bool,
) -> scenario::Outcome {
    let mut input_rows = None;
    if let Some(csv) = &plan.inputs_csv {
        let names: Vec<String> = t
            .compiled
            .checked
            .ir()
            .inputs
            .values()
            .map(|i| i.name.clone())
            .collect();
        match loader
            .load(csv)
            .map_err(|e| e.to_string())
            .and_then(|b| String::from_utf8(b).map_err(|_| "not UTF-8 text".to_string()))
            .and_then(|s| trace::parse_inputs_csv(&s, &names))
        {
            Ok(rows) => input_rows = Some(rows),
            Err(e) => {
                let mut out = scenario::Outcome::default();
                out.failures
                    .push(format!("inputs `{}`: {e}", csv.display()));
                return out;
            }
        }
    }
    let ran = scenario::run(t, plan, backend, input_rows);
    let mut out = ran.outcome;
    let Some(body) = ran.snapshot else {
        return out;
    };
    let name = &t.test.name.name;
    let path = scenario::snapshot_path(file, name);
    let pending = path.with_extension("snap.new");
    let stored = std::fs::read_to_string(&path).ok();
    let write = |p: &Path| -> Result<(), String> {
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(|e| e.to_string())?;
        }
        std::fs::write(p, scenario::snapshot_text(file, name, &body)).map_err(|e| e.to_string())
    };
    if accept {
        let _ = std::fs::remove_file(&pending);
        if !scenario::snapshot_unchanged(stored.as_deref(), &body) {
            match write(&path) {
                Ok(()) => out
                    .notes
                    .push(format!("snapshot written: {}", path.display())),
                Err(e) => out
                    .failures
                    .push(format!("cannot write {}: {e}", path.display())),
            }
        }
        return out;
    }
    match scenario::compare_snapshot(stored.as_deref(), &body, plan.tolerance) {
        scenario::SnapshotVerdict::Same => {
            let _ = std::fs::remove_file(&pending);
        }
        scenario::SnapshotVerdict::Missing => {
            // A new test: its expectations decide; the snapshot appears with `--accept`.
            out.notes.push(format!(
                "no snapshot yet at {}; `spinal test --accept` writes it",
                path.display()
            ));
        }
        scenario::SnapshotVerdict::Differs(d) => {
            out.failures
                .push(format!("snapshot {}: {d}", path.display()));
            if write_pending {
                let _ = write(&pending);
            }
        }
    }
    out
}
