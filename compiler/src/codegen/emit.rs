//! Expression emission: the [`Emitter`] turns IR expressions of one evaluation context into
//! Cranelift instructions, with a per-context load cache and loop-relative addressing.

use crate::layout::byte_offset;
use std::collections::HashMap;

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{self, InstBuilder, MemFlagsData, Value, types};
use cranelift_entity::EntityRef;
use cranelift_frontend::FunctionBuilder;

use crate::ir::{BinaryOp, ExprId, ExprKind, FlatCircuit, Func, UnaryOp, ValueId};
use crate::layout::Layout;

use super::hoist::Hoisted;
use super::math::MathRefs;

/// The buffers a step reads: the state (read-write), the parameters with the hoisted values,
/// and the inputs (both read-only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum Buf {
    State,
    Params,
    Inputs,
}

/// Emits instructions for expressions of one evaluation context (a phase, a Runge–Kutta stage,
/// the outputs, or `prepare`).
pub(super) struct Emitter<'a, 'b> {
    pub b: &'a mut FunctionBuilder<'b>,
    pub ir: &'a FlatCircuit,
    pub layout: &'a Layout,
    pub hoisted: &'a Hoisted,
    pub math: &'a MathRefs,
    pub state: Value,
    pub inputs: Value,
    pub outputs: Value,
    pub params: Value,
    pub mem: MemFlagsData,
    /// Flags of a read-only load. In `step` and `outputs`, where nothing writes the parameter
    /// buffer, they also carry `can_move`: such a load is a pure value that Cranelift places
    /// at its first use instead of where it was emitted. State loads never carry `readonly`:
    /// Cranelift's contract for it is that the memory is not written at all while the function
    /// runs, and `step` writes every state it updates.
    pub mem_ro: MemFlagsData,
    /// Current time value.
    pub time: Value,
    /// Values of ODE states during Runge–Kutta stages 2..4 (by state slot).
    pub overrides: HashMap<u32, Value>,
    /// Evaluated expressions of the current context.
    pub cache: HashMap<ExprId, Value>,
    /// Loads already made in the current context: (buffer kind, slot). Cleared with `cache`.
    pub loads: HashMap<(Buf, u32), Value>,
    /// When false (inside `prepare`), hoisted expressions are computed, not loaded.
    pub use_hoisted: bool,
    /// Source names of values, for `--emit clif`.
    pub names: &'a mut Vec<(Value, String)>,
    /// Path of the value each defining expression computes.
    /// The value each expression defines (the last one, when several resolve to it): its
    /// path names the expression in CLIF.
    pub value_names: &'a rustc_hash::FxHashMap<ExprId, crate::ir::ValueId>,
    /// Set while emitting a loop body over a node array.
    pub lane: Option<Lane>,
    /// Inside a sub-stepped block: its held inputs (evaluated in phase 0 of the outer step).
    pub held: HashMap<ValueId, Value>,
    pub held_ids: Vec<ValueId>,
    /// A specialised compilation: the whole parameter buffer (parameters, then hoisted
    /// values) and which slots are folded (read as constants instead of loads).
    pub spec: Option<(&'a [f64], &'a [bool])>,
    /// Fold specialised values inside loop bodies too. Only with Cranelift's mid-end on: it
    /// hoists the constants out of the loop; without it they are rebuilt every iteration,
    /// which measured slower than the strided loads (ring1000: 3.07 against 2.45 µs).
    pub fold_in_loops: bool,
    /// In the AOT `outputs` entry (after a step's shift): output twins are read one cell
    /// further back, where the step read them (`check::output_events`: twins keep 2 cells).
    pub twins_one_back: bool,
    /// In `run`, which emits the step inline: the values stored at fixed slots, which its
    /// check adds without loading them again (`run::StoreLog`).
    pub log: Option<super::run::StoreLog>,
}

pub(super) use super::small::SmallPairs;

