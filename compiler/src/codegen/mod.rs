//! The Cranelift JIT backend. **The only module that imports Cranelift code generation**, and
//! (with `spinal_runtime`'s ABI) the only one with `unsafe`.
//!
//! [`compile`] turns a [`Checked`] circuit and its [`Layout`] into a [`JitCode`]: two native
//! functions (`prepare`, `step`) in a `JITModule` that the `JitCode` owns and frees on drop.
//! [`JitCircuit`] is a running instance implementing `spinal_runtime::Circuit`.
//! [`compile_cached`] reuses code compiled earlier in the process for an identical checked
//! circuit and layout (a bounded, least-recently-used cache).

pub mod aligned;
mod circuit;
mod emit;
mod hoist;
mod init;
mod loops;
pub(crate) mod math;
pub mod object;
mod reroll;
mod run;
mod shared;
mod small;
mod step;

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use cranelift_codegen::ir;
use cranelift_codegen::ir::{InstBuilder, UserFuncName};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_entity::EntityRef;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Linkage, Module, default_libcall_names};

pub use circuit::JitCircuit;

use crate::check::Checked;
use crate::layout::Layout;
use emit::Emitter;
use hoist::Hoisted;
use math::{MATH_IMPORTS, MathRefs};
use shared::Shared;

/// Cranelift's optimisation level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum OptLevel {
    /// No mid-end optimisation.
    None,
    /// The default: measured faster everywhere, and it compiles no slower (less code to emit):
    /// the quadruped controller 151 → 68 ns/step, ring1000 2.5 → 1.8 µs, quad4 13.8 → 13.3 ns
    /// (docs/performance.md). `None` looked faster on dense unrolled steps only while the JIT's
    /// timings were bimodal (before functions were aligned).
    #[default]
    Speed,
    SpeedAndSize,
}

impl OptLevel {
    fn setting(self) -> &'static str {
        match self {
            OptLevel::None => "none",
            OptLevel::Speed => "speed",
            OptLevel::SpeedAndSize => "speed_and_size",
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct JitOptions {
    pub opt_level: OptLevel,
    /// Keep a disassembly of the generated code (`--emit asm`).
    pub disasm: bool,
    /// Unroll node arrays instead of compiling them as loops.
    pub no_loops: bool,
    /// Fold the parameter values, and everything `prepare` computes from them, into the code
    /// as constants (JIT only): the fastest step for one parameter set. A parameter change
    /// recompiles the instance's code (milliseconds; see `JitCircuit::set_param`).
    pub specialize: bool,
}

/// Time spent in each part of code generation.
#[derive(Clone, Copy, Debug, Default)]
pub struct CodegenTimes {
    /// Planning: which node arrays become loops, what `prepare` hoists.
    pub plan_s: f64,
    /// Building Cranelift IR from the circuit IR.
    pub build_ir_s: f64,
    /// Cranelift: optimisation, instruction selection, register allocation, emission, linking.
    pub cranelift_s: f64,
    pub n_clif_insts: usize,
}

/// A JIT-compiled circuit: the module holding the code and the two entry points.
pub struct JitCode {
    module: Option<JITModule>,
    step: StepFn,
    /// Many steps per call: `(state, inputs, in_stride, trace, params, steps) -> 1` when
    /// a step held a non-finite state or output (`run::emit_run`).
    run: RunFn,
    prepare: PrepareFn,
    n_hoisted: usize,
    /// State slots after `layout.n_state` used as scratch by loops over node arrays.
    n_scratch: usize,
    /// The buffers the code was compiled for.
    fingerprint: LayoutFingerprint,
    /// The circuit the code was compiled for: an instance is only made for it (or an equal one),
    /// never for another circuit whose buffers happen to have the same shapes.
    checked: Arc<Checked>,
    /// Node arrays compiled as loops: (path, instances).
    pub loops: Vec<(String, u32)>,
    /// The parameter values folded into the code (`JitOptions::specialize`), else `None`.
    pub specialized_for: Option<Specialization>,
    /// What the code was compiled with (a specialised instance recompiles with them).
    pub opts: JitOptions,
    /// The generated Cranelift IR, annotated with source names.
    pub clif: String,
    /// The machine code as text (Cranelift's disassembly of its VCode).
    pub asm: String,
    pub times: CodegenTimes,
}

type StepFn = unsafe extern "C" fn(*mut f64, *const f64, *mut f64, *const f64);
type PrepareFn = unsafe extern "C" fn(*mut f64);
type RunFn = unsafe extern "C" fn(*mut f64, *const f64, usize, *mut f64, *const f64, usize) -> u32;

// SAFETY: the code pointers refer to immutable, finalized machine code owned by `module`, which
// is only touched again in `drop`; the functions themselves keep no global state.
unsafe impl Send for JitCode {}
// SAFETY: as above; calling the functions concurrently on distinct buffers is sound.
unsafe impl Sync for JitCode {}

impl Drop for JitCode {
    fn drop(&mut self) {
        if let Some(m) = self.module.take() {
            // SAFETY: `JitCode` is the only owner of the module; every `JitCircuit` holds an
            // `Arc<JitCode>`, so no instance can still call into this code once we are dropped.
            unsafe { m.free_memory() };
        }
    }
}

/// Why code generation failed (an internal error: checked IR always compiles).
#[derive(Debug)]
pub struct CodegenError(pub String);

impl std::fmt::Display for CodegenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "internal code generation error: {}", self.0)
    }
}

