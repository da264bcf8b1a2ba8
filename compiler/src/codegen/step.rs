//! Checked IR to Cranelift IR. Two functions per circuit, both `extern "C"` over flat buffers:
//!
//! * `prepare(params)` computes every *hoisted* expression — a static subexpression such as
//!   `cos(phi)`, or an integration factor such as `dt / tau` — once per parameter change and
//!   stores it after the parameters, in `params[n_params..]`.
//! * `step(state, inputs, outputs, params)` advances one step.
//!
//! The step is emitted in exactly the interpreter's order (phase by phase, the same depth-first
//! evaluation order, the same Euler and RK4 formulas), with the same IEEE operations and calls to
//! the same `spinal_runtime::math` functions, so traces are bit-identical. Hoisting does not
//! change results: a hoisted value is computed by the same instructions, just earlier.

use crate::layout::byte_offset;
use std::collections::HashMap;

use cranelift_codegen::ir::{self, AbiParam, InstBuilder, MemFlagsData, Value, types};
use cranelift_entity::EntityRef;

use crate::ir::{DelayId, ExprId, Integrator, StateId, UpdateKind};
use crate::layout::{Layout, Probe, TICK_SLOT};

use super::emit::{Buf, Emitter, Lane};
use super::loops::{OdeRef, emit_counted_loop, emit_group_commit, emit_group_loop};
use super::reroll::LoopGroup;

/// The signature `extern "C" fn(*mut f64, *const f64, *mut f64, *const f64)`.
pub(super) fn step_signature(
    ptr: ir::Type,
    call_conv: cranelift_codegen::isa::CallConv,
) -> ir::Signature {
    let mut sig = ir::Signature::new(call_conv);
    for _ in 0..4 {
        sig.params.push(AbiParam::new(ptr));
    }
    sig
}

/// `extern "C" fn(*mut f64)` for `prepare(params)`.
pub(super) fn prepare_signature(
    ptr: ir::Type,
    call_conv: cranelift_codegen::isa::CallConv,
) -> ir::Signature {
    let mut sig = ir::Signature::new(call_conv);
    sig.params.push(AbiParam::new(ptr));
    sig
}

pub(super) fn mem_flags() -> (MemFlagsData, MemFlagsData) {
    (
        MemFlagsData::trusted(),
        MemFlagsData::trusted().with_readonly(),
    )
}

/// Body of `prepare`: computes hoisted values into `params[n_params..]`.
pub(super) fn emit_prepare(em: &mut Emitter<'_, '_>, groups: &[LoopGroup]) {
    let ir = em.ir;
    let n = ir.params.len() as u32;
    let params = em.params;
    let dt = em.load(params, 0, true);
    for (&coef, &slot) in &em.hoisted.euler {
        let v = match coef {
            Some(c) => {
                let c = em.value(c);
                em.b.ins().fdiv(dt, c)
            }
            None => dt,
        };
        em.store(params, n + slot, v);
    }
    if let (Some(h), Some(s)) = (em.hoisted.rk_half, em.hoisted.rk_sixth) {
        let two = em.f(2.0);
        let six = em.f(6.0);
        let half = em.b.ins().fdiv(dt, two);
        let sixth = em.b.ins().fdiv(dt, six);
        em.store(params, n + h, half);
        em.store(params, n + s, sixth);
    }
    for (gi, g) in groups.iter().enumerate() {
        let coefs = em.hoisted.group_factors[gi].coefs.clone();
        let copies = super::loops::param_copies(em, gi, g);
        if coefs.is_empty() && copies.is_empty() {
            continue;
        }
        let base = n + em.hoisted.group_factors[gi].base;
        let an = g.array.n;
        emit_counted_loop(em, an as i64, |em, k| {
            // Reads the parameters themselves (no copies in the lane), instance-major.
            em.lane = Some(Lane::new(k, &g.array, false, Vec::new()));
            em.cache.clear();
            let off = em.b.ins().imul_imm_u(k, 8);
            let dst = em.b.ins().iadd(params, off);
            let flags = em.mem;
            for &(j, slot) in &copies {
                let v = em.lane_load(Buf::Params, 0, j);
                em.b.ins().store(flags, v, dst, byte_offset(slot));
            }
            for (f, &c) in coefs.iter().enumerate() {
                let c = em.value(c);
                let v = em.b.ins().fdiv(dt, c);
                em.b.ins()
                    .store(flags, v, dst, byte_offset(base + f as u32 * an));
            }
            em.lane = None;
            em.cache.clear();
        });
    }
    for k in 0..em.hoisted.exprs.len() {
        let e = em.hoisted.exprs[k];
        let slot = em.hoisted.slot_of[&e];
        let v = em.value(e);
        em.store(params, n + slot, v);
    }
}

