//! The `run` entry point: many steps per call. It runs the step once per step over a row of
//! the caller's input matrix and a row of its trace (emitted inline, or a call of the module's
//! `step` when that has node-array loops), and checks every step's states and outputs for a
//! non-finite value as it goes.
//!
//! The check sees every step, not a sample: each checked slot is added to one of a few
//! accumulators, one addition per two slots. A non-finite addend makes its accumulator
//! non-finite for good (an infinity plus anything finite stays infinite, plus the opposite
//! infinity or a NaN it is NaN, and a NaN stays NaN), so a block whose accumulators are all
//! finite had no non-finite state or output at any step, even one that a later step of the
//! block made finite again. The converse can fail only by overflow (finite values near the top
//! of the range summing to an infinity): then the host re-runs a block that had nothing wrong,
//! which costs time, never a result. On a non-finite block the host re-runs it one step at a
//! time from its snapshot to name the step and the slot (`JitCircuit::run`).

use cranelift_codegen::ir::{self, AbiParam, InstBuilder, MemFlagsData, Value, types};
use cranelift_frontend::FunctionBuilder;

/// `extern "C" fn(state, inputs, in_stride, trace, params, steps) -> u32` (the stride in
/// doubles): 1 when a step
/// may have held a non-finite state or output (see the module's doc), else 0.
pub(super) fn run_signature(
    ptr: ir::Type,
    call_conv: cranelift_codegen::isa::CallConv,
) -> ir::Signature {
    let mut sig = ir::Signature::new(call_conv);
    for _ in 0..6 {
        sig.params.push(AbiParam::new(ptr));
    }
    sig.returns.push(AbiParam::new(types::I32));
    sig
}

/// `run` emits the step inline (and checks its stored values without loads) only up to this
/// many state slots, and only without node-array loops; a larger step is called.
pub(super) const MAX_INLINE_STATES: usize = 64;

/// Independent accumulators, so that the additions of one step do not wait on each other.
const ACCS: usize = 8;
/// Up to this many slot pairs the check is written out, one load per slot; more go through a
/// loop of `f64x2` loads.
const UNROLLED_PAIRS: u32 = 16;

/// What a stored slot holds: a scalar, or one lane of a stored pair.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Stored {
    Scalar(Value),
    Lane(Value, u8),
}

/// The values the step, emitted inline in `run`, stored at fixed slots of its state and
/// trace buffers (`Emitter::store`, a short array's pairs), with the block that stored them.
/// The check adds a slot's last stored value instead of loading it again: no load, and for a
/// pair one vector addition for two slots. A store through a computed address (a loop body, a
/// commit, the cell at a delay line's head) forgets everything, since it may have overwritten
/// any slot.
#[derive(Default)]
pub(super) struct StoreLog {
    slots: std::collections::HashMap<(Value, u32), (ir::Block, Stored)>,
}

impl StoreLog {
    pub(super) fn record(
        &mut self,
        block: Option<ir::Block>,
        base: Value,
        slot: u32,
        v: Value,
        pair: bool,
    ) {
        let Some(block) = block else {
            return;
        };
        if pair {
            self.slots.insert((base, slot), (block, Stored::Lane(v, 0)));
            self.slots
                .insert((base, slot + 1), (block, Stored::Lane(v, 1)));
        } else {
            self.slots.insert((base, slot), (block, Stored::Scalar(v)));
        }
    }

    pub(super) fn forget(&mut self) {
        self.slots.clear();
    }

    /// What `slot` of `base` holds at the end of `block`, if a value stored in it says.
    fn get(&self, block: ir::Block, base: Value, slot: u32) -> Option<Stored> {
        match self.slots.get(&(base, slot)) {
            Some(&(b, v)) if b == block => Some(v),
            _ => None,
        }
    }
}

