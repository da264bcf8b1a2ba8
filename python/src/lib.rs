//! `spinal._spinal`: the Rust core of the Python package (`python/pysrc/spinal` wraps it).
//!
//! * `compile` → `Circuit`: a compiled circuit on the JIT or the interpreter, with `run`
//!   (a whole run in Rust, NumPy arrays out), `step`, parameters and ports;
//! * `sweep`: many parameter sets of one circuit on every core (`spinal_lab::sweep`);
//! * `simulate` and `SimSession`: closed-loop runs on a simulated robot (`spinal_lab::sim`),
//!   whole or tick by tick (the Gymnasium environment).
//!
//! Diagnostics become `spinal.CircuitError` with the rendered diagnostic as the message.

mod circuit;
mod progress;
mod render;
mod session;
mod sweep;
mod trials;
mod tune;

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use spinal_compiler::instance::Backend;
use spinal_compiler::pipeline::{self, Compiled, Options};
use spinal_compiler::sources::Loader;

pyo3::create_exception!(
    spinal,
    CircuitError,
    pyo3::exceptions::PyValueError,
    "A circuit that does not compile; the message is the rendered diagnostic."
);

/// The CLI's loader (the standard library, `SPINAL_PATH`), plus one file held in memory.
struct SourceLoader {
    fs: spinal_lab::FsLoader,
    memory: Option<(PathBuf, String)>,
}

impl Loader for SourceLoader {
    fn load(&mut self, path: &Path) -> std::io::Result<Vec<u8>> {
        match &self.memory {
            Some((p, text)) if p == path => Ok(text.clone().into_bytes()),
            _ => self.fs.load(path),
        }
    }
    fn resolve_import(&mut self, from: &Path, target: &str) -> PathBuf {
        self.fs.resolve_import(from, target)
    }
}

/// Compiles a path or source text (anything containing a newline or `{` is source).
pub(crate) fn compile_any(path_or_source: &str, circuit: Option<String>) -> PyResult<Compiled> {
    let is_source = path_or_source.contains('\n') || path_or_source.contains('{');
    let (root, memory) = if is_source {
        let p = PathBuf::from("<source>.circuit");
        (p.clone(), Some((p, path_or_source.to_string())))
    } else if spinal_lab::std_lib::under_std(std::path::Path::new(path_or_source)).is_some() {
        // The spelling `import` uses: `std/neurons/matsuoka`, the `.circuit` optional.
        (spinal_lab::std_lib::import_path(path_or_source), None)
    } else {
        (PathBuf::from(path_or_source), None)
    };
    let mut loader = SourceLoader {
        fs: spinal_lab::FsLoader::from_env(),
        memory,
    };
    pipeline::compile(
        &root,
        &mut loader,
        &Options {
            circuit,
            ..Options::default()
        },
    )
    .map_err(|f| {
        CircuitError::new_err(
            spinal_compiler::render::render_all(&f.diags, &f.sources)
                .trim_end()
                .to_string(),
        )
    })
}

pub(crate) fn backend_of(name: &str) -> PyResult<Backend> {
    match name {
        "jit" => Ok(Backend::Jit(Default::default())),
        "interp" | "interpreter" => Ok(Backend::Interp),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "backend `{other}`: expected \"jit\" or \"interp\""
        ))),
    }
}

/// compile(path_or_source, backend="jit", circuit=None, probes=None) -> Circuit
///
/// Compiles a `.circuit` file (a path) or source text into a circuit on the JIT (native code,
/// the default) or the reference interpreter. `circuit` picks a circuit of the file (default:
/// the last one); `probes` records internal states or values beside the outputs
/// (`"legs[0].u_e"`). Raises `CircuitError` with the rendered diagnostics if it does not
/// compile.
#[pyfunction]
#[pyo3(signature = (path_or_source, backend = "jit", circuit = None, probes = None))]
fn compile(
    path_or_source: &str,
    backend: &str,
    circuit: Option<String>,
    probes: Option<Vec<String>>,
) -> PyResult<circuit::Circuit> {
    let compiled = compile_any(path_or_source, circuit)?;
    circuit::Circuit::new(compiled, backend, probes.unwrap_or_default())
}

#[pymodule]
fn _spinal(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CircuitError", m.py().get_type::<CircuitError>())?;
    m.add_class::<circuit::Circuit>()?;
    m.add_class::<session::SimSession>()?;
    m.add_class::<render::Renderer>()?;
    m.add_class::<tune::Tuner>()?;
    m.add_function(wrap_pyfunction!(compile, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(session::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(trials::trials, m)?)?;
    m.add_function(wrap_pyfunction!(trials::param_values, m)?)?;
    m.add_function(wrap_pyfunction!(trials::model_values, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
