//! `spinal fmt [--check] PATH...`: the canonical layout of `spinal_grammar::format`, written
//! back in place (or, with `--check`, only reported).
use std::io::Write;

use spinal_compiler::sources::SourceMap;

use crate::args::FmtArgs;

pub fn fmt_cmd(a: FmtArgs, stdout: &mut dyn Write, stderr: &mut dyn Write) -> i32 {
    let files = match crate::circuit_paths::circuit_files(&a.paths) {
        Ok(f) => f,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let (mut failed, mut changed) = (false, 0usize);
    for f in &files {
        let text = match std::fs::read_to_string(f) {
            Ok(t) => t,
            Err(e) => {
                let _ = writeln!(stderr, "error: cannot read {}: {e}", f.display());
                failed = true;
                continue;
            }
        };
        let formatted = match spinal_grammar::format::format(&text) {
            Ok(t) => t,
            Err(d) => {
                let mut sources = SourceMap::default();
                sources.add(f.clone(), text);
                crate::print_diagnostics(stderr, &[d], &sources);
                failed = true;
                continue;
            }
        };
        if formatted == text {
            continue;
        }
        changed += 1;
        if a.check {
            let _ = writeln!(stdout, "not formatted: {}", f.display());
        } else if let Err(e) = std::fs::write(f, formatted) {
            let _ = writeln!(stderr, "error: cannot write {}: {e}", f.display());
            failed = true;
        } else {
            let _ = writeln!(stdout, "formatted {}", f.display());
        }
    }
    let verb = if a.check { "to format" } else { "formatted" };
    let _ = writeln!(stdout, "{} files checked, {changed} {verb}", files.len());
    if failed || (a.check && changed > 0) {
        1
    } else {
        0
    }
}