/// The body of `run`. `params` are the function's six parameters; `step` emits one step
/// over `[state, inputs row, trace row, params]` (inline, or a call) and returns what it
/// stored (nothing, for a call);
/// `n_state` and `n_out` are the slots checked per step.
pub(super) fn emit_run<'f>(
    b: &mut FunctionBuilder<'f>,
    params: &[Value],
    ptr: ir::Type,
    (n_state, n_out): (u32, u32),
    step: impl FnOnce(&mut FunctionBuilder<'f>, [Value; 4]) -> StoreLog,
) {
    let (state, inputs, stride, trace, pbuf, steps) = (
        params[0], params[1], params[2], params[3], params[4], params[5],
    );
    let stride = b.ins().ishl_imm_u(stride, 3);
    let zs = b.ins().f64const(0.0);
    let zv = b.ins().splat(types::F64X2, zs);

    // head(steps left, inputs row, trace row, carried sum). Counting down keeps the values
    // live across a call of the step in six callee-saved registers of the System V ABI, and
    // a step's sums are folded into one vector before the next step (a call clobbers every
    // vector register).
    let head = b.create_block();
    let body = b.create_block();
    let exit = b.create_block();
    b.append_block_param(exit, types::F64X2);
    let left = b.append_block_param(head, ptr);
    let inp = b.append_block_param(head, ptr);
    let row = b.append_block_param(head, ptr);
    let carry = b.append_block_param(head, types::F64X2);
    b.ins().jump(
        head,
        &[steps.into(), inputs.into(), trace.into(), zv.into()],
    );

    b.switch_to_block(head);
    b.ins().brif(left, body, &[], exit, &[carry.into()]);

    b.switch_to_block(body);
    b.seal_block(body);
    let log = step(b, [state, inp, row, pbuf]);
    let mut acc = Accumulators {
        v: vec![None; ACCS],
        s: vec![None; ACCS],
        next: 0,
        next_s: 0,
    };
    acc.add_checked(b, &log, state, n_state, ptr);
    acc.add_checked(b, &log, row, n_out, ptr);
    let sum = acc.total(b);
    let carry1 = b.ins().fadd(carry, sum);
    let left1 = b.ins().iadd_imm_s(left, -1);
    let inp1 = b.ins().iadd(inp, stride);
    let row1 = b.ins().iadd_imm_s(row, 8 * i64::from(n_out));
    b.ins().jump(
        head,
        &[left1.into(), inp1.into(), row1.into(), carry1.into()],
    );
    b.seal_block(head);

    b.switch_to_block(exit);
    b.seal_block(exit);
    let v = b.block_params(exit)[0];
    let lo = b.ins().extractlane(v, 0);
    let hi = b.ins().extractlane(v, 1);
    let s = b.ins().fadd(lo, hi);
    // `s - s` is NaN exactly when `s` is infinite or NaN.
    let d = b.ins().fsub(s, s);
    let bad = b.ins().fcmp(ir::condcodes::FloatCC::Unordered, d, d);
    let bad = b.ins().uextend(types::I32, bad);
    b.ins().return_(&[bad]);
}

/// The accumulators that were used, added pairwise (a tree, not a chain); `None` if none was.
fn pairwise_sum(b: &mut FunctionBuilder<'_>, accs: &[Option<Value>]) -> Option<Value> {
    let mut v: Vec<Value> = accs.iter().flatten().copied().collect();
    while v.len() > 1 {
        v = v
            .chunks(2)
            .map(|p| match p {
                [a, c] => b.ins().fadd(*a, *c),
                [a] => *a,
                _ => unreachable!("chunks of two"),
            })
            .collect();
    }
    v.first().copied()
}

/// The running sums of the checked slots.
struct Accumulators {
    /// `None` until a slot is added (then the slot itself: no addition of a zero).
    v: Vec<Option<Value>>,
    /// Scalar accumulators, as many.
    s: Vec<Option<Value>>,
    next: usize,
    next_s: usize,
}

impl Accumulators {
    /// One vector: the accumulators summed pairwise, the scalar in lane 0.
    fn total(&self, b: &mut FunctionBuilder<'_>) -> Value {
        let v = match pairwise_sum(b, &self.v) {
            Some(v) => v,
            None => {
                let z = b.ins().f64const(0.0);
                b.ins().splat(types::F64X2, z)
            }
        };
        let sc = pairwise_sum(b, &self.s);
        match sc {
            // `scalar_to_vector` zeroes the other lane.
            Some(s) => {
                let s = b.ins().scalar_to_vector(types::F64X2, s);
                b.ins().fadd(v, s)
            }
            None => v,
        }
    }

    fn add_scalar(&mut self, b: &mut FunctionBuilder<'_>, x: Value) {
        let i = self.next_s % ACCS;
        self.s[i] = Some(match self.s[i] {
            Some(a) => b.ins().fadd(a, x),
            None => x,
        });
        self.next_s += 1;
    }

    fn add_vec(&mut self, b: &mut FunctionBuilder<'_>, x: Value) {
        let i = self.next % ACCS;
        self.v[i] = Some(match self.v[i] {
            Some(a) => b.ins().fadd(a, x),
            None => x,
        });
        self.next += 1;
    }

