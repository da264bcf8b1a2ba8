//! `spinal graph FILE [--circuit NAME] [-o FILE.dot|FILE.svg]`: see `spinal_compiler::graph`.
use std::io::Write;

use spinal_compiler::graph;
use spinal_compiler::pipeline::{self, Options};
use spinal_compiler::sources::Loader;

use crate::args::GraphArgs;
use crate::compile_or_report;

pub fn graph_cmd(
    a: GraphArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let opts = Options {
        circuit: a.circuit.clone(),
    };
    // A circuit with errors is reported, not drawn.
    if compile_or_report(&a.file, loader, &opts, stderr).is_none() {
        return 1;
    }
    let (sources, files, _) = pipeline::parse_all(&a.file, loader);
    let g = match graph::build(&sources, &files, a.circuit.as_deref()) {
        Ok(g) => g,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let svg = a
        .out
        .as_ref()
        .is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg")));
    let text = if svg { g.to_svg() } else { g.to_dot() };
    match &a.out {
        None => {
            let _ = write!(stdout, "{text}");
            0
        }
        Some(p) => match std::fs::write(p, text) {
            Ok(()) => {
                let _ = writeln!(
                    stdout,
                    "wrote {} ({} nodes, {} edges)",
                    p.display(),
                    g.nodes.len(),
                    g.edges.len()
                );
                0
            }
            Err(e) => {
                let _ = writeln!(stderr, "error: cannot write {}: {e}", p.display());
                1
            }
        },
    }
}
