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

use std::collections::HashMap;

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{self, AbiParam, InstBuilder, MemFlagsData, Value, types};
use cranelift_entity::EntityRef;
use cranelift_frontend::FunctionBuilder;

use crate::check::Checked;
use crate::ir::{BinaryOp, Circuit, ExprId, ExprKind, Func, Integrator, UnaryOp, UpdateKind};
use crate::layout::{Layout, Probe, TICK_SLOT};

/// Imported math functions, in the order of [`MATH_IMPORTS`].
pub(super) struct MathRefs {
    pub refs: HashMap<&'static str, ir::FuncRef>,
}

/// Symbol name, arity and address of every pinned math function the generated code may call.
pub(super) const MATH_IMPORTS: &[(&str, usize)] = &[
    ("spinal_tanh", 1),
    ("spinal_exp", 1),
    ("spinal_log", 1),
    ("spinal_sin", 1),
    ("spinal_cos", 1),
    ("spinal_sigmoid", 1),
    ("spinal_round", 1),
    ("spinal_pow", 2),
    ("spinal_fmod", 2),
];

pub(super) fn math_address(name: &str) -> *const u8 {
    use spinal_runtime::math as m;
    match name {
        "spinal_tanh" => m::tanh as *const u8,
        "spinal_exp" => m::exp as *const u8,
        "spinal_log" => m::log as *const u8,
        "spinal_sin" => m::sin as *const u8,
        "spinal_cos" => m::cos as *const u8,
        "spinal_sigmoid" => m::sigmoid as *const u8,
        "spinal_round" => m::round as *const u8,
        "spinal_pow" => m::pow as *const u8,
        _ => m::fmod as *const u8,
    }
}

/// The math imports the circuit's expressions call.
pub(super) fn used_math(ir: &Circuit) -> Vec<&'static str> {
    let mut used = Vec::new();
    for x in ir.exprs.values() {
        let name = match x.kind {
            ExprKind::Call1 { func, .. } => match func {
                Func::Tanh => "spinal_tanh",
                Func::Exp => "spinal_exp",
                Func::Log => "spinal_log",
                Func::Sin => "spinal_sin",
                Func::Cos => "spinal_cos",
                Func::Sigmoid => "spinal_sigmoid",
                Func::Round => "spinal_round",
                _ => continue,
            },
            ExprKind::Call2 {
                func: Func::Pow, ..
            } => "spinal_pow",
            ExprKind::Binary {
                op: BinaryOp::Rem, ..
            } => "spinal_fmod",
            _ => continue,
        };
        if !used.contains(&name) {
            used.push(name);
        }
    }
    used
}

/// What the step function reads from the hoisted region of `params`.
#[derive(Default)]
pub(super) struct Hoisted {
    /// Static expressions computed by `prepare`, by slot.
    pub exprs: Vec<ExprId>,
    pub slot_of: HashMap<ExprId, u32>,
    /// `dt / coef` for each Euler coefficient expression (or `dt` alone: key `None`).
    pub euler: HashMap<Option<ExprId>, u32>,
    /// Slots of `dt / 2` and `dt / 6` (RK4).
    pub rk_half: Option<u32>,
    pub rk_sixth: Option<u32>,
    /// Per-instance integration factors `dt / coef` of each loop group, in a strided region.
    pub group_factors: Vec<GroupFactors>,
    /// Number of hoisted slots.
    pub n: u32,
}

/// Factors of one loop group: instance `k`'s factor `f` is at hoisted slot `base + k*coefs.len() + f`.
#[derive(Default)]
pub(super) struct GroupFactors {
    pub base: u32,
    /// Instance 0's coefficient expression of each factor.
    pub coefs: Vec<ExprId>,
    /// Factor index of each update of the group (`None`: no coefficient, the factor is `dt`).
    pub of_update: Vec<Option<u32>>,
}

