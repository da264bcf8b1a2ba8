//! The two entry points only an ahead-of-time artefact has, because there no host computes
//! them: parameter defaults (the start of the AOT `prepare`) and the initial state (`init`).
//!
//! Both evaluate the same static expressions as `params::compute` and `params::eval_static`,
//! in the same order and with the same operations, so an artefact starts from exactly the
//! state a JIT or interpreter instance starts from.
//!
//! Parameter buffer of an artefact: `n_params` values, `n_hoisted` hoisted values, then one
//! byte per parameter, nonzero where the caller pinned the value (the C header's
//! `NAME_params` struct).

use crate::layout::byte_offset;
use cranelift_codegen::ir::{self, AbiParam, InstBuilder, types};
use cranelift_entity::EntityRef;

use crate::ir::ParamId;

use super::emit::{Buf, Emitter};
use super::loops::emit_counted_loop;

/// `extern "C" fn(state: *mut f64, params: *const f64)` for `init`.
pub(super) fn init_signature(
    ptr: ir::Type,
    call_conv: cranelift_codegen::isa::CallConv,
) -> ir::Signature {
    let mut sig = ir::Signature::new(call_conv);
    sig.params.push(AbiParam::new(ptr));
    sig.params.push(AbiParam::new(ptr));
    sig
}

/// Every parameter not pinned gets its default, in dependency order (`params::compute`):
/// `params[p] = pinned[p] ? params[p] : default_p(params)`. `pinned_offset` is the byte
/// offset of the pinned flags from the start of the buffer.
pub(super) fn emit_defaults(em: &mut Emitter<'_, '_>, order: &[ParamId], pinned_offset: i32) {
    let ir = em.ir;
    let params = em.params;
    for &p in order {
        let idx = p.index() as u32;
        let default = em.value(ir.params[p].default);
        let given = em.load(params, idx, false);
        let flags = em.mem;
        let pinned =
            em.b.ins()
                .uload8(types::I32, flags, params, pinned_offset + idx as i32);
        let v = em.b.ins().select(pinned, given, default);
        em.store(params, idx, v);
        // Later defaults and the hoisted values read the parameter's final value.
        em.loads.insert((Buf::Params, idx), v);
    }
    em.clear();
}

/// Body of `init`: every state slot (loop scratch included) zeroed, then each state set to its
/// initial value and each delay line filled with its initial value, its head at 0
/// (`JitCircuit::reset`).
pub(super) fn emit_init(em: &mut Emitter<'_, '_>, n_state_total: i64) {
    let ir = em.ir;
    let layout = em.layout;
    let state = em.state;
    emit_counted_loop(em, n_state_total, |em, k| {
        let off = em.b.ins().imul_imm_u(k, 8);
        let addr = em.b.ins().iadd(state, off);
        let zero = em.f(0.0);
        let flags = em.mem;
        em.b.ins().store(flags, zero, addr, 0);
    });
    em.clear();
    for (s, st) in ir.states.iter() {
        let v = em.value(st.init);
        em.store(state, layout.state_slot[s], v);
    }
    for (d, dl) in ir.delays.iter() {
        let v = em.value(dl.init);
        let head = layout.delay_head[d];
        let zero = em.f(0.0);
        em.store(state, head, zero);
        emit_counted_loop(em, i64::from(dl.len), |em, k| {
            let off = em.b.ins().imul_imm_u(k, 8);
            let addr = em.b.ins().iadd(state, off);
            let flags = em.mem;
            em.b.ins().store(flags, v, addr, byte_offset(head + 1));
        });
    }
}