/// The loop counter and array of a loop body; leaves inside the array are addressed relative
/// to the counter.
pub(super) struct Lane {
    pub k: Value,
    pub array: crate::ir::NodeArray,
    /// Two instances, `k` and `k + 1`, per iteration: every value of the body is an `f64x2`.
    /// Only in the loop's interior, where `(k + d) mod n = k + signed(d)` for every offset read.
    pub vector: bool,
    /// Absolute slot in the parameter buffer of the strided copy (`prepare` makes it) of each
    /// local parameter `j`, as `(j, slot)`. Empty inside `prepare`, which reads the parameters.
    pub param_copies: Vec<(u32, u32)>,
    /// A short array compiled straight-line, pair by pair (`loops::emit_small_group`): the
    /// current pair `k = 2p` and every pair vector loaded so far, shared by all the pairs.
    pub small: Option<SmallPairs>,
    pub loads: HashMap<(Buf, u32, u32), Value>,
    /// Base address of instance `(k + d) mod n` in each buffer region (by element stride).
    pub bases: HashMap<(Buf, u32, u32), Value>,
}

impl Lane {
    pub fn new(
        k: Value,
        array: &crate::ir::NodeArray,
        vector: bool,
        param_copies: Vec<(u32, u32)>,
    ) -> Lane {
        Lane {
            k,
            array: array.clone(),
            vector,
            param_copies,
            small: None,
            loads: HashMap::new(),
            bases: HashMap::new(),
        }
    }
}

/// Memory flags of a vector access: not trapping, but only 8-byte aligned; a read-only one
/// may also be `movable` (as `Emitter::mem_ro` is in `step` and `outputs`).
pub(super) fn vector_flags(readonly: bool, movable: bool) -> MemFlagsData {
    let f = MemFlagsData::new().with_notrap();
    match (readonly, movable) {
        (false, _) => f,
        (true, false) => f.with_readonly(),
        (true, true) => f.with_readonly().with_can_move(),
    }
}

impl Emitter<'_, '_> {
    /// `ir.resolve`, stopping at the held inputs of the block being emitted.
    pub fn res(&self, e: ExprId) -> ExprId {
        self.ir.resolve_held(e, &self.held_ids)
    }

    pub fn load(&mut self, base: Value, slot: u32, ro: bool) -> Value {
        if ro
            && base == self.params
            && let Some((v, fixed)) = self.spec
            && fixed.get(slot as usize) == Some(&true)
        {
            return self.b.ins().f64const(v[slot as usize]);
        }
        let flags = if ro { self.mem_ro } else { self.mem };
        self.b
            .ins()
            .load(types::F64, flags, base, byte_offset(slot))
    }

    pub fn store(&mut self, base: Value, slot: u32, v: Value) {
        let flags = self.mem;
        self.b.ins().store(flags, v, base, byte_offset(slot));
        self.log_store(base, slot, v);
    }

    /// Records, for `run`'s check, that `v` (a scalar or a pair) is now at `slot` of `base`.
    pub fn log_store(&mut self, base: Value, slot: u32, v: Value) {
        if let Some(log) = self.log.as_mut() {
            let block = self.b.current_block();
            let pair = self.b.func.dfg.value_type(v) == types::F64X2;
            log.record(block, base, slot, v, pair);
        }
    }

    /// A store through a computed address: `run`'s check forgets every recorded value.
    pub fn log_unknown_store(&mut self) {
        if let Some(log) = self.log.as_mut() {
            log.forget();
        }
    }

    /// A load from one of the step's buffers, made once per evaluation context.
    pub fn load_cached(&mut self, buf: Buf, slot: u32) -> Value {
        if let Some(v) = self.loads.get(&(buf, slot)) {
            return *v;
        }
        let (base, ro) = match buf {
            Buf::State => (self.state, false),
            Buf::Params => (self.params, true),
            Buf::Inputs => (self.inputs, true),
        };
        let v = self.load(base, slot, ro);
        self.loads.insert((buf, slot), v);
        v
    }