/// Body of `step`. `groups` are node arrays compiled as loops; their new values go through a
/// scratch region that starts at state slot `scratch_base`.
pub(super) fn emit_step(em: &mut Emitter<'_, '_>, groups: &[LoopGroup], scratch_base: u32) {
    let ir = em.ir;
    let params = em.params;
    let dt = em.load(params, 0, true);
    let tick = em.load_cached(Buf::State, TICK_SLOT as u32);
    let t0 = em.b.ins().fmul(tick, dt);
    let state_rate: Vec<Option<usize>> = ir.states.keys().map(|s| ir.rate_of_state(s)).collect();
    let root_delays: Vec<DelayId> = ir
        .delays
        .keys()
        .filter(|&d| ir.rate_of_delay(d).is_none() && !ir.delays[d].in_outputs)
        .collect();
    let root_sources: Vec<ExprId> = root_delays.iter().map(|&d| ir.delays[d].source).collect();
    let mut samples: Vec<Value> = Vec::new();
    for p in 0..ir.n_phases {
        em.clear();
        em.overrides.clear();
        em.time = t0;
        // The held inputs of the sub-stepped blocks: the values at the start of the step.
        let held: Vec<Value> = if p == 0 {
            ir.rates
                .iter()
                .flat_map(|r| r.held.iter())
                .map(|&v| match ir.values[v].expr {
                    Some(e) => em.value(e),
                    None => em.f(0.0),
                })
                .collect()
        } else {
            Vec::new()
        };
        let phase_groups: Vec<&LoopGroup> = groups.iter().filter(|g| g.phase == p).collect();
        for (gi, g) in groups.iter().enumerate().filter(|(_, g)| g.phase == p) {
            emit_group_loop(em, gi, g, scratch_base, dt);
        }
        let mine = |s: StateId| {
            state_rate[s.index()].is_none()
                && !phase_groups.iter().any(|g| g.owns_state(s.index() as u32))
        };
        let upd = collect_updates(em, p, mine, ir.integrator);
        let sources: &[ExprId] = if p == 0 { &root_sources } else { &[] };
        let sampled = emit_updates(em, upd, ir.integrator, dt, t0, None, sources);
        if p == 0 {
            samples = sampled;
        }
        for g in &phase_groups {
            emit_group_commit(em, g, scratch_base);
        }
        if p == 0 && !ir.rates.is_empty() {
            let mut at = 0;
            for (ri, r) in ir.rates.iter().enumerate() {
                em.held = r
                    .held
                    .iter()
                    .copied()
                    .zip(held[at..].iter().copied())
                    .collect();
                em.held_ids = r.held.clone();
                at += r.held.len();
                emit_rate(em, ri, &state_rate, tick);
                em.held.clear();
                em.held_ids.clear();
            }
            // Every block's states changed behind the load cache.
            em.loads.clear();
            em.clear();
        }
    }
    emit_shift(em, &root_delays, samples);
    let one = em.f(1.0);
    let tick1 = em.b.ins().fadd(tick, one);
    em.store_state(TICK_SLOT as u32, tick1);
    // Outputs and probes, from the new state.
    em.clear();
    em.overrides.clear();
    em.time = em.b.ins().fmul(tick1, dt);
    emit_outputs(em);
    // The outputs' event twins: sampled in the output context, shifted after it.
    let twins: Vec<DelayId> = ir
        .delays
        .keys()
        .filter(|&d| ir.delays[d].in_outputs)
        .collect();
    let samples: Vec<Value> = twins
        .iter()
        .map(|&d| em.value(ir.delays[d].source))
        .collect();
    emit_shift(em, &twins, samples);
}

