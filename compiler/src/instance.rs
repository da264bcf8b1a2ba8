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

/// Builds an instance of `checked` (with `probes` recorded after the outputs).
/// The JIT reuses code compiled earlier in this process for the same sources and options.
pub fn instantiate(
    sources: &SourceMap,
    checked: &Arc<Checked>,
    probes: &[(String, Probe)],
    backend: Backend,
) -> Result<Box<dyn Circuit>, CodegenError> {
    let layout = Layout::new(checked, probes);
    match backend {
        Backend::Interp => Ok(Box::new(Interp::new(Arc::new(Program::new(
            Arc::clone(checked),
            layout,
        ))))),
        Backend::Jit(opts) => {
            let names: Vec<String> = probes.iter().map(|(n, _)| n.clone()).collect();
            let extra = format!("{}:{}", checked.ir().integrator.name(), checked.ir().name);
            let key = codegen::content_key(sources, &checked.ir().name, &names, &extra, &opts);
            let (code, _) = codegen::compile_cached(key, checked, &layout, &opts)?;
            Ok(Box::new(JitCircuit::new(
                code,
                Arc::clone(checked),
                Arc::new(layout),
            )))
        }
    }
}