    /// `(instance offset, local index)` of a state or parameter inside the
    /// current loop's array, relative to instance 0.
    pub(super) fn lane_rel(&self, buf: Buf, idx: u32) -> Option<(u32, u32)> {
        let lane = self.lane.as_ref()?;
        let a = &lane.array;
        let (first, per) = if buf == Buf::State {
            (a.state_first, a.states_per)
        } else {
            (a.param_first, a.params_per)
        };
        if per == 0 || idx < first || idx >= first + a.n * per {
            return None;
        }
        Some(((idx - first) / per, (idx - first) % per))
    }

    /// Loads local entity `j` of instance `(k + d) mod n` (of `k + d` and `k + 1 + d` as one
    /// `f64x2` in a vector body). States are strided (`1 + state_first + j*n + q`, see
    /// `layout`); parameters are read from their strided copy when the body has one, else from
    /// the parameters themselves (`param_first + q*params_per + j`).
    pub(super) fn lane_load(&mut self, buf: Buf, d: u32, j: u32) -> Value {
        let Some(lane) = self.lane.as_ref() else {
            unreachable!("lane_load outside a loop body");
        };
        if let Some(v) = lane.loads.get(&(buf, d, j)) {
            return *v;
        }
        let (n, k, vector) = (lane.array.n, lane.k, lane.vector);
        let a = &lane.array;
        let copy = match buf {
            Buf::Params => lane
                .param_copies
                .iter()
                .find(|(pj, _)| *pj == j)
                .map(|x| x.1),
            _ => None,
        };
        let (stride, slot) = match (buf, copy) {
            (Buf::State, _) => (1, 1 + a.state_first + j * n),
            (Buf::Params, Some(s)) => (1, s),
            (Buf::Params, None) => (a.params_per, a.param_first + j),
            (Buf::Inputs, _) => unreachable!("inputs are never instance-relative"),
        };
        if let Some(k0) = lane.small.as_ref().map(|p| p.k) {
            let v = self.small_pair_load(buf, slot, stride, (k0 + d) % n, n);
            if let Some(l) = self.lane.as_mut() {
                l.loads.insert((buf, d, j), v);
            }
            return v;
        }
        // Inside the interior (and for `d = 0`) instance `k + signed(d)` is addressed from
        // instance `k`'s base with an immediate offset; a wrapping read (outside the interior,
        // one instance at a time) computes its index.
        let (base_d, shift) = if d == 0 || vector {
            (0, super::reroll::signed_offset(d, n) * stride as i64)
        } else {
            (d, 0)
        };
        let addr = match self
            .lane
            .as_ref()
            .and_then(|l| l.bases.get(&(buf, base_d, stride)))
        {
            Some(a) => *a,
            None => {
                let idx = if base_d == 0 {
                    k
                } else {
                    let t = self.b.ins().iadd_imm_u(k, d as i64);
                    let wrap = self.b.ins().icmp_imm_u(
                        ir::condcodes::IntCC::UnsignedGreaterThanOrEqual,
                        t,
                        n as i64,
                    );
                    let tm = self.b.ins().iadd_imm_s(t, -(n as i64));
                    self.b.ins().select(wrap, tm, t)
                };
                let base = if buf == Buf::State {
                    self.state
                } else {
                    self.params
                };
                let off = self.b.ins().imul_imm_u(idx, (stride as i64) * 8);
                let a = self.b.ins().iadd(base, off);
                if let Some(l) = self.lane.as_mut() {
                    l.bases.insert((buf, base_d, stride), a);
                }
                a
            }
        };
        let offset = crate::layout::shifted_byte_offset(slot, shift);
        let ro = buf != Buf::State;
        if ro && let Some(x) = self.uniform_spec(slot, stride, n) {
            let c = self.f(x);
            let v = self.widen(c);
            if let Some(l) = self.lane.as_mut() {
                l.loads.insert((buf, d, j), v);
            }
            return v;
        }
        let scalar_flags = if ro { self.mem_ro } else { self.mem };
        let v = if !vector {
            self.b.ins().load(types::F64, scalar_flags, addr, offset)
        } else if stride == 1 {
            self.b.ins().load(
                types::F64X2,
                vector_flags(ro, self.mem_ro.can_move()),
                addr,
                offset,
            )
        } else {
            let lo = self.b.ins().load(types::F64, scalar_flags, addr, offset);
            let hi = self
                .b
                .ins()
                .load(types::F64, scalar_flags, addr, offset + stride as i32 * 8);
            let v = self.b.ins().scalar_to_vector(types::F64X2, lo);
            self.b.ins().insertlane(v, hi, 1)
        };
        if let Some(l) = self.lane.as_mut() {
            l.loads.insert((buf, d, j), v);
        }
        v
    }

