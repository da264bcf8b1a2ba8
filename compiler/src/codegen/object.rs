//! Ahead-of-time compilation: the same entry points as the JIT (`super::define`), emitted into
//! a relocatable ELF object for x86-64 or aarch64 Linux instead of executable memory.
//!
//! The object exports `{prefix}_prepare`, `{prefix}_step`, `{prefix}_init` and
//! `{prefix}_outputs` (C ABI) and
//! imports the pinned math functions it uses under their `spinal_*` names; the artefact's
//! C header (`crate::export::header`) documents both.

use cranelift_codegen::settings::{self, Configurable};
use cranelift_module::default_libcall_names;
use cranelift_object::{ObjectBuilder, ObjectModule};

use crate::check::Checked;
use crate::layout::Layout;

use super::{CodegenError, EntryPoints, JitOptions, check_layout, define, math};

/// A machine an artefact runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// x86-64 Linux, x86-64-v2 baseline (SSE4.2): every x86-64 CPU since about 2009.
    X86_64,
    /// 64-bit ARM Linux (ARMv8-A: Raspberry Pi 3 and later, Jetson).
    Aarch64,
}

impl Target {
    pub fn triple(self) -> &'static str {
        match self {
            Target::X86_64 => "x86_64-unknown-linux-gnu",
            Target::Aarch64 => "aarch64-unknown-linux-gnu",
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Target::X86_64 => "x86_64",
            Target::Aarch64 => "aarch64",
        }
    }
    pub fn parse(s: &str) -> Option<Target> {
        match s {
            "x86_64" | "x86-64" | "amd64" => Some(Target::X86_64),
            "aarch64" | "arm64" => Some(Target::Aarch64),
            _ => None,
        }
    }
}

/// A compiled object and the buffer sizes its entry points were built for.
pub struct ObjectCode {
    /// The ELF relocatable object.
    pub bytes: Vec<u8>,
    /// State slots: the layout's, then the loop scratch.
    pub n_state: usize,
    pub n_params: usize,
    /// Values `prepare` computes after the parameters.
    pub n_hoisted: usize,
    /// The `spinal_*` math functions the object calls.
    pub imports: Vec<&'static str>,
    /// Cranelift IR instructions emitted.
    pub n_clif_insts: usize,
}

fn target_isa(
    target: Target,
    opts: &JitOptions,
) -> Result<std::sync::Arc<dyn cranelift_codegen::isa::TargetIsa>, CodegenError> {
    let err = |e: &dyn std::fmt::Display| CodegenError(e.to_string());
    let mut fb = settings::builder();
    fb.set("opt_level", opts.opt_level.setting())
        .map_err(|e| err(&e))?;
    // Position-independent code links into executables (PIE or not) and shared libraries.
    fb.set("is_pic", "true").map_err(|e| err(&e))?;
    fb.set("use_colocated_libcalls", "false")
        .map_err(|e| err(&e))?;
    let mut ib = cranelift_codegen::isa::lookup_by_name(target.triple()).map_err(|e| err(&e))?;
    if target == Target::X86_64 {
        for f in [
            "has_sse3",
            "has_ssse3",
            "has_sse41",
            "has_sse42",
            "has_popcnt",
        ] {
            ib.enable(f).map_err(|e| err(&e))?;
        }
    }
    ib.finish(settings::Flags::new(fb)).map_err(|e| err(&e))
}

/// Compiles a checked circuit into an object for `target`, its symbols prefixed `prefix`
/// (a C identifier).
pub fn compile_object(
    checked: &Checked,
    layout: &Layout,
    target: Target,
    prefix: &str,
) -> Result<ObjectCode, CodegenError> {
    check_layout(checked, layout).map_err(CodegenError)?;
    let opts = JitOptions::default();
    let isa = target_isa(target, &opts)?;
    let builder = ObjectBuilder::new(isa, format!("{prefix}.o"), default_libcall_names())
        .map_err(|e| CodegenError(e.to_string()))?;
    let mut module = ObjectModule::new(builder);
    let entries = EntryPoints::Aot {
        prefix: prefix.to_string(),
    };
    let d = define(&mut module, checked, layout, &opts, &entries)?;
    let bytes = module
        .finish()
        .emit()
        .map_err(|e| CodegenError(e.to_string()))?;
    Ok(ObjectCode {
        bytes,
        n_state: layout.n_state + d.n_scratch,
        n_params: checked.ir().params.len(),
        n_hoisted: d.n_hoisted,
        imports: math::used_math(checked.ir()),
        n_clif_insts: d.times.n_clif_insts,
    })
}
