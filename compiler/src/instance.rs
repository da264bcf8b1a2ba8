//! Making a running instance of a compiled circuit on the chosen backend.

use std::sync::Arc;

use spinal_runtime::Circuit;

use crate::check::Checked;
use crate::codegen::{self, CodegenError, JitCircuit, JitOptions};
use crate::interp::{Interp, Program};
use crate::layout::{Layout, Probe};
use crate::sources::SourceMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    Jit(JitOptions),
    Interp,
}

/// Builds an instance of `checked` (with `probes` recorded after the outputs). Instances are
/// `Send`: a host may step one on another thread (Python releases its lock while a run goes).
/// The JIT reuses code compiled earlier in this process for an identical circuit, layout and
/// options (`codegen::compile_cached`).
pub fn instantiate(
    _sources: &SourceMap,
    checked: &Arc<Checked>,
    probes: &[(String, Probe)],
    backend: Backend,
) -> Result<Box<dyn Circuit + Send>, CodegenError> {
    let layout = Layout::new(checked, probes);
    match backend {
        Backend::Interp => Ok(Box::new(Interp::new(Arc::new(Program::new(
            Arc::clone(checked),
            layout,
        ))))),
        Backend::Jit(opts) => {
            let layout = Arc::new(layout);
            let (code, _) = codegen::compile_cached(checked, &layout, &opts)?;
            Ok(Box::new(JitCircuit::new(
                code,
                Arc::clone(checked),
                layout,
            )?))
        }
    }
}