    /// In a specialised compilation, the value every instance `q < n` has at parameter-buffer
    /// slot `slot + q*stride`, if they all have the same bits (stored once, broadcast as a
    /// constant); `None` when they differ or the code is not specialised.
    pub(super) fn uniform_spec(&self, slot: u32, stride: u32, n: u32) -> Option<f64> {
        // A short array's straight-line pairs are not a loop: their constants need no hoisting.
        if self.lane.as_ref().is_some_and(|l| l.small.is_none()) && !self.fold_in_loops {
            return None;
        }
        let (s, fixed) = self.spec?;
        let first = *s.get(slot as usize)?;
        (0..n)
            .all(|q| {
                let i = (slot + q * stride) as usize;
                fixed.get(i) == Some(&true)
                    && s.get(i).is_some_and(|x| x.to_bits() == first.to_bits())
            })
            .then_some(first)
    }

    /// Whether the body being emitted computes two instances at once.
    pub(super) fn vector(&self) -> bool {
        self.lane.as_ref().is_some_and(|l| l.vector)
    }

    /// `x` as the body's value type: broadcast to both lanes in a vector body.
    pub(super) fn widen(&mut self, x: Value) -> Value {
        if self.vector() && self.b.func.dfg.value_type(x) == types::F64 {
            self.b.ins().splat(types::F64X2, x)
        } else {
            x
        }
    }

    /// Starts a new evaluation context (after a phase's commit, or for another Runge–Kutta
    /// stage). Loads stay valid: state memory changes only through [`Self::store_state`], which
    /// records the stored value, and parameters and inputs never change during a step.
    pub fn clear(&mut self) {
        self.cache.clear();
    }

    /// Stores a new state value and forwards it to later reads of the slot.
    pub fn store_state(&mut self, slot: u32, v: Value) {
        let state = self.state;
        self.store(state, slot, v);
        // Forwarding the value would keep it live in a register until the outputs; measured
        // slower on quad4 (more spills) than reloading it. Forget the slot instead.
        self.loads.remove(&(Buf::State, slot));
    }

    /// A scalar `f64` constant.
    pub(super) fn f(&mut self, x: f64) -> Value {
        self.b.ins().f64const(x)
    }

    /// A constant of the body's value type (both lanes in a vector body).
    pub(super) fn fw(&mut self, x: f64) -> Value {
        let c = self.f(x);
        self.widen(c)
    }