fn isa(opts: &JitOptions) -> Result<Arc<dyn cranelift_codegen::isa::TargetIsa>, CodegenError> {
    let mut fb = settings::builder();
    let set = |fb: &mut settings::Builder, k: &str, v: &str| {
        fb.set(k, v)
            .map_err(|e| CodegenError(format!("{k}={v}: {e}")))
    };
    set(&mut fb, "opt_level", opts.opt_level.setting())?;
    // Cranelift's IR verifier runs in debug builds (every test); a release build trusts the
    // lowering the tests verified (it was 5 % of ring1000's compile time).
    let verify = if cfg!(debug_assertions) {
        "true"
    } else {
        "false"
    };
    set(&mut fb, "enable_verifier", verify)?;
    set(&mut fb, "log2_min_function_alignment", "6")?;
    set(&mut fb, "is_pic", "false")?;
    set(&mut fb, "use_colocated_libcalls", "false")?;
    let builder = cranelift_native::builder()
        .map_err(|e| CodegenError(format!("host not supported: {e}")))?;
    builder
        .finish(settings::Flags::new(fb))
        .map_err(|e| CodegenError(e.to_string()))
}

thread_local! {
    static COMPILATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// How many times [`compile`] ran on the calling thread (tests use it to show that a parameter
/// change or a cache hit compiles nothing).
pub fn compilations_on_this_thread() -> u64 {
    COMPILATIONS.with(|c| c.get())
}

/// What a specialised compilation folds in: the parameter values, except the *free*
/// parameters (and everything computed from them), which stay loads so that changing them
/// needs no recompilation — a sweep's swept parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Specialization {
    pub values: Vec<f64>,
    /// Per parameter: not folded. Closed under derivation (a default reading a free parameter
    /// is free).
    pub free: Vec<bool>,
}

impl Specialization {
    /// The parameter defaults of `checked`, with `free` (and what derives from them) left free.
    pub fn defaults(checked: &Checked, free: &[bool]) -> Specialization {
        let ir = checked.ir();
        let n = ir.params.len();
        let mut values = vec![0.0; n];
        crate::params::compute(checked, &vec![None; n], &mut values, &mut Vec::new());
        let mut closed: Vec<bool> = (0..n)
            .map(|i| free.get(i).copied().unwrap_or(false))
            .collect();
        for &p in &checked.param_order {
            if !closed[p.index()] && hoist::reads_free(ir, ir.params[p].default, &closed) {
                closed[p.index()] = true;
            }
        }
        Specialization {
            values,
            free: closed,
        }
    }
}

