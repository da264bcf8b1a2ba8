//! Loops over node arrays (planned by `reroll`): the counted loop, the loop body computing new
//! values into scratch or in place, and the commit after the phase.

use crate::layout::byte_offset;
use cranelift_codegen::ir::{InstBuilder, Value, types};

use crate::ir::{ExprId, UpdateKind};

use super::emit::{Buf, Emitter, Lane, SmallPairs, vector_flags};
use super::reroll::LoopGroup;

/// Emits `for k in 0..n { body(k) }`; the body runs in its own block.
pub(super) fn emit_counted_loop(
    em: &mut Emitter<'_, '_>,
    n: i64,
    body_fn: impl FnMut(&mut Emitter<'_, '_>, Value),
) {
    emit_range_loop(em, 0, n, 1, body_fn);
}

/// Emits `k = start; while k + step <= end { body(k); k += step }` as a loop tested at its
/// bottom (the range is known here, so the first test is made at compile time): one branch
/// per iteration. Nothing is emitted for an empty range.
pub(super) fn emit_range_loop(
    em: &mut Emitter<'_, '_>,
    start: i64,
    end: i64,
    step: i64,
    mut body_fn: impl FnMut(&mut Emitter<'_, '_>, Value),
) {
    use cranelift_codegen::ir::condcodes::IntCC;
    if start + step > end {
        return;
    }
    let body = em.b.create_block();
    let k = em.b.append_block_param(body, types::I64);
    let exit = em.b.create_block();
    let first = em.b.ins().iconst(types::I64, start);
    em.b.ins().jump(body, &[first.into()]);
    em.b.switch_to_block(body);
    let saved = em.loads.clone();
    body_fn(em, k);
    em.loads = saved;
    let k1 = em.b.ins().iadd_imm_u(k, step);
    let more =
        em.b.ins()
            .icmp_imm_s(IntCC::SignedLessThanOrEqual, k1, end - step);
    em.b.ins().brif(more, body, &[k1.into()], exit, &[]);
    em.b.seal_block(body);
    em.b.switch_to_block(exit);
    em.b.seal_block(exit);
}

pub(super) struct OdeRef {
    pub(super) slot: u32,
    pub(super) rhs: ExprId,
    pub(super) coef: Option<ExprId>,
    /// An `on` reset: the state is set to `value` instead of integrated when `cond` holds.
    pub(super) reset: Option<crate::ir::Reset>,
}

/// Absolute parameter-buffer slots of a group's strided parameter copies, as `(j, slot)`.
pub(super) fn param_copies(em: &Emitter<'_, '_>, gi: usize, g: &LoopGroup) -> Vec<(u32, u32)> {
    let base = em.ir.params.len() as u32 + em.hoisted.group_factors[gi].params_base;
    g.param_locals
        .iter()
        .enumerate()
        .map(|(i, &j)| (j, base + i as u32 * g.array.n))
        .collect()
}

/// Emits the loops computing a node array's new values (into its scratch region, or in
/// place): the instances whose neighbour reads wrap around `n` one at a time, the interior two
/// at a time as `f64x2` (the same operations lane by lane, so bit-identical), and an odd one
/// left at the end one at a time.
pub(super) fn emit_group_loop(
    em: &mut Emitter<'_, '_>,
    gi: usize,
    g: &LoopGroup,
    scratch_base: u32,
    dt: Value,
) {
    let saved_hoist = em.use_hoisted;
    em.use_hoisted = false;
    let copies = param_copies(em, gi, g);
    if g.small {
        emit_small_group(em, gi, g, &copies, scratch_base, dt);
        em.use_hoisted = saved_hoist;
        return;
    }
    let n = g.array.n as i64;
    let (lo, hi) = g.interior();
    let (lo, hi) = (lo as i64, hi as i64);
    let pairs_end = if hi - lo >= 2 {
        lo + (hi - lo) / 2 * 2
    } else {
        lo
    };
    // One iteration: instance `k` (and `k + 1` when `vector`). Each new value is stored as
    // soon as it is computed (short live ranges, fewer spills). Sound because a state stored
    // in place is read by its own instance only, and its old value is loaded (and cached for
    // the rest of the iteration) before it is computed.
    let body = |em: &mut Emitter<'_, '_>, k: Value, vector: bool| {
        group_news(em, gi, g, k, vector, &copies, dt, None, Some(scratch_base));
    };
    if pairs_end > lo {
        // Two independent vectors per iteration, then the last pair alone.
        let quads_end = lo + (pairs_end - lo) / 4 * 4;
        emit_range_loop(em, 0, lo, 1, |em, k| body(em, k, false));
        emit_range_loop(em, lo, quads_end, 4, |em, k| {
            body(em, k, true);
            let k2 = em.b.ins().iadd_imm_s(k, 2);
            body(em, k2, true);
        });
        emit_range_loop(em, quads_end, pairs_end, 2, |em, k| body(em, k, true));
        emit_range_loop(em, pairs_end, n, 1, |em, k| body(em, k, false));
    } else {
        emit_range_loop(em, 0, n, 1, |em, k| body(em, k, false));
    }
    em.use_hoisted = saved_hoist;
}