    /// A call of a pinned math function; in a vector body, one call per lane (the same
    /// function on the same operands, so the lanes are bit-identical to scalar code).
    pub(super) fn call(&mut self, name: &str, args: &[Value]) -> Value {
        let r = self.math.refs[name];
        if !args
            .first()
            .is_some_and(|a| self.b.func.dfg.value_type(*a) == types::F64X2)
        {
            let c = self.b.ins().call(r, args);
            return self.b.inst_results(c)[0];
        }
        let mut lanes = [None; 2];
        for (i, slot) in lanes.iter_mut().enumerate() {
            let xs: Vec<Value> = args
                .iter()
                .map(|a| self.b.ins().extractlane(*a, i as u8))
                .collect();
            let c = self.b.ins().call(r, &xs);
            *slot = Some(self.b.inst_results(c)[0]);
        }
        let [Some(lo), Some(hi)] = lanes else {
            unreachable!("both lanes computed")
        };
        let v = self.b.ins().scalar_to_vector(types::F64X2, lo);
        self.b.ins().insertlane(v, hi, 1)
    }

    /// `if c then a else b` for a condition from `fcmp`/`truth` (a lane mask in a vector body).
    pub(super) fn pick(&mut self, c: Value, a: Value, b: Value) -> Value {
        if self.b.func.dfg.value_type(c).is_vector() {
            let m = self.b.ins().bitcast(types::F64X2, MemFlagsData::new(), c);
            self.b.ins().bitselect(m, a, b)
        } else {
            self.b.ins().select(c, a, b)
        }
    }

    /// 1.0 if `c` else 0.0.
    pub(super) fn bool_of(&mut self, c: Value) -> Value {
        let one = self.fw(1.0);
        let zero = self.fw(0.0);
        self.pick(c, one, zero)
    }

    pub(super) fn truth(&mut self, x: Value) -> Value {
        let zero = self.f(0.0);
        let zero = if self.b.func.dfg.value_type(x) == types::F64X2 {
            self.b.ins().splat(types::F64X2, zero)
        } else {
            zero
        };
        self.b.ins().fcmp(FloatCC::NotEqual, x, zero)
    }

    /// What must be evaluated before `e` (values resolved to their definitions).
    pub(super) fn deps(&self, e: ExprId) -> Vec<ExprId> {
        let ir = self.ir;
        if self.use_hoisted && self.hoisted.slot_of.contains_key(&e) {
            return Vec::new();
        }
        let mut d: Vec<ExprId> = ir.operands(e).map(|o| self.res(o)).collect();
        if let ExprKind::DelayRead { delay, index } = ir.exprs[e].kind
            && !matches!(ir.exprs[index].kind, ExprKind::Const(k) if k >= 1.0)
        {
            d.push(self.res(ir.delays[delay].source));
        }
        d
    }

    /// Evaluates `roots` in the interpreter's order (post-order DFS, each expression once).
    pub fn eval_roots(&mut self, roots: &[ExprId]) {
        for &root in roots {
            let root = self.res(root);
            let mut stack = vec![(root, false)];
            while let Some((e, expanded)) = stack.pop() {
                if self.cache.contains_key(&e) {
                    continue;
                }
                if !expanded {
                    stack.push((e, true));
                    for o in self.deps(e) {
                        if !self.cache.contains_key(&o) {
                            stack.push((o, false));
                        }
                    }
                    continue;
                }
                let v = self.emit_one(e);
                if let Some(name) = self.name_of(e) {
                    self.names.push((v, name));
                }
                self.cache.insert(e, v);
            }
        }
    }

    pub fn value(&mut self, e: ExprId) -> Value {
        let e = self.res(e);
        if let Some(v) = self.cache.get(&e) {
            return *v;
        }
        self.eval_roots(&[e]);
        self.cache[&e]
    }

    /// A source name for the value of `e`, if it has one worth printing.
    pub(super) fn name_of(&self, e: ExprId) -> Option<String> {
        let ir = self.ir;
        if let Some(&v) = self.value_names.get(&e) {
            return Some(ir.values[v].path.clone());
        }
        match ir.exprs[e].kind {
            ExprKind::State(s) => Some(ir.states[s].path.clone()),
            ExprKind::Param(p) => Some(format!("${}", ir.params[p].path)),
            ExprKind::Input(i) => Some(format!("@{}", ir.inputs[i].name)),
            _ if self.use_hoisted && self.hoisted.slot_of.contains_key(&e) => {
                Some("hoisted".into())
            }
            _ => None,
        }
    }