/// Body of the AOT `outputs(state, inputs, outputs, params)`: the outputs and probes of the
/// current state, exactly as the end of `step` computes them (an artefact's outputs before
/// its first step).
pub(super) fn emit_outputs_only(em: &mut Emitter<'_, '_>) {
    let params = em.params;
    let dt = em.load(params, 0, true);
    let tick = em.load_cached(Buf::State, TICK_SLOT as u32);
    em.time = em.b.ins().fmul(tick, dt);
    emit_outputs(em);
}

/// Stores every output port, then every probe, from the current evaluation context.
fn emit_outputs(em: &mut Emitter<'_, '_>) {
    let ir = em.ir;
    let layout = em.layout;
    let params = em.params;
    let outputs_ptr = em.outputs;
    for (k, o) in ir.outputs.values().enumerate() {
        let e = ir.values[o.value].expr;
        if let Some(e) = e {
            let v = em.value(e);
            em.names.push((v, format!("output {}", o.name)));
            em.store(outputs_ptr, k as u32, v);
        }
    }
    for (k, p) in layout.probes.iter().enumerate() {
        let v = match *p {
            Probe::State(s) => em.load_cached(Buf::State, layout.state_slot[s]),
            Probe::Value(v) => match ir.values[v].expr {
                Some(e) => em.value(e),
                None => em.f(0.0),
            },
            Probe::Input(i) => {
                let inputs = em.inputs;
                em.load(inputs, i.index() as u32, true)
            }
            Probe::Param(p) => em.load(params, p.index() as u32, true),
        };
        em.store(outputs_ptr, (layout.n_ports + k) as u32, v);
    }
}

/// The updates of one phase, for the states `mine` selects.
struct PhaseUpdates {
    discrete: Vec<(u32, ExprId)>,
    odes: Vec<OdeRef>,
    ode_roots: Vec<ExprId>,
    other_roots: Vec<ExprId>,
}

fn collect_updates(
    em: &Emitter<'_, '_>,
    p: u32,
    mine: impl Fn(StateId) -> bool,
    integrator: Integrator,
) -> PhaseUpdates {
    let ir = em.ir;
    let mut u = PhaseUpdates {
        discrete: Vec::new(),
        odes: Vec::new(),
        ode_roots: Vec::new(),
        other_roots: Vec::new(),
    };
    for (s, st) in ir.states.iter() {
        let Some(up) = &st.update else { continue };
        if up.phase != p || !mine(s) {
            continue;
        }
        let slot = em.layout.state_slot[s];
        match up.kind {
            UpdateKind::Next => {
                u.other_roots.push(up.rhs);
                u.discrete.push((slot, up.rhs));
            }
            UpdateKind::Ode { coef } => {
                u.ode_roots.push(up.rhs);
                if let Some(c) = coef
                    && integrator == Integrator::Rk4
                {
                    u.other_roots.push(c);
                }
                if let Some(r) = up.reset {
                    u.other_roots.extend([r.cond, r.value]);
                }
                u.odes.push(OdeRef {
                    slot,
                    rhs: up.rhs,
                    coef,
                    reset: up.reset,
                });
            }
        }
    }
    u
}

