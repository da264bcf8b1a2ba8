//! The `run` entry point: many steps per call. It calls the module's own `step` once per
//! step over a row of the caller's input matrix and a row of its trace, and checks every step's
//! states and outputs for a non-finite value as it goes, two slots per `f64x2` operation.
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

/// `extern "C" fn(state, inputs, in_stride_bytes, trace, params, steps) -> u32`: 1 when a step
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

/// Independent accumulators, so that the additions of one step do not wait on each other.
const ACCS: usize = 8;
/// Up to this many slot pairs the check is written out; more go through a loop.
const UNROLLED_PAIRS: u32 = 16;

/// The body of `run`. `params` are the function's six parameters; `step` calls the module's
/// step function; `n_state` and `n_out` are the slots checked per step.
pub(super) fn emit_run(
    b: &mut FunctionBuilder<'_>,
    params: &[Value],
    step: ir::FuncRef,
    ptr: ir::Type,
    n_state: u32,
    n_out: u32,
) {
    let (state, inputs, stride, trace, pbuf, steps) = (
        params[0], params[1], params[2], params[3], params[4], params[5],
    );
    let zs = b.ins().f64const(0.0);
    let zv = b.ins().splat(types::F64X2, zs);
    let zero = b.ins().iconst(ptr, 0);

    // head(k, inputs row, trace row, accumulators..., scalar accumulator)
    let head = b.create_block();
    let body = b.create_block();
    let exit = b.create_block();
    for _ in 0..ACCS {
        b.append_block_param(exit, types::F64X2);
    }
    b.append_block_param(exit, types::F64);
    let k = b.append_block_param(head, ptr);
    let inp = b.append_block_param(head, ptr);
    let row = b.append_block_param(head, ptr);
    let accs: Vec<Value> = (0..ACCS)
        .map(|_| b.append_block_param(head, types::F64X2))
        .collect();
    let acc_s = b.append_block_param(head, types::F64);
    let mut args: Vec<ir::BlockArg> = vec![zero.into(), inputs.into(), trace.into()];
    args.extend((0..ACCS).map(|_| ir::BlockArg::from(zv)));
    args.push(zs.into());
    b.ins().jump(head, &args);

    b.switch_to_block(head);
    let more = b
        .ins()
        .icmp(ir::condcodes::IntCC::UnsignedLessThan, k, steps);
    let exit_args: Vec<ir::BlockArg> = accs
        .iter()
        .chain(std::iter::once(&acc_s))
        .map(|&v| v.into())
        .collect();
    b.ins().brif(more, body, &[], exit, &exit_args);

    b.switch_to_block(body);
    b.seal_block(body);
    b.ins().call(step, &[state, inp, row, pbuf]);
    let mut acc = Accumulators {
        v: accs.clone(),
        s: acc_s,
        next: 0,
    };
    acc.add_slots(b, state, n_state, ptr);
    acc.add_slots(b, row, n_out, ptr);
    let k1 = b.ins().iadd_imm_s(k, 1);
    let inp1 = b.ins().iadd(inp, stride);
    let row1 = b.ins().iadd_imm_s(row, 8 * i64::from(n_out));
    let mut args = vec![k1.into(), inp1.into(), row1.into()];
    args.extend(acc.v.iter().map(|&v| ir::BlockArg::from(v)));
    args.push(acc.s.into());
    b.ins().jump(head, &args);
    b.seal_block(head);

    b.switch_to_block(exit);
    b.seal_block(exit);
    let ends = b.block_params(exit).to_vec();
    let mut v = ends[0];
    for &a in &ends[1..ACCS] {
        v = b.ins().fadd(v, a);
    }
    let lo = b.ins().extractlane(v, 0);
    let hi = b.ins().extractlane(v, 1);
    let s = b.ins().fadd(lo, hi);
    let s = b.ins().fadd(s, ends[ACCS]);
    // `s - s` is NaN exactly when `s` is infinite or NaN.
    let d = b.ins().fsub(s, s);
    let bad = b.ins().fcmp(ir::condcodes::FloatCC::Unordered, d, d);
    let bad = b.ins().uextend(types::I32, bad);
    b.ins().return_(&[bad]);
}

/// The running sums of the checked slots.
struct Accumulators {
    v: Vec<Value>,
    s: Value,
    next: usize,
}

impl Accumulators {
    fn add_vec(&mut self, b: &mut FunctionBuilder<'_>, x: Value) {
        let i = self.next % ACCS;
        self.v[i] = b.ins().fadd(self.v[i], x);
        self.next += 1;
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
            args.extend(self.v.iter().map(|&v| ir::BlockArg::from(v)));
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
            self.v = out;
            done = groups * ACCS as u32;
            base = end;
        }
        // Offsets from `base`: fewer than UNROLLED_PAIRS + ACCS pairs, so they fit an i32.
        for j in 0..pairs - done {
            let x = b.ins().load(types::F64X2, flags, base, 16 * j as i32);
            self.add_vec(b, x);
        }
        if n % 2 == 1 {
            let x = b
                .ins()
                .load(types::F64, flags, base, 16 * (pairs - done) as i32);
            self.s = b.ins().fadd(self.s, x);
        }
    }
}