    pub(super) fn get(&self, e: ExprId) -> Value {
        self.cache[&self.res(e)]
    }

    /// Emits `e` (its operands are already in the cache); in a vector body the result is an
    /// `f64x2`, scalar leaves (constants, inputs, states and parameters outside the array,
    /// time) broadcast to both lanes.
    pub(super) fn emit_one(&mut self, e: ExprId) -> Value {
        let v = self.emit_scalar_or_lanes(e);
        self.widen(v)
    }

    fn emit_scalar_or_lanes(&mut self, e: ExprId) -> Value {
        let ir = self.ir;
        if self.use_hoisted
            && let Some(&slot) = self.hoisted.slot_of.get(&e)
        {
            let params = self.params;
            let n = ir.params.len() as u32;
            return self.load(params, n + slot, true);
        }

        match ir.exprs[e].kind {
            ExprKind::Const(x) => self.f(x),
            ExprKind::Value(v) => match self.held.get(&v) {
                Some(h) => *h,
                None => unreachable!("values are resolved before emission"),
            },
            ExprKind::Param(p) => match self.lane_rel(Buf::Params, p.index() as u32) {
                Some((d, j)) => self.lane_load(Buf::Params, d, j),
                None => self.load_cached(Buf::Params, p.index() as u32),
            },
            ExprKind::Input(i) => self.load_cached(Buf::Inputs, i.index() as u32),
            ExprKind::State(s)
                if let Some((d, j)) = self.lane_rel(Buf::State, s.index() as u32) =>
            {
                self.lane_load(Buf::State, d, j)
            }
            ExprKind::State(s) => {
                let slot = self.layout.state_slot[s];
                match self.overrides.get(&slot) {
                    Some(v) => *v,
                    None => self.load_cached(Buf::State, slot),
                }
            }
            ExprKind::Time => self.time,
            ExprKind::DelayRead { delay, index } => self.delay_read(delay, index),
            ExprKind::Unary { op, arg } => {
                let a = self.get(arg);
                match op {
                    UnaryOp::Neg => self.b.ins().fneg(a),
                    UnaryOp::Not => {
                        let zero = self.fw(0.0);
                        let c = self.b.ins().fcmp(FloatCC::Equal, a, zero);
                        self.bool_of(c)
                    }
                }
            }
            ExprKind::Binary { op, lhs, rhs } => {
                // Exact rewrites (IEEE 754 defines a - b as a + (-b), and + commutes):
                // (-a) + b = b - a,  a + (-b) = a - b,  a - (-b) = a + b.
                // They save an `fneg` (three instructions on x86-64) and change no bit.
                let neg_arg = |e: ExprId| match ir.exprs[self.res(e)].kind {
                    ExprKind::Unary {
                        op: UnaryOp::Neg,
                        arg,
                    } if self.cache.contains_key(&self.res(arg)) => Some(arg),
                    _ => None,
                };
                match (op, neg_arg(lhs), neg_arg(rhs)) {
                    (BinaryOp::Add, Some(x), _) => {
                        let (x, b) = (self.get(x), self.get(rhs));
                        self.b.ins().fsub(b, x)
                    }
                    (BinaryOp::Add, None, Some(y)) => {
                        let (a, y) = (self.get(lhs), self.get(y));
                        self.b.ins().fsub(a, y)
                    }
                    (BinaryOp::Sub, _, Some(y)) => {
                        let (a, y) = (self.get(lhs), self.get(y));
                        self.b.ins().fadd(a, y)
                    }
                    _ => {
                        let (a, b) = (self.get(lhs), self.get(rhs));
                        self.binary(op, a, b)
                    }
                }
            }
            ExprKind::Call1 { func, arg } => {
                let a = self.get(arg);
                match func {
                    Func::Abs => self.b.ins().fabs(a),
                    Func::Sqrt => self.b.ins().sqrt(a),
                    Func::Floor => self.b.ins().floor(a),
                    Func::Ceil => self.b.ins().ceil(a),
                    Func::Tanh => self.call("spinal_tanh", &[a]),
                    Func::Exp => self.call("spinal_exp", &[a]),
                    Func::Log => self.call("spinal_log", &[a]),
                    Func::Sin => self.call("spinal_sin", &[a]),
                    Func::Cos => self.call("spinal_cos", &[a]),
                    Func::Sigmoid => self.call("spinal_sigmoid", &[a]),
                    Func::Round => self.call("spinal_round", &[a]),
                    Func::Sinh => self.call("spinal_sinh", &[a]),
                    Func::Cosh => self.call("spinal_cosh", &[a]),
                    Func::Sign => self.call("spinal_sign", &[a]),
                    Func::Min | Func::Max | Func::Pow | Func::Atan2 | Func::Gauss => {
                        unreachable!("{func:?} takes two arguments (the checker guarantees it)")
                    }
                }
            }
            ExprKind::Call2 { func, a, b } => {
                let (x, y) = (self.get(a), self.get(b));
                match func {
                    Func::Max => self.max(x, y),
                    Func::Min => self.min(x, y),
                    Func::Pow => self.call("spinal_pow", &[x, y]),
                    Func::Atan2 => self.call("spinal_atan2", &[x, y]),
                    Func::Gauss => self.call("spinal_gauss", &[x, y]),
                    other => {
                        unreachable!("{other:?} takes one argument (the checker guarantees it)")
                    }
                }
            }
            ExprKind::Clamp { x, lo, hi } => {
                let (x, lo, hi) = (self.get(x), self.get(lo), self.get(hi));
                let m = self.max(x, lo);
                self.min(m, hi)
            }
            ExprKind::Select { cond, then, else_ } => {
                let (c, a, b) = (self.get(cond), self.get(then), self.get(else_));
                let t = self.truth(c);
                self.pick(t, a, b)
            }
        }
    }