impl Hoisted {
    /// Decides what to hoist for `checked`.
    /// Updates of states in `groups` are computed inside loops and need nothing hoisted.
    pub fn plan(
        checked: &Checked,
        layout: &Layout,
        groups: &[super::reroll::LoopGroup],
    ) -> Hoisted {
        let ir = checked.ir();
        let mut h = Hoisted::default();
        let mut roots: Vec<ExprId> = Vec::new();
        for (sid, st) in ir.states.iter() {
            if groups.iter().any(|g| g.owns_state(sid.index() as u32)) {
                continue;
            }
            if let Some(u) = &st.update {
                roots.push(u.rhs);
                if let UpdateKind::Ode { coef } = u.kind {
                    if ir.integrator == Integrator::Euler {
                        if !h.euler.contains_key(&coef) {
                            h.euler.insert(coef, h.n);
                            h.n += 1;
                        }
                    } else if let Some(c) = coef {
                        roots.push(c);
                    }
                }
            }
        }
        if ir.integrator == Integrator::Rk4
            && ir.states.values().any(|s| {
                matches!(
                    s.update.as_ref().map(|u| u.kind),
                    Some(UpdateKind::Ode { .. })
                )
            })
        {
            h.rk_half = Some(h.n);
            h.rk_sixth = Some(h.n + 1);
            h.n += 2;
        }
        for d in ir.delays.values() {
            roots.push(d.source);
        }
        for o in ir.outputs.values() {
            if let Some(e) = ir.values[o.value].expr {
                roots.push(e);
            }
        }
        for p in &layout.probes {
            if let Probe::Value(v) = p {
                if let Some(e) = ir.values[*v].expr {
                    roots.push(e);
                }
            }
        }
        for g in groups {
            let mut gf = GroupFactors {
                base: h.n,
                ..GroupFactors::default()
            };
            for u in &g.updates {
                let f = match u.kind {
                    UpdateKind::Ode { coef: Some(c) } => {
                        gf.coefs.push(c);
                        Some(gf.coefs.len() as u32 - 1)
                    }
                    _ => None,
                };
                gf.of_update.push(f);
            }
            h.n += g.array.n * gf.coefs.len() as u32;
            h.group_factors.push(gf);
        }
        // Maximal static subtrees that do real work.
        let mut seen = vec![false; ir.exprs.len()];
        let mut stack = roots;
        while let Some(e) = stack.pop() {
            if seen[e.index()] {
                continue;
            }
            seen[e.index()] = true;
            let x = &ir.exprs[e];
            if x.is_static && !matches!(x.kind, ExprKind::Const(_) | ExprKind::Param(_)) {
                if !h.slot_of.contains_key(&e) {
                    h.slot_of.insert(e, h.n);
                    h.exprs.push(e);
                    h.n += 1;
                }
                continue;
            }
            match x.kind {
                ExprKind::Value(v) => stack.extend(ir.values[v].expr),
                ExprKind::DelayRead { delay, index } => {
                    stack.push(index);
                    stack.push(ir.delays[delay].source);
                }
                _ => stack.extend(ir.operands(e)),
            }
        }
        h
    }
}

/// Emits instructions for expressions of one evaluation context (a phase, a Runge–Kutta stage,
/// the outputs, or `prepare`).
pub(super) struct Emitter<'a, 'b> {
    pub b: &'a mut FunctionBuilder<'b>,
    pub ir: &'a Circuit,
    pub layout: &'a Layout,
    pub hoisted: &'a Hoisted,
    pub math: &'a MathRefs,
    pub state: Value,
    pub inputs: Value,
    pub outputs: Value,
    pub params: Value,
    pub mem: MemFlagsData,
    pub mem_ro: MemFlagsData,
    /// Current time value.
    pub time: Value,
    /// Values of ODE states during Runge–Kutta stages 2..4 (by state slot).
    pub overrides: HashMap<u32, Value>,
    /// Evaluated expressions of the current context.
    pub cache: HashMap<ExprId, Value>,
    /// Loads already made in the current context: (buffer kind, slot). Cleared with `cache`.
    pub loads: HashMap<(u8, u32), Value>,
    /// When false (inside `prepare`), hoisted expressions are computed, not loaded.
    pub use_hoisted: bool,
    /// Source names of values, for `--emit clif`.
    pub names: &'a mut Vec<(Value, String)>,
    /// Path of the value each defining expression computes.
    pub value_names: &'a HashMap<ExprId, String>,
    /// Set while emitting a loop body over a node array.
    pub lane: Option<Lane>,
}