/// The new values of instance `k` (and `k + 1` when `vector`), in `g.updates` order. With
/// `small`, the reads go through a short array's pair vectors, which are handed back. With
/// `store_at` (a loop body), each value is stored as soon as it is computed instead, and
/// none is returned.
#[allow(clippy::too_many_arguments)]
fn group_news(
    em: &mut Emitter<'_, '_>,
    gi: usize,
    g: &LoopGroup,
    k: Value,
    vector: bool,
    copies: &[(u32, u32)],
    dt: Value,
    small: Option<SmallPairs>,
    store_at: Option<u32>,
) -> (Vec<Value>, Option<SmallPairs>) {
    em.cache.clear();
    let mut lane = Lane::new(k, &g.array, vector, copies.to_vec());
    lane.small = small;
    em.lane = Some(lane);
    let n = g.array.n;
    // Instance `k`'s entry of the hoisted factors' strided region.
    let off = em.b.ins().imul_imm_u(k, 8);
    let fptr = em.b.ins().iadd(em.params, off);
    // Per-instance factors `dt / coef`, computed by `prepare` (same instructions, done once).
    let gf = &em.hoisted.group_factors[gi];
    let factor_base = em.ir.params.len() as u32 + gf.base;
    let factor_of: Vec<Option<u32>> = gf.of_update.clone();
    let ty = if vector { types::F64X2 } else { types::F64 };
    let ro = if vector {
        vector_flags(true, em.mem_ro.can_move())
    } else {
        em.mem_ro
    };
    let mut news = Vec::with_capacity(g.updates.len());
    for (ui, u) in g.updates.iter().enumerate() {
        if u.direct && store_at.is_some() {
            // The old value, before the store below.
            em.lane_load(Buf::State, 0, u.local);
        }
        let r = em.value(u.rhs);
        let new = match u.kind {
            UpdateKind::Next => r,
            UpdateKind::Ode { .. } => {
                let x = em.lane_load(Buf::State, 0, u.local);
                let factor = match factor_of[ui] {
                    Some(f) => match em.uniform_spec(factor_base + f * n, 1, n) {
                        Some(x) => em.fw(x),
                        None => {
                            em.b.ins()
                                .load(ty, ro, fptr, byte_offset(factor_base + f * n))
                        }
                    },
                    None => em.widen(dt),
                };
                let inc = em.fmul(factor, r);
                em.fadd(x, inc)
            }
        };
        match store_at {
            Some(scratch_base) => store_group_new(em, g, (k, None), vector, ui, new, scratch_base),
            None => news.push(new),
        }
    }
    let small = em.lane.take().and_then(|l| l.small);
    em.cache.clear();
    (news, small)
}

/// Stores the new values of instance `k` (and `k + 1` when `vector`): in place, or into the
/// group's scratch region.
fn store_group_news(
    em: &mut Emitter<'_, '_>,
    g: &LoopGroup,
    (k, known_k): (Value, Option<u32>),
    vector: bool,
    news: &[Value],
    scratch_base: u32,
) {
    for (ui, &new) in news.iter().enumerate() {
        store_group_new(em, g, (k, known_k), vector, ui, new, scratch_base);
    }
}