/// Emits one phase's updates and commit; returns the samples of the delay `sources` (taken
/// before any store). `inline_dt` is `None` for the root (integration factors hoisted into
/// `prepare`) and `Some(dt)` inside a sub-stepped block (the same divisions, done in place).
fn emit_updates(
    em: &mut Emitter<'_, '_>,
    u: PhaseUpdates,
    integrator: Integrator,
    dt: Value,
    t0: Value,
    inline_dt: Option<Value>,
    sources: &[ExprId],
) -> Vec<Value> {
    let layout = em.layout;
    let n_params = em.ir.params.len() as u32;
    let (state, params) = (em.state, em.params);
    let PhaseUpdates {
        discrete,
        odes,
        ode_roots,
        other_roots,
    } = u;
    if integrator == Integrator::Euler || odes.is_empty() {
        // Store each new value as soon as it is computed (short live ranges, fewer spills).
        // Sound because a slot's old value is put in the load cache before the slot is
        // stored, so every later read in this phase still sees the old value; delay sources
        // are sampled before any store.
        let samples = sources.iter().map(|&e| em.value(e)).collect();
        let mut stored = Vec::new();
        for &(slot, rhs) in &discrete {
            let _old = em.load_cached(Buf::State, slot);
            let v = em.value(rhs);
            em.store(state, slot, v);
            stored.push(slot);
        }
        for o in &odes {
            let x = em.load_cached(Buf::State, o.slot);
            let r = em.value(o.rhs);
            let k = match (inline_dt, o.coef) {
                (None, coef) => em.load(params, n_params + em.hoisted.euler[&coef], true),
                (Some(d), Some(c)) => {
                    let c = em.value(c);
                    em.b.ins().fdiv(d, c)
                }
                (Some(d), None) => d,
            };
            let inc = em.fmul(k, r);
            let new = em.fadd(x, inc);
            let new = match o.reset {
                Some(rs) => {
                    let (c, v) = (em.value(rs.cond), em.value(rs.value));
                    let t = em.truth(c);
                    em.pick(t, v, new)
                }
                None => new,
            };
            em.names
                .push((new, format!("{} (euler)", slot_name(layout, o.slot))));
            em.store(state, o.slot, new);
            stored.push(o.slot);
        }
        for slot in stored {
            em.loads.remove(&(Buf::State, slot));
        }
        return samples;
    }
    em.eval_roots(&ode_roots);
    em.eval_roots(&other_roots);
    let samples: Vec<Value> = sources.iter().map(|&e| em.value(e)).collect();
    let mut pending: Vec<(u32, Value)> = discrete
        .iter()
        .map(|&(slot, rhs)| (slot, em.value(rhs)))
        .collect();
    // Only Runge–Kutta phases reach here (Euler phases took the early-store path above).
    let (half, sixth) = match inline_dt {
        None => (
            em.load(params, n_params + em.hoisted.rk_half.unwrap_or(0), true),
            em.load(params, n_params + em.hoisted.rk_sixth.unwrap_or(0), true),
        ),
        Some(d) => {
            let two = em.f(2.0);
            let six = em.f(6.0);
            (em.b.ins().fdiv(d, two), em.b.ins().fdiv(d, six))
        }
    };
    let x0: Vec<Value> = odes.iter().map(|o| em.load(state, o.slot, false)).collect();
    let coefs: Vec<Option<Value>> = odes.iter().map(|o| o.coef.map(|c| em.value(c))).collect();
    // Resets read the phase's starting values: taken before the stages change the cache.
    let resets: Vec<Option<(Value, Value)>> = odes
        .iter()
        .map(|o| o.reset.map(|r| (em.value(r.cond), em.value(r.value))))
        .collect();
    let deriv = |em: &mut Emitter<'_, '_>, i: usize, o: &OdeRef| {
        let r = em.value(o.rhs);
        match coefs[i] {
            Some(c) => em.b.ins().fdiv(r, c),
            None => r,
        }
    };
    let mut ks: Vec<[Value; 4]> = Vec::new();
    let k1: Vec<Value> = odes
        .iter()
        .enumerate()
        .map(|(i, o)| deriv(em, i, o))
        .collect();
    for &k in &k1 {
        ks.push([k, k, k, k]);
    }
    for stage in 1..4 {
        let (h, c) = if stage == 3 { (dt, 1.0) } else { (half, 0.5) };
        let mut ov = HashMap::new();
        for (i, o) in odes.iter().enumerate() {
            let inc = em.fmul(h, ks[i][stage - 1]);
            ov.insert(o.slot, em.b.ins().fadd(x0[i], inc));
        }
        em.clear();
        em.overrides = ov;
        let cst = em.f(c);
        let cdt = em.b.ins().fmul(cst, dt);
        em.time = em.b.ins().fadd(t0, cdt);
        em.eval_roots(&ode_roots);
        for (i, o) in odes.iter().enumerate() {
            ks[i][stage] = deriv(em, i, o);
        }
    }
    em.overrides.clear();
    em.time = t0;
    for (i, o) in odes.iter().enumerate() {
        let [k1, k2, k3, k4] = ks[i];
        let two = em.f(2.0);
        let a = em.b.ins().fmul(two, k2);
        let s1 = em.b.ins().fadd(k1, a);
        let b3 = em.b.ins().fmul(two, k3);
        let s2 = em.b.ins().fadd(s1, b3);
        let s3 = em.b.ins().fadd(s2, k4);
        let inc = em.fmul(sixth, s3);
        let new = em.b.ins().fadd(x0[i], inc);
        let new = match resets[i] {
            Some((c, v)) => {
                let t = em.truth(c);
                em.pick(t, v, new)
            }
            None => new,
        };
        em.names
            .push((new, format!("{} (rk4)", slot_name(layout, o.slot))));
        pending.push((o.slot, new));
    }
    for (slot, v) in pending {
        em.store_state(slot, v);
    }
    samples
}

