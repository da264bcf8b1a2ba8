//! `spinal check PATH...`: compile each file (a folder: every `.circuit` file under it) and every
//! `test` block in it; report diagnostics.
use std::io::Write;
use std::path::{Path, PathBuf};

use spinal_compiler::pipeline::{self, Options};
use spinal_compiler::sources::Loader;

use crate::{compile_or_report, plural, print_diagnostics};

pub fn check(
    files: &[PathBuf],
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
        let Some(c) = compile_or_report(f, loader, &Options::default(), stderr) else {
            failed += 1;
            continue;
        };
        let (n_tests, diags) = check_tests(f, loader, stderr);
        if diags > 0 {
            let _ = writeln!(
                stderr,
                "\n{}: {diags} error{} found in its tests",
                f.display(),
                plural(diags)
            );
            failed += 1;
            continue;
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
    }
    if failed > 0 { 1 } else { 0 }
}

/// Compiles every `test` block of `file` and checks its settings, as `spinal test` would before
/// running it; renders the diagnostics. Returns the number of tests and of errors.
fn check_tests(file: &Path, loader: &mut dyn Loader, stderr: &mut dyn Write) -> (usize, usize) {
    let names = match pipeline::list_tests(file, loader) {
        Ok(n) => n,
        Err(f) => {
            print_diagnostics(stderr, &f.diags, &f.sources);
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
        print_diagnostics(stderr, &diags, &sources);
    }
    (names.len(), errors)
}