    /// `if a > b then a else b`, written as `select(b < a, a, b)` (identical for every input,
    /// NaN included), the shape Cranelift lowers to a single `maxsd`.
    pub(super) fn max(&mut self, a: Value, b: Value) -> Value {
        let c = self.b.ins().fcmp(FloatCC::LessThan, b, a);
        self.pick(c, a, b)
    }

    /// `if a < b then a else b`, written as `select(b > a, a, b)` (`minsd` shape).
    pub(super) fn min(&mut self, a: Value, b: Value) -> Value {
        let c = self.b.ins().fcmp(FloatCC::GreaterThan, b, a);
        self.pick(c, a, b)
    }

    /// Whether `v` is an `f64const` that is not a NaN (`a op c` and `c op a` are then the same
    /// bits for `+` and `*`: IEEE 754 commutes them, and only a NaN operand's payload depends on
    /// the order).
    fn is_plain_const(&self, v: Value) -> bool {
        use cranelift_codegen::ir::{InstructionData, Opcode};
        let Some(inst) = self.b.func.dfg.value_def(v).inst() else {
            return false;
        };
        match self.b.func.dfg.insts[inst] {
            InstructionData::UnaryIeee64 {
                opcode: Opcode::F64const,
                imm,
            } => !f64::from_bits(imm.bits()).is_nan(),
            _ => false,
        }
    }

    /// `a * b`, a constant put second (x86-64 then reads it from the constant pool as the
    /// instruction's memory operand instead of building it in a register).
    pub(super) fn fmul(&mut self, a: Value, b: Value) -> Value {
        if self.is_plain_const(a) && !self.is_plain_const(b) {
            self.b.ins().fmul(b, a)
        } else {
            self.b.ins().fmul(a, b)
        }
    }