/// A sub-stepped block (`ir.rates[ri]`): a loop of `substeps` inner steps, each running the
/// block's phases at `t = (tick * substeps + j) * dt` and shifting its delay lines. The held
/// inputs are in `em.held`.
fn emit_rate(em: &mut Emitter<'_, '_>, ri: usize, state_rate: &[Option<usize>], tick: Value) {
    let ir = em.ir;
    let r = &ir.rates[ri];
    let params = em.params;
    let dt = em.load(params, r.dt.index() as u32, true);
    let kf = em.f(r.substeps as f64);
    let tk = em.b.ins().fmul(tick, kf);
    let own: Vec<DelayId> = ir.delays.keys().filter(|&d| r.owns_delay(d)).collect();
    let sources: Vec<ExprId> = own.iter().map(|&d| ir.delays[d].source).collect();
    em.loads.clear();
    em.clear();
    emit_counted_loop(em, r.substeps as i64, |em, j| {
        let jf = em.b.ins().fcvt_from_uint(types::F64, j);
        let s = em.b.ins().fadd(tk, jf);
        let t = em.b.ins().fmul(s, dt);
        let mut samples = Vec::new();
        for q in 0..r.n_phases {
            em.clear();
            em.loads.clear();
            em.overrides.clear();
            em.time = t;
            let upd = collect_updates(em, q, |s| state_rate[s.index()] == Some(ri), r.integrator);
            let src: &[ExprId] = if q == 0 { &sources } else { &[] };
            let sampled = emit_updates(em, upd, r.integrator, dt, t, Some(dt), src);
            if q == 0 {
                samples = sampled;
            }
        }
        emit_shift(em, &own, samples);
        em.clear();
        em.loads.clear();
    });
}

/// Shifts the delay lines `delays` with their `samples`.
fn emit_shift(em: &mut Emitter<'_, '_>, delays: &[DelayId], samples: Vec<Value>) {
    let layout = em.layout;
    let state = em.state;
    for (&d, sample) in delays.iter().zip(samples) {
        let dl = &em.ir.delays[d];
        let head_slot = layout.delay_head[d];
        let len = dl.len as i64;
        let head_f = em.load(state, head_slot, false);
        let head_any = em.b.ins().fcvt_to_uint_sat(types::I64, head_f);
        // The head is always below `len`; reduce it anyway so that no state content can
        // make this store leave the delay line's buffer.
        let len_v = em.b.ins().iconst(types::I64, len);
        let head = em.b.ins().urem(head_any, len_v);
        let off = em.b.ins().imul_imm_u(head, 8);
        let base = em.b.ins().iadd(state, off);
        let flags = em.mem;
        em.b.ins()
            .store(flags, sample, base, byte_offset(head_slot + 1));
        em.log_unknown_store();
        let next = em.b.ins().iadd_imm_u(head, 1);
        let leni = em.b.ins().iconst(types::I64, len);
        let wrapped = em.b.ins().urem(next, leni);
        let nf = em.b.ins().fcvt_from_uint(types::F64, wrapped);
        em.store(state, head_slot, nf);
    }
}

fn slot_name(layout: &Layout, slot: u32) -> String {
    layout.slot_names.name(slot as usize)
}