/// The loop counter and array of a loop body; leaves inside the array are addressed relative
/// to the counter.
pub(super) struct Lane {
    pub k: Value,
    pub array: crate::ir::NodeArray,
    /// `(k + d) mod n` for each instance offset `d` used so far.
    pub kd: HashMap<u32, Value>,
    pub loads: HashMap<(u8, u32, u32), Value>,
    /// Base address of instance `(k + d) mod n` in each buffer.
    pub bases: HashMap<(u8, u32), Value>,
}

impl Emitter<'_, '_> {
    pub fn load(&mut self, base: Value, slot: u32, ro: bool) -> Value {
        let flags = if ro { self.mem_ro } else { self.mem };
        self.b
            .ins()
            .load(types::F64, flags, base, (slot as i32) * 8)
    }

    pub fn store(&mut self, base: Value, slot: u32, v: Value) {
        let flags = self.mem;
        self.b.ins().store(flags, v, base, (slot as i32) * 8);
    }

    /// A load of state (0), params (1) or inputs (2), made once per evaluation context.
    pub fn load_cached(&mut self, buf: u8, slot: u32) -> Value {
        if let Some(v) = self.loads.get(&(buf, slot)) {
            return *v;
        }
        let (base, ro) = match buf {
            0 => (self.state, false),
            1 => (self.params, true),
            _ => (self.inputs, true),
        };
        let v = self.load(base, slot, ro);
        self.loads.insert((buf, slot), v);
        v
    }

    /// `(instance offset, local index)` of a state (buf 0) or parameter (buf 1) inside the
    /// current loop's array, relative to instance 0.
    fn lane_rel(&self, buf: u8, idx: u32) -> Option<(u32, u32)> {
        let lane = self.lane.as_ref()?;
        let a = &lane.array;
        let (first, per) = if buf == 0 {
            (a.state_first, a.states_per)
        } else {
            (a.param_first, a.params_per)
        };
        if per == 0 || idx < first || idx >= first + a.n * per {
            return None;
        }
        Some(((idx - first) / per, (idx - first) % per))
    }

    /// Loads local entity `j` of instance `(k + d) mod n`.
    fn lane_load(&mut self, buf: u8, d: u32, j: u32) -> Value {
        let Some(lane) = self.lane.as_ref() else {
            return self.f(f64::NAN);
        };
        if let Some(v) = lane.loads.get(&(buf, d, j)) {
            return *v;
        }
        let (n, k) = (lane.array.n as i64, lane.k);
        let (first_slot, per) = if buf == 0 {
            (1 + lane.array.state_first, lane.array.states_per)
        } else {
            (lane.array.param_first, lane.array.params_per)
        };
        let idx = match lane.kd.get(&d) {
            Some(v) => *v,
            None => {
                let v = if d == 0 {
                    k
                } else {
                    let t = self.b.ins().iadd_imm_u(k, d as i64);
                    let wrap = self.b.ins().icmp_imm_u(
                        ir::condcodes::IntCC::UnsignedGreaterThanOrEqual,
                        t,
                        n,
                    );
                    let tm = self.b.ins().iadd_imm_s(t, -n);
                    self.b.ins().select(wrap, tm, t)
                };
                if let Some(l) = self.lane.as_mut() {
                    l.kd.insert(d, v);
                }
                v
            }
        };
        let addr = match self.lane.as_ref().and_then(|l| l.bases.get(&(buf, d))) {
            Some(a) => *a,
            None => {
                let base = if buf == 0 { self.state } else { self.params };
                let off = self.b.ins().imul_imm_u(idx, (per as i64) * 8);
                let a = self.b.ins().iadd(base, off);
                if let Some(l) = self.lane.as_mut() {
                    l.bases.insert((buf, d), a);
                }
                a
            }
        };
        let flags = if buf == 0 { self.mem } else { self.mem_ro };
        let v = self
            .b
            .ins()
            .load(types::F64, flags, addr, ((first_slot + j) as i32) * 8);
        if let Some(l) = self.lane.as_mut() {
            l.loads.insert((buf, d, j), v);
        }
        v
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
        self.loads.remove(&(0, slot));
    }

