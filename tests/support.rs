//! Shared helpers: repository paths, compiling, running the interpreter into a trace.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use spinal_cli::FsLoader;
use spinal_compiler::interp::{Interp, Program};
use spinal_compiler::layout::{Layout, Probe};
use spinal_compiler::pipeline::{self, Compiled, Options};
use spinal_compiler::trace::{self, InputPlan};
use spinal_runtime::Circuit;

/// The repository root (tests run with the package directory `tests/` as cwd).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

/// A path relative to the repository root, as users write it.
pub fn rel(p: &Path) -> PathBuf {
    p.strip_prefix(root()).unwrap_or(p).to_path_buf()
}

/// Compiles a file given relative to the repository root; panics with rendered diagnostics.
pub fn compile(path: &str) -> Compiled {
    match pipeline::compile(
        Path::new(path),
        &mut FsLoader::rooted(root()),
        &Options::default(),
    ) {
        Ok(c) => c,
        Err(f) => panic!(
            "{path} did not compile:\n{}",
            spinal_compiler::render::render_all(&f.diags, &f.sources)
        ),
    }
}

/// Compiles circuit `name` of a file given relative to the repository root.
pub fn compile_with(path: &str, name: &str) -> Compiled {
    let opts = Options {
        circuit: Some(name.into()),
        ..Options::default()
    };
    match pipeline::compile(Path::new(path), &mut FsLoader::rooted(root()), &opts) {
        Ok(c) => c,
        Err(f) => panic!(
            "{path} did not compile:
{}",
            spinal_compiler::render::render_all(&f.diags, &f.sources)
        ),
    }
}

/// Compiles in-memory source; returns rendered diagnostics on failure.
pub fn compile_src(src: &str) -> Result<Compiled, String> {
    pipeline::compile_str("test.circuit", src, &Options::default())
        .map_err(|f| spinal_compiler::render::render_all(&f.diags, &f.sources))
}

pub fn interp(c: Compiled, probes: &[&str]) -> Interp {
    let ir = c.checked.ir();
    let probes: Vec<(String, Probe)> = probes
        .iter()
        .map(|p| {
            (
                p.to_string(),
                spinal_compiler::layout::find_probe(ir, p)
                    .unwrap_or_else(|| panic!("no probe {p}")),
            )
        })
        .collect();
    let layout = Layout::new(&c.checked, &probes);
    Interp::new(Arc::new(Program::new(c.checked, layout)))
}

/// Runs `steps` steps with default inputs; returns rows of outputs (and probes).
pub fn run_rows(c: &mut dyn Circuit, steps: usize) -> Vec<Vec<f64>> {
    let inputs: Vec<f64> = c.inputs().iter().map(|i| i.default).collect();
    let mut out = vec![0.0; c.outputs().len()];
    let mut rows = Vec::with_capacity(steps);
    for _ in 0..steps {
        c.step(&inputs, &mut out);
        rows.push(out.clone());
    }
    rows
}

/// The CSV trace of `steps` steps, as `spinal run` prints it.
pub fn csv_trace(c: &mut dyn Circuit, steps: u64) -> String {
    let plan = InputPlan::defaults(c);
    let mut buf = Vec::new();
    trace::run(c, steps, &plan, &mut buf).expect("trace");
    String::from_utf8(buf).expect("utf8")
}

/// Every library circuit, sorted, relative to the repository root.
pub fn library() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root().join("circuits")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("circuits dir").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "circuit") {
                out.push(rel(&p));
            }
        }
    }
    out.sort();
    out
}

/// The library's circuits and the fixtures that exercise what the library does not (every
/// language form, array ports), as the backend-agreement tests run them.
pub fn library_and_fixtures() -> Vec<PathBuf> {
    let mut files = library();
    for fixture in ["tour", "array_ports"] {
        let path = format!("tests/fixtures/ok/{fixture}.circuit");
        files.push(rel(&root().join(path)));
    }
    files
}

/// Runs the CLI in-process with paths relative to the repository root.
pub fn cli(args: &[&str]) -> (i32, String, String) {
    let mut argv: Vec<std::ffi::OsString> = vec!["spinal".into()];
    argv.extend(args.iter().map(|a| std::ffi::OsString::from(*a)));
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = spinal_cli::run_with(argv, &mut FsLoader::rooted(root()), &mut out, &mut err);
    (
        code,
        String::from_utf8_lossy(&out).into_owned(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

/// A fresh, empty scratch folder for one test (under cargo's per-target temporary folder, so
/// parallel test binaries and reruns never share one).
pub fn scratch_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("scratch")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

/// The fields of one CSV line as RFC 4180 reads them (a quoted field may hold commas; `""` is
/// a quote): the trials table quotes its replay lines (`spinal_runtime::csv::text_field`).
pub fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                fields.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            _ => fields.last_mut().unwrap().push(ch),
        }
    }
    fields
}