    /// Adds slots `0..n` of `base`: the values the log holds for them as they are, the others
    /// loaded (runs of them through [`Self::add_slots`]).
    fn add_checked(
        &mut self,
        b: &mut FunctionBuilder<'_>,
        log: &StoreLog,
        base: Value,
        n: u32,
        ptr: ir::Type,
    ) {
        let here = b
            .current_block()
            .expect("the check is emitted inside run's loop body");
        let mut s = 0;
        let mut unlogged_from = 0;
        while s < n {
            let Some(v) = log.get(here, base, s) else {
                s += 1;
                continue;
            };
            if unlogged_from < s {
                self.add_slots_from(b, base, unlogged_from, s, ptr);
            }
            let next = (s + 1 < n).then(|| log.get(here, base, s + 1)).flatten();
            s += match (v, next) {
                (Stored::Lane(p, 0), Some(Stored::Lane(q, 1))) if p == q => {
                    self.add_vec(b, p);
                    2
                }
                (Stored::Lane(p, lane), _) => {
                    let x = b.ins().extractlane(p, lane);
                    self.add_scalar(b, x);
                    1
                }
                (Stored::Scalar(x), _) => {
                    self.add_scalar(b, x);
                    1
                }
            };
            unlogged_from = s;
        }
        if unlogged_from < n {
            self.add_slots_from(b, base, unlogged_from, n, ptr);
        }
    }

    /// Adds slots `from..to` of `base`, loaded.
    fn add_slots_from(
        &mut self,
        b: &mut FunctionBuilder<'_>,
        base: Value,
        from: u32,
        to: u32,
        ptr: ir::Type,
    ) {
        let at = if from == 0 {
            base
        } else {
            b.ins().iadd_imm_s(base, 8 * i64::from(from))
        };
        self.add_slots(b, at, to - from, ptr);
    }

    /// Adds `n` slots starting at `base`: pairs as `f64x2`, a last odd slot to the scalar.
    fn add_slots(&mut self, b: &mut FunctionBuilder<'_>, base: Value, n: u32, ptr: ir::Type) {
        let flags = MemFlagsData::new().with_notrap();
        let pairs = n / 2;
        let mut done = 0;
        let mut base = base;
        if pairs > UNROLLED_PAIRS {
            // A loop over groups of ACCS pairs, one pair per accumulator.
            let groups = pairs / ACCS as u32;
            let lhead = b.create_block();
            let lbody = b.create_block();
            let lexit = b.create_block();
            let p = b.append_block_param(lhead, ptr);
            let vs: Vec<Value> = (0..ACCS)
                .map(|_| b.append_block_param(lhead, types::F64X2))
                .collect();
            let end = b
                .ins()
                .iadd_imm_s(base, 16 * ACCS as i64 * i64::from(groups));
            let mut args = vec![base.into()];
            for a in &mut self.v {
                let v = a.unwrap_or_else(|| {
                    let z = b.ins().f64const(0.0);
                    b.ins().splat(types::F64X2, z)
                });
                *a = Some(v);
                args.push(ir::BlockArg::from(v));
            }
            b.ins().jump(lhead, &args);
            b.switch_to_block(lhead);
            let more = b.ins().icmp(ir::condcodes::IntCC::UnsignedLessThan, p, end);
            let out: Vec<Value> = (0..ACCS)
                .map(|_| b.append_block_param(lexit, types::F64X2))
                .collect();
            let exit_args: Vec<ir::BlockArg> = vs.iter().map(|&v| v.into()).collect();
            b.ins().brif(more, lbody, &[], lexit, &exit_args);
            b.switch_to_block(lbody);
            b.seal_block(lbody);
            let mut next = Vec::with_capacity(ACCS + 1);
            let p1 = b.ins().iadd_imm_s(p, 16 * ACCS as i64);
            next.push(ir::BlockArg::from(p1));
            for (j, &v) in vs.iter().enumerate() {
                let x = b.ins().load(types::F64X2, flags, p, 16 * j as i32);
                let s = b.ins().fadd(v, x);
                next.push(s.into());
            }
            b.ins().jump(lhead, &next);
            b.seal_block(lhead);
            b.switch_to_block(lexit);
            b.seal_block(lexit);
            self.v = out.into_iter().map(Some).collect();
            done = groups * ACCS as u32;
            base = end;
        }
        if done == 0 {
            // A small buffer the step has just written one slot at a time: one 8-byte load
            // per slot, each forwarded from its store (a 16-byte load spanning two stores
            // waits for both to reach the cache).
            for j in 0..n {
                let x = b.ins().load(types::F64, flags, base, 8 * j as i32);
                self.add_scalar(b, x);
            }
            return;
        }
        // Offsets from `base`: fewer than ACCS pairs, so they fit an i32.
        for j in 0..pairs - done {
            let x = b.ins().load(types::F64X2, flags, base, 16 * j as i32);
            self.add_vec(b, x);
        }
        if n % 2 == 1 {
            let x = b
                .ins()
                .load(types::F64, flags, base, 16 * (pairs - done) as i32);
            self.add_scalar(b, x);
        }
    }
}