    fn f(&mut self, x: f64) -> Value {
        self.b.ins().f64const(x)
    }

    fn call(&mut self, name: &str, args: &[Value]) -> Value {
        let r = self.math.refs[name];
        let c = self.b.ins().call(r, args);
        self.b.inst_results(c)[0]
    }

    /// 1.0 if `c` else 0.0.
    fn bool_of(&mut self, c: Value) -> Value {
        let one = self.f(1.0);
        let zero = self.f(0.0);
        self.b.ins().select(c, one, zero)
    }

    fn truth(&mut self, x: Value) -> Value {
        let zero = self.f(0.0);
        self.b.ins().fcmp(FloatCC::NotEqual, x, zero)
    }

    /// What must be evaluated before `e` (values resolved to their definitions).
    fn deps(&self, e: ExprId) -> Vec<ExprId> {
        let ir = self.ir;
        if self.use_hoisted && self.hoisted.slot_of.contains_key(&e) {
            return Vec::new();
        }
        let mut d: Vec<ExprId> = ir.operands(e).map(|o| ir.resolve(o)).collect();
        if let ExprKind::DelayRead { delay, index } = ir.exprs[e].kind {
            if !matches!(ir.exprs[index].kind, ExprKind::Const(k) if k >= 1.0) {
                d.push(ir.resolve(ir.delays[delay].source));
            }
        }
        d
    }

