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
        ..Options::default()
    };
    // A circuit with errors is reported, not drawn.
    let Some(compiled) = compile_or_report(&a.file, loader, &opts, stderr) else {
        return 1;
    };
    let (sources, files, _) = pipeline::parse_all(&a.file, loader);
    let built = if a.expand {
        Ok(graph::expanded(&compiled.checked))
    } else {
        graph::build(&sources, &files, a.circuit.as_deref())
    };
    let mut g = match built {
        Ok(g) => g,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    if !a.expand {
        g.mark_rates(&compiled.checked);
    }
    let svg = a
        .out
        .as_ref()
        .is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg")));
    let graphviz_first = a.dot || a.layout == crate::args::GraphLayout::Auto;
    let text = match (svg, graphviz_first) {
        (true, true) => match graphviz(&g.to_dot()) {
            Some(t) => t,
            None => {
                let _ = writeln!(
                    stderr,
                    "note: Graphviz's `dot` is not installed (Debian: `apt-get install graphviz`); \
                     drawn with spinal's own layout"
                );
                g.to_svg()
            }
        },
        (true, false) => g.to_svg(),
        (false, _) => g.to_dot(),
    };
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

/// `dot -Tsvg` on the DOT text, if Graphviz is installed and succeeds.
fn graphviz(dot: &str) -> Option<String> {
    use std::process::{Command, Stdio};
    let mut child = Command::new("dot")
        .arg("-Tsvg")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    child.stdin.take()?.write_all(dot.as_bytes()).ok()?;
    let out = child.wait_with_output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}