/// Compiles a checked circuit to native code (specialised for the parameter defaults when
/// `opts.specialize`).
pub fn compile(
    checked: &Arc<Checked>,
    layout: &Layout,
    opts: &JitOptions,
) -> Result<JitCode, CodegenError> {
    let spec = opts
        .specialize
        .then(|| Specialization::defaults(checked, &[]));
    compile_for(checked, layout, opts, spec)
}

/// Compiles `checked` specialised for its parameter defaults except the `free` parameters,
/// which a running instance changes without recompiling (`free[i]` for parameter `i`).
pub fn compile_specialized(
    checked: &Arc<Checked>,
    layout: &Layout,
    opts: &JitOptions,
    free: &[bool],
) -> Result<JitCode, CodegenError> {
    let opts = JitOptions {
        specialize: true,
        ..*opts
    };
    compile_for(
        checked,
        layout,
        &opts,
        Some(Specialization::defaults(checked, free)),
    )
}

/// [`compile`] with what a specialised compilation folds in.
pub(super) fn compile_for(
    checked: &Arc<Checked>,
    layout: &Layout,
    opts: &JitOptions,
    spec: Option<Specialization>,
) -> Result<JitCode, CodegenError> {
    check_layout(checked, layout).map_err(CodegenError)?;
    let n = checked.ir().params.len();
    if spec
        .as_ref()
        .is_some_and(|s| s.values.len() != n || s.free.len() != n)
    {
        return Err(CodegenError(
            "specialised for the wrong number of parameters".into(),
        ));
    }
    COMPILATIONS.with(|c| c.set(c.get() + 1));
    let isa = isa(opts)?;
    let mut jb = JITBuilder::with_isa(isa, default_libcall_names());
    for (name, _) in MATH_IMPORTS {
        jb.symbol(*name, math::math_address(name));
    }
    let mut module = JITModule::new(jb);
    let entries = match &spec {
        Some(s) => EntryPoints::JitSpecialized { spec: s },
        None => EntryPoints::Jit,
    };
    let d = define(&mut module, checked, layout, opts, &entries)?;
    let t2 = Instant::now();
    module
        .finalize_definitions()
        .map_err(|e| CodegenError(e.to_string()))?;
    let mut times = d.times;
    times.cranelift_s += t2.elapsed().as_secs_f64();
    let prepare_ptr = module.get_finalized_function(d.prepare);
    let step_ptr = module.get_finalized_function(d.step);
    let run_ptr = module.get_finalized_function(d.run);
    // SAFETY: the pointers are finalized functions of `module` with exactly these signatures
    // (`prepare_signature`, `step_signature`, `run_signature`, the platform's default C
    // calling convention).
    let (prepare, step, run) = unsafe {
        (
            std::mem::transmute::<*const u8, PrepareFn>(prepare_ptr),
            std::mem::transmute::<*const u8, StepFn>(step_ptr),
            std::mem::transmute::<*const u8, RunFn>(run_ptr),
        )
    };
    Ok(JitCode {
        module: Some(module),
        step,
        run,
        prepare,
        n_hoisted: d.n_hoisted,
        n_scratch: d.n_scratch,
        fingerprint: LayoutFingerprint::of(checked, layout, d.n_hoisted, d.n_scratch),
        checked: Arc::clone(checked),
        loops: d.loops,
        specialized_for: spec,
        opts: *opts,
        clif: d.clif,
        asm: d.asm,
        times,
    })
}

/// Which entry points [`define`] emits, under which names.
pub(crate) enum EntryPoints<'p> {
    /// `spinal_prepare(params)` (hoisted values only) and `spinal_step`, local to a JIT module;
    /// parameter defaults and initial states are computed by the host (`params::compute`).
    Jit,
    /// As `Jit`, with these parameter values (and the hoisted values computed from them)
    /// folded into the code as constants, the free ones excepted.
    JitSpecialized { spec: &'p Specialization },
    /// `{prefix}_prepare(params)` (parameter defaults for the entries not pinned, then the
    /// hoisted values), `{prefix}_step`, `{prefix}_init(state, params)` and
    /// `{prefix}_outputs(state, inputs, outputs, params)` (the outputs of the current state),
    /// exported from an object file that runs without a Spinal process beside it.
    Aot { prefix: String },
}