    /// Evaluates `roots` in the interpreter's order (post-order DFS, each expression once).
    pub fn eval_roots(&mut self, roots: &[ExprId]) {
        for &root in roots {
            let root = self.ir.resolve(root);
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
        let e = self.ir.resolve(e);
        if let Some(v) = self.cache.get(&e) {
            return *v;
        }
        self.eval_roots(&[e]);
        self.cache[&e]
    }

    /// A source name for the value of `e`, if it has one worth printing.
    fn name_of(&self, e: ExprId) -> Option<String> {
        let ir = self.ir;
        if let Some(v) = self.value_names.get(&e) {
            return Some(v.clone());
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

    fn get(&self, e: ExprId) -> Value {
        self.cache[&self.ir.resolve(e)]
    }

    fn emit_one(&mut self, e: ExprId) -> Value {
        let ir = self.ir;
        if self.use_hoisted {
            if let Some(&slot) = self.hoisted.slot_of.get(&e) {
                let params = self.params;
                let n = ir.params.len() as u32;
                return self.load(params, n + slot, true);
            }
        }
        let v = match ir.exprs[e].kind {
            ExprKind::Const(x) => self.f(x),
            ExprKind::Value(_) => unreachable!("values are resolved before emission"),
            ExprKind::Param(p) => match self.lane_rel(1, p.index() as u32) {
                Some((d, j)) => self.lane_load(1, d, j),
                None => self.load_cached(1, p.index() as u32),
            },
            ExprKind::Input(i) => self.load_cached(2, i.index() as u32),
            ExprKind::State(s) if self.lane_rel(0, s.index() as u32).is_some() => {
                let (d, j) = self.lane_rel(0, s.index() as u32).unwrap_or((0, 0));
                self.lane_load(0, d, j)
            }
            ExprKind::State(s) => {
                let slot = self.layout.state_slot[s];
                match self.overrides.get(&slot) {
                    Some(v) => *v,
                    None => self.load_cached(0, slot),
                }
            }
            ExprKind::Time => self.time,
            ExprKind::DelayRead { delay, index } => self.delay_read(delay, index),
            ExprKind::Unary { op, arg } => {
                let a = self.get(arg);
                match op {
                    UnaryOp::Neg => self.b.ins().fneg(a),
                    UnaryOp::Not => {
                        let zero = self.f(0.0);
                        let c = self.b.ins().fcmp(FloatCC::Equal, a, zero);
                        self.bool_of(c)
                    }
                }
            }
            ExprKind::Binary { op, lhs, rhs } => {
                // Exact rewrites (IEEE 754 defines a - b as a + (-b), and + commutes):
                // (-a) + b = b - a,  a + (-b) = a - b,  a - (-b) = a + b.
                // They save an `fneg` (three instructions on x86-64) and change no bit.
                let neg_arg = |e: ExprId| match ir.exprs[ir.resolve(e)].kind {
                    ExprKind::Unary {
                        op: UnaryOp::Neg,
                        arg,
                    } if self.cache.contains_key(&ir.resolve(arg)) => Some(arg),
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
                    Func::Min | Func::Max | Func::Pow => self.f(f64::NAN),
                }
            }
            ExprKind::Call2 { func, a, b } => {
                let (x, y) = (self.get(a), self.get(b));
                match func {
                    Func::Max => self.max(x, y),
                    Func::Min => self.min(x, y),
                    Func::Pow => self.call("spinal_pow", &[x, y]),
                    _ => self.f(f64::NAN),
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
                self.b.ins().select(t, a, b)
            }
        };
        v
    }

    /// `if a > b then a else b`, written as `select(b < a, a, b)` (identical for every input,
    /// NaN included), the shape Cranelift lowers to a single `maxsd`.
    fn max(&mut self, a: Value, b: Value) -> Value {
        let c = self.b.ins().fcmp(FloatCC::LessThan, b, a);
        self.b.ins().select(c, a, b)
    }

    /// `if a < b then a else b`, written as `select(b > a, a, b)` (`minsd` shape).
    fn min(&mut self, a: Value, b: Value) -> Value {
        let c = self.b.ins().fcmp(FloatCC::GreaterThan, b, a);
        self.b.ins().select(c, a, b)
    }

    fn binary(&mut self, op: BinaryOp, a: Value, b: Value) -> Value {
        let cmp = |s: &mut Self, cc: FloatCC| {
            let c = s.b.ins().fcmp(cc, a, b);
            s.bool_of(c)
        };
        match op {
            BinaryOp::Add => self.b.ins().fadd(a, b),
            BinaryOp::Sub => self.b.ins().fsub(a, b),
            BinaryOp::Mul => self.b.ins().fmul(a, b),
            BinaryOp::Div => self.b.ins().fdiv(a, b),
            BinaryOp::Rem => self.call("spinal_fmod", &[a, b]),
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
    fn delay_read(&mut self, delay: crate::ir::DelayId, index: ExprId) -> Value {
        let ir = self.ir;
        let len = ir.delays[delay].len as i64;
        let head_slot = self.layout.delay_head[delay];
        let k = self.get(index);
        let one = self.f(1.0);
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
            .load(types::F64, flags, base, ((head_slot + 1) as i32) * 8);
        let is_now = self.b.ins().icmp_imm_u(ir::condcodes::IntCC::Equal, pos, 0);
        let now = if matches!(ir.exprs[index].kind, ExprKind::Const(c) if c >= 1.0) {
            old
        } else {
            self.get(ir.delays[delay].source)
        };
        self.b.ins().select(is_now, now, old)
    }
}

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

/// Emits `for k in 0..n { body(k) }`; the body runs in its own block.
fn emit_counted_loop(
    em: &mut Emitter<'_, '_>,
    n: i64,
    body_fn: impl FnOnce(&mut Emitter<'_, '_>, Value),
) {
    use cranelift_codegen::ir::condcodes::IntCC;
    let header = em.b.create_block();
    let k = em.b.append_block_param(header, types::I64);
    let body = em.b.create_block();
    let exit = em.b.create_block();
    let zero = em.b.ins().iconst(types::I64, 0);
    em.b.ins().jump(header, &[zero.into()]);
    em.b.switch_to_block(header);
    let more = em.b.ins().icmp_imm_u(IntCC::UnsignedLessThan, k, n);
    em.b.ins().brif(more, body, &[], exit, &[]);
    em.b.switch_to_block(body);
    em.b.seal_block(body);
    let saved = em.loads.clone();
    body_fn(em, k);
    em.loads = saved;
    let k1 = em.b.ins().iadd_imm_u(k, 1);
    em.b.ins().jump(header, &[k1.into()]);
    em.b.seal_block(header);
    em.b.switch_to_block(exit);
    em.b.seal_block(exit);
}

/// Body of `prepare`: computes hoisted values into `params[n_params..]`.
pub(super) fn emit_prepare(em: &mut Emitter<'_, '_>, groups: &[super::reroll::LoopGroup]) {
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
        if coefs.is_empty() {
            continue;
        }
        let base = n + em.hoisted.group_factors[gi].base;
        emit_counted_loop(em, g.array.n as i64, |em, k| {
            em.lane = Some(Lane {
                k,
                array: g.array.clone(),
                kd: HashMap::new(),
                loads: HashMap::new(),
                bases: HashMap::new(),
            });
            em.cache.clear();
            let off = em.b.ins().imul_imm_u(k, coefs.len() as i64 * 8);
            let dst = em.b.ins().iadd(params, off);
            for (f, &c) in coefs.iter().enumerate() {
                let c = em.value(c);
                let v = em.b.ins().fdiv(dt, c);
                let flags = em.mem;
                em.b.ins()
                    .store(flags, v, dst, ((base + f as u32) as i32) * 8);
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

struct OdeRef {
    slot: u32,
    rhs: ExprId,
    coef: Option<ExprId>,
}

/// Emits the loop computing a node array's new values (into its scratch region, or in place).
fn emit_group_loop(
    em: &mut Emitter<'_, '_>,
    gi: usize,
    g: &super::reroll::LoopGroup,
    scratch_base: u32,
    dt: Value,
) {
    let saved_hoist = em.use_hoisted;
    em.use_hoisted = false;
    emit_counted_loop(em, g.array.n as i64, |em, k| {
        em.cache.clear();
        em.lane = Some(Lane {
            k,
            array: g.array.clone(),
            kd: HashMap::new(),
            loads: HashMap::new(),
            bases: HashMap::new(),
        });
        let n_scratch = g.updates.iter().filter(|u| !u.direct).count() as i64;
        let off = em.b.ins().imul_imm_u(k, n_scratch * 8);
        let dst = em.b.ins().iadd(em.state, off);
        let own_off = em.b.ins().imul_imm_u(k, (g.array.states_per as i64) * 8);
        let own = em.b.ins().iadd(em.state, own_off);
        // Per-instance factors `dt / coef`, computed by `prepare` (same instructions, done once).
        let gf = &em.hoisted.group_factors[gi];
        let n_f = gf.coefs.len() as i64;
        let factor_base = em.ir.params.len() as u32 + gf.base;
        let factor_of: Vec<Option<u32>> = gf.of_update.clone();
        let fptr = if n_f > 0 {
            let foff = em.b.ins().imul_imm_u(k, n_f * 8);
            Some(em.b.ins().iadd(em.params, foff))
        } else {
            None
        };
        // Every new value of the iteration is computed before anything is stored.
        let mut news = Vec::with_capacity(g.updates.len());
        for (ui, u) in g.updates.iter().enumerate() {
            let r = em.value(u.rhs);
            let new = match u.kind {
                UpdateKind::Next => r,
                UpdateKind::Ode { .. } => {
                    let x = em.lane_load(0, 0, u.local);
                    let factor = match (factor_of[ui], fptr) {
                        (Some(f), Some(p)) => {
                            let ro = em.mem_ro;
                            em.b.ins()
                                .load(types::F64, ro, p, ((factor_base + f) as i32) * 8)
                        }
                        _ => dt,
                    };
                    let inc = em.b.ins().fmul(factor, r);
                    em.b.ins().fadd(x, inc)
                }
            };
            news.push(new);
        }
        let flags = em.mem;
        let mut s_idx = 0u32;
        for (u, new) in g.updates.iter().zip(news) {
            if u.direct {
                em.b.ins().store(
                    flags,
                    new,
                    own,
                    ((1 + g.array.state_first + u.local) as i32) * 8,
                );
            } else {
                em.b.ins().store(
                    flags,
                    new,
                    dst,
                    ((scratch_base + g.scratch + s_idx) as i32) * 8,
                );
                s_idx += 1;
            }
        }
        em.lane = None;
        em.cache.clear();
    });
    em.use_hoisted = saved_hoist;
}

/// Copies a node array's new values from its scratch region into the state.
fn emit_group_commit(em: &mut Emitter<'_, '_>, g: &super::reroll::LoopGroup, scratch_base: u32) {
    let n_upd = g.updates.iter().filter(|u| !u.direct).count() as i64;
    // Every state of the array may have changed.
    em.loads
        .retain(|(buf, slot), _| !(*buf == 0 && g.owns_state(slot.saturating_sub(1))));
    if n_upd == 0 {
        return;
    }
    emit_counted_loop(em, g.array.n as i64, |em, k| {
        let src_off = em.b.ins().imul_imm_u(k, n_upd * 8);
        let src = em.b.ins().iadd(em.state, src_off);
        let dst_off = em.b.ins().imul_imm_u(k, (g.array.states_per as i64) * 8);
        let dst = em.b.ins().iadd(em.state, dst_off);
        let flags = em.mem;
        for (u_idx, u) in g.updates.iter().filter(|u| !u.direct).enumerate() {
            let v = em.b.ins().load(
                types::F64,
                flags,
                src,
                ((scratch_base + g.scratch + u_idx as u32) as i32) * 8,
            );
            em.b.ins().store(
                flags,
                v,
                dst,
                ((1 + g.array.state_first + u.local) as i32) * 8,
            );
        }
    });
}

/// Body of `step`. `groups` are node arrays compiled as loops; their new values go through a
/// scratch region that starts at state slot `scratch_base`.
pub(super) fn emit_step(
    em: &mut Emitter<'_, '_>,
    groups: &[super::reroll::LoopGroup],
    scratch_base: u32,
) {
    let ir = em.ir;
    let layout = em.layout;
    let n_params = ir.params.len() as u32;
    let (state, params) = (em.state, em.params);
    let dt = em.load(params, 0, true);
    let tick = em.load_cached(0, TICK_SLOT as u32);
    let t0 = em.b.ins().fmul(tick, dt);
    let mut samples: Vec<Value> = Vec::new();
    for p in 0..ir.n_phases {
        em.clear();
        em.overrides.clear();
        em.time = t0;
        let mut discrete = Vec::new();
        let mut odes: Vec<OdeRef> = Vec::new();
        let mut ode_roots = Vec::new();
        let mut other_roots = Vec::new();
        let phase_groups: Vec<&super::reroll::LoopGroup> =
            groups.iter().filter(|g| g.phase == p).collect();
        for (gi, g) in groups.iter().enumerate().filter(|(_, g)| g.phase == p) {
            emit_group_loop(em, gi, g, scratch_base, dt);
        }
        for (s, st) in ir.states.iter() {
            let Some(u) = &st.update else { continue };
            if u.phase != p || phase_groups.iter().any(|g| g.owns_state(s.index() as u32)) {
                continue;
            }
            let slot = layout.state_slot[s];
            match u.kind {
                UpdateKind::Next => {
                    other_roots.push(u.rhs);
                    discrete.push((slot, u.rhs));
                }
                UpdateKind::Ode { coef } => {
                    ode_roots.push(u.rhs);
                    if let Some(c) = coef {
                        if ir.integrator == Integrator::Rk4 {
                            other_roots.push(c);
                        }
                    }
                    odes.push(OdeRef {
                        slot,
                        rhs: u.rhs,
                        coef,
                    });
                }
            }
        }
        if p == 0 {
            for d in ir.delays.values() {
                other_roots.push(d.source);
            }
        }
        if ir.integrator == Integrator::Euler || odes.is_empty() {
            // Store each new value as soon as it is computed (short live ranges, fewer spills).
            // Sound because a slot's old value is put in the load cache before the slot is
            // stored, so every later read in this phase still sees the old value; delay sources
            // are sampled before any store.
            if p == 0 {
                samples = ir.delays.values().map(|d| em.value(d.source)).collect();
            }
            let mut stored = Vec::new();
            for &(slot, rhs) in &discrete {
                let _old = em.load_cached(0, slot);
                let v = em.value(rhs);
                em.store(state, slot, v);
                stored.push(slot);
            }
            for o in &odes {
                let x = em.load_cached(0, o.slot);
                let r = em.value(o.rhs);
                let k = em.load(params, n_params + em.hoisted.euler[&o.coef], true);
                let inc = em.b.ins().fmul(k, r);
                let new = em.b.ins().fadd(x, inc);
                em.names
                    .push((new, format!("{} (euler)", slot_name(layout, o.slot))));
                em.store(state, o.slot, new);
                stored.push(o.slot);
            }
            for slot in stored {
                em.loads.remove(&(0, slot));
            }
            for g in &phase_groups {
                emit_group_commit(em, g, scratch_base);
            }
            continue;
        }
        em.eval_roots(&ode_roots);
        em.eval_roots(&other_roots);
        if p == 0 {
            samples = ir.delays.values().map(|d| em.value(d.source)).collect();
        }
        let mut pending: Vec<(u32, Value)> = discrete
            .iter()
            .map(|&(slot, rhs)| (slot, em.value(rhs)))
            .collect();
        // Only Runge–Kutta phases reach here (Euler phases took the early-store path above).
        if !odes.is_empty() {
            let half = em.load(params, n_params + em.hoisted.rk_half.unwrap_or(0), true);
            let sixth = em.load(params, n_params + em.hoisted.rk_sixth.unwrap_or(0), true);
            let x0: Vec<Value> = odes.iter().map(|o| em.load(state, o.slot, false)).collect();
            let coefs: Vec<Option<Value>> =
                odes.iter().map(|o| o.coef.map(|c| em.value(c))).collect();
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
                    let inc = em.b.ins().fmul(h, ks[i][stage - 1]);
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
                let inc = em.b.ins().fmul(sixth, s3);
                let new = em.b.ins().fadd(x0[i], inc);
                em.names
                    .push((new, format!("{} (rk4)", slot_name(layout, o.slot))));
                pending.push((o.slot, new));
            }
        }
        for (slot, v) in pending {
            em.store_state(slot, v);
        }
        for g in &phase_groups {
            emit_group_commit(em, g, scratch_base);
        }
    }
    // Shift the delay lines.
    for ((d, dl), sample) in ir.delays.iter().zip(samples) {
        let head_slot = layout.delay_head[d];
        let len = dl.len as i64;
        let head_f = em.load(state, head_slot, false);
        let head = em.b.ins().fcvt_to_uint_sat(types::I64, head_f);
        let off = em.b.ins().imul_imm_u(head, 8);
        let base = em.b.ins().iadd(state, off);
        let flags = em.mem;
        em.b.ins()
            .store(flags, sample, base, ((head_slot + 1) as i32) * 8);
        let next = em.b.ins().iadd_imm_u(head, 1);
        let leni = em.b.ins().iconst(types::I64, len);
        let wrapped = em.b.ins().urem(next, leni);
        let nf = em.b.ins().fcvt_from_uint(types::F64, wrapped);
        em.store(state, head_slot, nf);
    }
    let one = em.f(1.0);
    let tick1 = em.b.ins().fadd(tick, one);
    em.store_state(TICK_SLOT as u32, tick1);
    // Outputs and probes, from the new state.
    em.clear();
    em.overrides.clear();
    em.time = em.b.ins().fmul(tick1, dt);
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
            Probe::State(s) => em.load_cached(0, layout.state_slot[s]),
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

fn slot_name(layout: &Layout, slot: u32) -> &str {
    layout
        .slot_names
        .get(slot as usize)
        .map(String::as_str)
        .unwrap_or("?")
}