    /// `a + b`, a constant put second (as [`Self::fmul`]).
    pub(super) fn fadd(&mut self, a: Value, b: Value) -> Value {
        if self.is_plain_const(a) && !self.is_plain_const(b) {
            self.b.ins().fadd(b, a)
        } else {
            self.b.ins().fadd(a, b)
        }
    }

    pub(super) fn binary(&mut self, op: BinaryOp, a: Value, b: Value) -> Value {
        let cmp = |s: &mut Self, cc: FloatCC| {
            let c = s.b.ins().fcmp(cc, a, b);
            s.bool_of(c)
        };
        match op {
            BinaryOp::Add => self.fadd(a, b),
            BinaryOp::Sub => self.b.ins().fsub(a, b),
            BinaryOp::Mul => self.fmul(a, b),
            BinaryOp::Div => self.b.ins().fdiv(a, b),
            BinaryOp::Rem => self.call("spinal_fmod", &[a, b]),
            BinaryOp::Pow => self.call("spinal_pow", &[a, b]),
            BinaryOp::Eq => cmp(self, FloatCC::Equal),
            BinaryOp::Ne => cmp(self, FloatCC::NotEqual),
            BinaryOp::Lt => cmp(self, FloatCC::LessThan),
            BinaryOp::Le => cmp(self, FloatCC::LessThanOrEqual),
            BinaryOp::Gt => cmp(self, FloatCC::GreaterThan),
            BinaryOp::Ge => cmp(self, FloatCC::GreaterThanOrEqual),
            BinaryOp::And | BinaryOp::Or => {
                let (x, y) = (self.truth(a), self.truth(b));
                let c = if op == BinaryOp::And {
                    self.b.ins().band(x, y)
                } else {
                    self.b.ins().bor(x, y)
                };
                self.bool_of(c)
            }
        }
    }

    /// Delay read with the interpreter's clamping: `k < 1` or NaN reads the source now, `k >= len`
    /// reads the oldest value, otherwise `trunc(k)` steps ago.
    pub(super) fn delay_read(&mut self, delay: crate::ir::DelayId, index: ExprId) -> Value {
        let ir = self.ir;
        let len = ir.delays[delay].len as i64;
        let head_slot = self.layout.delay_head[delay];
        let k = self.get(index);
        let one = self.f(1.0);
        let k = if self.twins_one_back && ir.delays[delay].in_outputs {
            self.b.ins().fadd(k, one)
        } else {
            k
        };
        let lenf = self.f(len as f64);
        let ge1 = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, k, one);
        let gelen = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, k, lenf);
        let kt = self.b.ins().fcvt_to_uint_sat(types::I64, k);
        let leni = self.b.ins().iconst(types::I64, len);
        let zero = self.b.ins().iconst(types::I64, 0);
        let upper = self.b.ins().select(gelen, leni, kt);
        let pos = self.b.ins().select(ge1, upper, zero);
        let state = self.state;
        let head_f = self.load(state, head_slot, false);
        let head = self.b.ins().fcvt_to_uint_sat(types::I64, head_f);
        let sum = self.b.ins().iadd(head, leni);
        let back = self.b.ins().isub(sum, pos);
        let idx = self.b.ins().urem(back, leni);
        let off = self.b.ins().imul_imm_u(idx, 8);
        let base = self.b.ins().iadd(state, off);
        let flags = self.mem;
        let old = self
            .b
            .ins()
            .load(types::F64, flags, base, byte_offset(head_slot + 1));
        let is_now = self.b.ins().icmp_imm_u(ir::condcodes::IntCC::Equal, pos, 0);
        let now = if matches!(ir.exprs[index].kind, ExprKind::Const(c) if c >= 1.0) {
            old
        } else {
            self.get(ir.delays[delay].source)
        };
        self.b.ins().select(is_now, now, old)
    }
}