/// The entry points [`define`] put into a module, and what they were built with.
pub(crate) struct Defined {
    pub prepare: FuncId,
    pub step: FuncId,
    /// `{prefix}_run`: many steps per call (`run::emit_run`).
    pub run: FuncId,
    pub n_hoisted: usize,
    pub n_scratch: usize,
    pub loops: Vec<(String, u32)>,
    pub clif: String,
    pub asm: String,
    pub times: CodegenTimes,
}

/// Emits a circuit's entry points into `module`, a JIT or an object module: the one lowering
/// from checked IR to Cranelift IR that both back ends share.
pub(crate) fn define<M: Module>(
    module: &mut M,
    checked: &Checked,
    layout: &Layout,
    opts: &JitOptions,
    entries: &EntryPoints,
) -> Result<Defined, CodegenError> {
    let ptr = module.target_config().pointer_type();
    let cc = module.target_config().default_call_conv;
    let used = math::used_math(checked.ir());
    let mut math_ids: Vec<(&'static str, FuncId)> = Vec::new();
    for (name, arity) in MATH_IMPORTS.iter().filter(|(n, _)| used.contains(n)) {
        let mut sig = ir::Signature::new(cc);
        for _ in 0..*arity {
            sig.params.push(ir::AbiParam::new(ir::types::F64));
        }
        sig.returns.push(ir::AbiParam::new(ir::types::F64));
        let id = module
            .declare_function(name, Linkage::Import, &sig)
            .map_err(|e| CodegenError(e.to_string()))?;
        math_ids.push((name, id));
    }
    let t_plan = Instant::now();
    let groups = if opts.no_loops {
        Vec::new()
    } else {
        reroll::plan(checked.ir(), layout)
    };
    let hoisted = Hoisted::plan(checked, layout, &groups);
    let n_scratch = reroll::scratch_len(&groups) as usize;
    let ir = checked.ir();
    let n_state_total = layout.n_state + n_scratch;
    // Loop scratch mirrors at most one slot per state and hoisting at most one value per
    // expression, so a layout within `MAX_SLOTS` (checked above) stays within twice that; every
    // displacement then fits an `i32` with room to spare (`layout::byte_offset`).
    let n_params_total = ir.params.len() + hoisted.n as usize;
    if n_state_total > 2 * crate::layout::MAX_SLOTS || n_params_total > 2 * crate::layout::MAX_SLOTS
    {
        return Err(CodegenError(format!(
            "buffers of {n_state_total} state and {n_params_total} parameter slots are too large to address"
        )));
    }
    let value_names: rustc_hash::FxHashMap<crate::ir::ExprId, crate::ir::ValueId> = ir
        .values
        .iter()
        .filter_map(|(id, v)| v.expr.map(|e| (ir.resolve(e), id)))
        .collect();
    let folded: Option<(Vec<f64>, Vec<bool>)> = match entries {
        EntryPoints::JitSpecialized { spec } => {
            Some(hoist::buffer_values(checked, &hoisted, &groups, spec))
        }
        _ => None,
    };
    let (prefix, linkage, which_all): (&str, Linkage, &[&str]) = match entries {
        EntryPoints::Jit | EntryPoints::JitSpecialized { .. } => {
            ("spinal", Linkage::Local, &["prepare", "step", "run"])
        }
        EntryPoints::Aot { prefix } => (
            prefix,
            Linkage::Export,
            &["prepare", "step", "init", "outputs", "run"],
        ),
    };
    let aot = matches!(entries, EntryPoints::Aot { .. });
    let mut fctx = FunctionBuilderContext::new();
    let mut ctx = module.make_context();
    let mut times = CodegenTimes {
        plan_s: t_plan.elapsed().as_secs_f64(),
        ..CodegenTimes::default()
    };
    let mut clif = String::new();
    let mut asm = String::new();
    let mut ids = Vec::new();
    for &which in which_all {
        let t0 = Instant::now();
        let sig = match which {
            "step" | "outputs" => step::step_signature(ptr, cc),
            "init" => init::init_signature(ptr, cc),
            "run" => run::run_signature(ptr, cc),
            _ => step::prepare_signature(ptr, cc),
        };
        let id = module
            .declare_function(&format!("{prefix}_{which}"), linkage, &sig)
            .map_err(|e| CodegenError(e.to_string()))?;
        ctx.func.signature = sig;
        ctx.func.name = UserFuncName::user(0, id.as_u32());
        let mut names = Vec::new();
        {
            let mut b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
            let block = b.create_block();
            b.append_block_params_for_function_params(block);
            b.switch_to_block(block);
            b.seal_block(block);
            let params: Vec<ir::Value> = b.block_params(block).to_vec();
            let mut refs = HashMap::new();
            for (name, id) in &math_ids {
                refs.insert(*name, module.declare_func_in_func(*id, b.func));
            }
            let math = MathRefs { refs };
            let shared = Shared {
                ir,
                layout,
                hoisted: &hoisted,
                math: &math,
                value_names: &value_names,
                spec: folded.as_ref().map(|(v, f)| (&v[..], &f[..])),
                fold_in_loops: opts.opt_level != OptLevel::None,
            };
            let (mem, mut mem_ro) = step::mem_flags();
            if aot && which == "prepare" {
                // The AOT `prepare` writes parameters before it reads them again.
                mem_ro = mem;
            }
            if matches!(which, "step" | "outputs" | "run") {
                mem_ro = mem_ro.with_can_move();
            }
            if which == "run" {
                // The step emitted inline in the loop, and the check of what it stored. A step
                // with node-array loops, or with many states, is called instead: the check
                // loads a loop's states anyway, a call is nothing beside such a step, emitting
                // it twice would double Cranelift's share of the compile time, and a stored
                // value the check reads stays live to the end of the step (spills).
                let n_out = layout.outputs.len() as u32;
                let n_state = layout.n_state as u32;
                let inline =
                    groups.iter().all(|g| g.small) && layout.n_state <= run::MAX_INLINE_STATES;
                let call = (!inline).then(|| module.declare_func_in_func(ids[1], b.func));
                run::emit_run(&mut b, &params, ptr, (n_state, n_out), |b, bufs| {
                    if let Some(step_ref) = call {
                        b.ins().call(step_ref, &bufs);
                        return run::StoreLog::default();
                    }
                    let mut em = Emitter::new(&shared, b, &mut names, bufs, (mem, mem_ro), which);
                    step::emit_step(&mut em, &groups, n_state);
                    em.log.take().unwrap_or_default()
                });
                b.finalize(module.target_config());
            } else {
                let bufs = match which {
                    "step" | "outputs" => [params[0], params[1], params[2], params[3]],
                    "init" => [params[0], params[1], params[1], params[1]],
                    _ => [params[0]; 4],
                };
                let mut em = Emitter::new(&shared, &mut b, &mut names, bufs, (mem, mem_ro), which);
                match which {
                    "step" => step::emit_step(&mut em, &groups, layout.n_state as u32),
                    "init" => init::emit_init(&mut em, n_state_total as i64),
                    "outputs" => step::emit_outputs_only(&mut em),
                    _ => {
                        if aot {
                            init::emit_defaults(
                                &mut em,
                                &checked.param_order,
                                crate::layout::byte_offset(n_params_total as u64),
                            );
                        }
                        step::emit_prepare(&mut em, &groups);
                    }
                }
                b.ins().return_(&[]);
                b.finalize(module.target_config());
            }
        }
        times.build_ir_s += t0.elapsed().as_secs_f64();
        times.n_clif_insts += ctx.func.dfg.num_insts();
        clif.push_str(&annotate(&ctx.func.display().to_string(), &names, which));
        let t1 = Instant::now();
        ctx.set_disasm(opts.disasm);
        module
            .define_function(id, &mut ctx)
            .map_err(|e| CodegenError(format!("{e:?}")))?;
        if let Some(v) = ctx.compiled_code().and_then(|c| c.vcode.as_ref()) {
            asm.push_str(&format!("; {prefix}_{which}\n{v}\n"));
        }
        module.clear_context(&mut ctx);
        times.cranelift_s += t1.elapsed().as_secs_f64();
        ids.push(id);
    }
    Ok(Defined {
        prepare: ids[0],
        step: ids[1],
        run: ids[ids.len() - 1],
        n_hoisted: hoisted.n as usize,
        n_scratch,
        loops: groups
            .iter()
            .map(|g| (g.array.path.clone(), g.array.n))
            .collect(),
        clif,
        asm,
        times,
    })
}

/// Appends `; name` to the lines that define named values.
fn annotate(text: &str, names: &[(ir::Value, String)], which: &str) -> String {
    let map: HashMap<String, &str> = names
        .iter()
        .map(|(v, n)| (v.to_string(), n.as_str()))
        .collect();
    let mut out = format!("; spinal_{which}\n");
    for line in text.lines() {
        let def = line.trim_start().split(" = ").next().unwrap_or("");
        match map.get(def) {
            Some(n) => out.push_str(&format!("{line}  ; {n}\n")),
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

/// What a compiled step function was built for: the exact lengths of the four buffers it reads
/// and writes, and a fingerprint of the slot assignment inside them. A [`JitCircuit`] is only
/// made when its layout has the same fingerprint, so safe code cannot run a step over buffers it
/// was not compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayoutFingerprint {
    /// Parameters, then the values `prepare` hoists.
    pub params: usize,
    /// Layout state slots, then loop scratch.
    pub state: usize,
    pub inputs: usize,
    /// Output ports and probes.
    pub outputs: usize,
    /// Hash of every state and delay slot, the probes and the entity counts (detects a layout of
    /// the same size with another slot assignment).
    pub slots: u64,
}

impl LayoutFingerprint {
    fn of(checked: &Checked, layout: &Layout, n_hoisted: usize, n_scratch: usize) -> Self {
        let ir = checked.ir();
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (
            ir.params.len(),
            ir.states.len(),
            ir.delays.len(),
            layout.n_ports,
        )
            .hash(&mut h);
        for (_, slot) in layout.state_slot.iter() {
            slot.hash(&mut h);
        }
        for (d, head) in layout.delay_head.iter() {
            (head, ir.delays.get(d).map(|dl| dl.len)).hash(&mut h);
        }
        format!("{:?}", layout.probes).hash(&mut h);
        LayoutFingerprint {
            params: ir.params.len() + n_hoisted,
            state: layout.n_state + n_scratch,
            inputs: layout.inputs.len(),
            outputs: layout.outputs.len(),
            slots: h.finish(),
        }
    }
}

/// Refuses a layout that is not one of `checked` (every build, not only debug): code is only
/// generated, and an instance only made, for a layout whose every slot, port and probe lies
/// inside the buffers it describes. This is what makes the buffer sizes of the fingerprint
/// sufficient for memory safety.
fn check_layout(checked: &Checked, layout: &Layout) -> Result<(), String> {
    use crate::layout::{MAX_SLOTS, state_slot_count};
    use cranelift_entity::EntityRef;
    let ir = checked.ir();
    let slots = state_slot_count(ir);
    if slots > MAX_SLOTS as u64 || layout.n_state > MAX_SLOTS || ir.params.len() > MAX_SLOTS {
        return Err(format!(
            "the circuit needs {slots} state slots and {} parameters, more than the limit of {MAX_SLOTS} per buffer",
            ir.params.len()
        ));
    }
    if let Err(e) = crate::ir::verify::verify_layout(ir, layout) {
        return Err(format!("layout does not fit the circuit: {}", e[0]));
    }
    let n_probes = layout.probes.len();
    let ok_counts = layout.n_ports == ir.outputs.len()
        && layout.outputs.len() == layout.n_ports + n_probes
        && layout.inputs.len() == ir.inputs.len()
        && layout.params.len() == ir.params.len();
    let ok_probes = layout.probes.iter().all(|p| match *p {
        crate::layout::Probe::State(s) => s.index() < ir.states.len(),
        crate::layout::Probe::Value(v) => v.index() < ir.values.len(),
        crate::layout::Probe::Input(i) => i.index() < ir.inputs.len(),
        crate::layout::Probe::Param(p) => p.index() < ir.params.len(),
    });
    if ok_counts && ok_probes {
        Ok(())
    } else {
        Err("layout does not fit the circuit: port, parameter or probe counts differ".into())
    }
}

/// Most compiled circuits the process-wide cache keeps (least recently used evicted first).
/// Evicted code lives on in the instances that still hold it.
pub const CACHE_CAPACITY: usize = 32;

/// A cached compilation: the exact inputs of [`compile`] and its result.
struct CacheEntry {
    checked: Arc<Checked>,
    /// Shared with the instances that run the code (no copy of every slot's name).
    layout: Arc<Layout>,
    opts: JitOptions,
    code: Arc<JitCode>,
    last_used: u64,
}

#[derive(Default)]
struct Cache {
    entries: Vec<CacheEntry>,
    clock: u64,
}

fn cache() -> &'static Mutex<Cache> {
    static CACHE: OnceLock<Mutex<Cache>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(Cache::default()))
}

/// Number of compilations the cache holds now (for tests of its bound).
pub fn cache_len() -> usize {
    cache()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .entries
        .len()
}

/// [`compile`], reusing code compiled earlier in this process for an identical checked circuit,
/// layout and options. Identity is exact equality of the checked IR (constants compared by
/// their bits) and of the layout, never a hash or a name. Returns the code and whether it came
/// from the cache.
pub fn compile_cached(
    checked: &Arc<Checked>,
    layout: &Arc<Layout>,
    opts: &JitOptions,
) -> Result<(Arc<JitCode>, bool), CodegenError> {
    {
        let mut c = cache().lock().unwrap_or_else(|e| e.into_inner());
        c.clock += 1;
        let now = c.clock;
        if let Some(e) = c.entries.iter_mut().find(|e| {
            e.opts == *opts
                && (Arc::ptr_eq(&e.checked, checked) || *e.checked == **checked)
                && (Arc::ptr_eq(&e.layout, layout) || *e.layout == **layout)
        }) {
            e.last_used = now;
            return Ok((Arc::clone(&e.code), true));
        }
    }
    let code = Arc::new(compile(checked, layout, opts)?);
    let mut c = cache().lock().unwrap_or_else(|e| e.into_inner());
    if c.entries.len() >= CACHE_CAPACITY
        && let Some(oldest) = (0..c.entries.len()).min_by_key(|&i| c.entries[i].last_used)
    {
        c.entries.swap_remove(oldest);
    }
    c.clock += 1;
    let now = c.clock;
    c.entries.push(CacheEntry {
        checked: Arc::clone(checked),
        layout: Arc::clone(layout),
        opts: *opts,
        code: Arc::clone(&code),
        last_used: now,
    });
    Ok((code, false))
}

/// The code was compiled for another circuit or layout than the one an instance was asked to
/// run it on.
#[derive(Debug)]
pub struct LayoutMismatch {
    pub compiled_for: LayoutFingerprint,
    pub given: LayoutFingerprint,
    /// The buffers fit but the circuit is another one (other equations): `(compiled for,
    /// given)` circuit names.
    pub other_circuit: Option<Box<(String, String)>>,
}

impl std::fmt::Display for LayoutMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.other_circuit.as_deref() {
            Some((was, is)) => write!(
                f,
                "JIT code compiled for circuit `{was}` cannot run circuit `{is}`: same buffers, another circuit"
            ),
            None => write!(
                f,
                "JIT code compiled for layout {:?} cannot run on layout {:?}",
                self.compiled_for, self.given
            ),
        }
    }
}

impl From<LayoutMismatch> for CodegenError {
    fn from(e: LayoutMismatch) -> CodegenError {
        CodegenError(e.to_string())
    }
}