/// Stores the new value of update `ui` of instance `k` (and `k + 1` when `vector`);
/// `known_k` is `k` when it is a constant.
fn store_group_new(
    em: &mut Emitter<'_, '_>,
    g: &LoopGroup,
    (k, known_k): (Value, Option<u32>),
    vector: bool,
    ui: usize,
    new: Value,
    scratch_base: u32,
) {
    let n = g.array.n;
    let u = &g.updates[ui];
    let slot = if u.direct {
        1 + g.array.state_first + u.local * n
    } else {
        let s_idx = g.updates[..ui].iter().filter(|u| !u.direct).count() as u32;
        scratch_base + g.scratch + s_idx * n
    };
    let off = em.b.ins().imul_imm_u(k, 8);
    let own = em.b.ins().iadd(em.state, off);
    let flags = if vector {
        vector_flags(false, false)
    } else {
        em.mem
    };
    em.b.ins().store(flags, new, own, byte_offset(slot));
    // A short array's instance is a constant, so the stored slot is known.
    match known_k {
        Some(k) => {
            let state = em.state;
            em.log_store(state, slot + k, new);
        }
        None => em.log_unknown_store(),
    }
}

/// A short array with an even count (`LoopGroup::small`), straight-line: every pair's new
/// values are computed (reading each state's pair vectors once, and neighbours as shuffles of
/// them) before the first store, so the states stay in registers across the pairs.
fn emit_small_group(
    em: &mut Emitter<'_, '_>,
    gi: usize,
    g: &LoopGroup,
    copies: &[(u32, u32)],
    scratch_base: u32,
    dt: Value,
) {
    let mut small = Some(SmallPairs::default());
    let mut all = Vec::new();
    for k in (0..g.array.n).step_by(2) {
        if let Some(p) = small.as_mut() {
            p.k = k;
        }
        let kv = em.b.ins().iconst(types::I64, k as i64);
        let (news, back) = group_news(em, gi, g, kv, true, copies, dt, small, None);
        small = back;
        all.push((k, kv, news));
    }
    for (k, kv, news) in all {
        store_group_news(em, g, (kv, Some(k)), true, &news, scratch_base);
    }
}

/// Copies a node array's new values from its scratch region into the state (both strided, so
/// each update is one contiguous run of `n` values: copied two at a time).
pub(super) fn emit_group_commit(em: &mut Emitter<'_, '_>, g: &LoopGroup, scratch_base: u32) {
    // Every state of the array may have changed.
    em.loads
        .retain(|(buf, slot), _| !(*buf == Buf::State && g.owns_state(slot.saturating_sub(1))));
    let n = g.array.n;
    let through_scratch: Vec<u32> = g
        .updates
        .iter()
        .filter(|u| !u.direct)
        .map(|u| u.local)
        .collect();
    if through_scratch.is_empty() {
        return;
    }
    let pairs_end = (n / 2 * 2) as i64;
    let copy = |em: &mut Emitter<'_, '_>, k: Value, ty: types::Type| {
        let off = em.b.ins().imul_imm_u(k, 8);
        let at = em.b.ins().iadd(em.state, off);
        let flags = if ty == types::F64 {
            em.mem
        } else {
            vector_flags(false, false)
        };
        for (i, &local) in through_scratch.iter().enumerate() {
            let src = scratch_base + g.scratch + i as u32 * n;
            let dst = 1 + g.array.state_first + local * n;
            let v = em.b.ins().load(ty, flags, at, byte_offset(src));
            em.b.ins().store(flags, v, at, byte_offset(dst));
            em.log_unknown_store();
        }
    };
    emit_range_loop(em, 0, pairs_end, 2, |em, k| copy(em, k, types::F64X2));
    emit_range_loop(em, pairs_end, n as i64, 1, |em, k| copy(em, k, types::F64));
}
