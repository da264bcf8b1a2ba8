//! The flattened circuit IR: what `check` accepts and every backend consumes.
//!
//! A [`FlatCircuit`] is one root circuit with every node instance inlined. Entities live in arenas
//! (`PrimaryMap`) with typed ids that print as `p3`, `s12`, `v7`, `e42`, `in0`, `out1`, `dl0`.
//!
//! # Invariants (established by `lower`, verified by [`verify`] after every `check` in debug builds)
//! * **Post-order expressions.** Every expression's operands have smaller [`ExprId`]s than the
//!   expression itself, so a single forward pass over any subtree evaluates it.
//! * **Static sub-language.** Parameter defaults, state and delay initial values are *static*:
//!   built only from constants and parameters ([`Expr::is_static`]).
//! * **Values are acyclic.** A [`Value`] (a `let`, a node input or an output) may read other
//!   values; `check` orders them topologically and rejects algebraic loops.
//! * **Synchronous phases.** Each state has at most one [`Update`], tagged with a phase. Within a
//!   phase every right-hand side reads the values as they were when the phase began; phase `k+1`
//!   sees what phase `k` committed. Delay lines are sampled at the start of the step and shifted
//!   at its end.
//! * **Output twins.** A delay line with `in_outputs` is sampled in the output context after the
//!   outputs and shifted after them; no phase, held input or other delay source reads it.
//! * **Parameter 0 is `dt`.** Parameters are constant during a run and live in a buffer, so a
//!   sweep changes them without recompiling.

pub mod display;
pub mod verify;

use cranelift_entity::{PrimaryMap, entity_impl};
use spinal_grammar::Span;

#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParamId(u32);
entity_impl!(ParamId, "p");
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct InputId(u32);
entity_impl!(InputId, "in");
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct OutputId(u32);
entity_impl!(OutputId, "out");
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StateId(u32);
entity_impl!(StateId, "s");
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ValueId(u32);
entity_impl!(ValueId, "v");
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DelayId(u32);
entity_impl!(DelayId, "dl");
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExprId(u32);
entity_impl!(ExprId, "e");

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Num,
    Bool,
}

impl Ty {
    pub fn name(self) -> &'static str {
        match self {
            Ty::Num => "number",
            Ty::Bool => "boolean",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// `x + (dt/c) * rhs` for `c * d(x)/dt = rhs`.
    Euler,
    /// Classic fourth-order Runge–Kutta (see `docs/language.md` for the exact operation order).
    Rk4,
}

impl Integrator {
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
        }
    }
    pub fn parse(s: &str) -> Option<Integrator> {
        match s {
            "euler" => Some(Integrator::Euler),
            "rk4" => Some(Integrator::Rk4),
            _ => None,
        }
    }
}

/// A circuit with every node inlined.
#[derive(Clone, Debug, PartialEq)]
pub struct FlatCircuit {
    pub name: String,
    pub docs: Vec<String>,
    pub integrator: Integrator,
    pub params: PrimaryMap<ParamId, Param>,
    pub inputs: PrimaryMap<InputId, Input>,
    pub outputs: PrimaryMap<OutputId, Output>,
    pub states: PrimaryMap<StateId, State>,
    pub values: PrimaryMap<ValueId, Value>,
    pub delays: PrimaryMap<DelayId, Delay>,
    pub exprs: PrimaryMap<ExprId, Expr>,
    /// Number of phases (at least 1).
    pub n_phases: u32,
    /// Node arrays whose instances occupy regular, contiguous id ranges (a backend may compile
    /// them as loops). Purely descriptive: the entities above are complete without it.
    pub arrays: Vec<NodeArray>,
    /// Nodes that run with their own `dt` or integrator (sub-stepped blocks). Empty when every
    /// node runs with the root's settings.
    pub rates: Vec<Rate>,
}

/// A node instance (with its whole subtree) that runs with its own time step or integrator
/// (docs/language.md, "Per-node rates and integrators"). In each outer step, after the commit
/// of phase 0, its updates run `substeps` times in a row (each time all of its `n_phases`
/// phases, then the shift of its delay lines), with `Time` = `(tick * substeps + j) * dt`.
/// Its `held` inputs are evaluated once, in phase 0 of the outer step, and read as constants
/// by every inner step. The root's phases skip its states and delay lines.
#[derive(Clone, Debug, PartialEq)]
pub struct Rate {
    /// The node's path, e.g. `osc` or `legs[2]`.
    pub path: String,
    /// The node's time step: parameter 0 (the root's) when only the integrator differs.
    pub dt: ParamId,
    /// Inner steps per outer step (at least 1).
    pub substeps: u32,
    pub integrator: Integrator,
    /// Phases of one inner step (the node's `then` blocks), at least 1.
    pub n_phases: u32,
    /// The node's states, `StateId`s `states.start .. states.end`.
    pub states: std::ops::Range<u32>,
    /// The node's delay lines (its event memories included).
    pub delays: std::ops::Range<u32>,
    /// The node's input ports, read from inside as held values.
    pub held: Vec<ValueId>,
    pub span: Span,
}

impl Rate {
    pub fn owns_state(&self, s: StateId) -> bool {
        self.states.contains(&(s.index() as u32))
    }
    pub fn owns_delay(&self, d: DelayId) -> bool {
        self.delays.contains(&(d.index() as u32))
    }
}

/// A node array `name[n]` whose instance `k` owns states
/// `state_first + k*states_per .. + states_per` and parameters
/// `param_first + k*params_per .. + params_per`.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeArray {
    pub path: String,
    pub n: u32,
    pub state_first: u32,
    pub states_per: u32,
    pub param_first: u32,
    pub params_per: u32,
}

/// A run-time constant. `default` is static; it is overridden by `--set` / `set_param`.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub path: String,
    pub default: ExprId,
    pub span: Span,
    /// Declared unit (`{ unit "s" }`), checked by `check::units`.
    pub unit: Option<String>,
}

/// A root-circuit input port.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    pub name: String,
    pub ty: Ty,
    pub default: f64,
    pub meta: spinal_runtime::PortMeta,
    pub span: Span,
}

/// A root-circuit output port, evaluated after the step's last phase.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    pub name: String,
    pub value: ValueId,
    pub meta: spinal_runtime::PortMeta,
}

#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub path: String,
    pub ty: Ty,
    /// Static initial value.
    pub init: ExprId,
    pub update: Option<Update>,
    pub span: Span,
    /// Declared unit, checked by `check::units`.
    pub unit: Option<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Update {
    pub phase: u32,
    pub kind: UpdateKind,
    pub rhs: ExprId,
    pub span: Span,
    /// A reset of a differential equation's state (`on cond { x = value }`): when `cond`
    /// (read at the start of the step, as `rhs`) holds, the step sets the state to `value`
    /// instead of integrating. `None` for discrete updates: lowering folds their resets into
    /// `rhs`.
    pub reset: Option<Reset>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reset {
    pub cond: ExprId,
    pub value: ExprId,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UpdateKind {
    /// `x(t+1) = rhs`
    Next,
    /// `coef * d(x)/dt = rhs` (`coef` is static; `None` means 1).
    Ode { coef: Option<ExprId> },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueKind {
    Let,
    NodeInput,
    Output,
}

/// A named algebraic definition. `expr` is `None` only while lowering is in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    pub path: String,
    pub ty: Ty,
    pub kind: ValueKind,
    pub expr: Option<ExprId>,
    pub span: Span,
    /// Declared unit of a `let` (outputs carry theirs in `Output::meta`).
    pub unit: Option<String>,
}

/// A ring buffer of the last `len` values of `source`.
#[derive(Clone, Debug, PartialEq)]
pub struct Delay {
    pub path: String,
    pub len: u32,
    pub source: ExprId,
    /// Static value that fills the buffer at reset.
    pub init: ExprId,
    pub span: Span,
    /// The memory of an edge or a derivative (`rising`, `falling`, `pulse`, `deriv`): it
    /// compares its source with the source one step earlier (see `check::events`).
    pub edge: Option<&'static str>,
    /// The event call a hidden memory belongs to: the id of the call's first delay line, shared
    /// by every memory of one `pulse(...)` or `deriv(...)`. `None` for a declared `delay`.
    pub call: Option<u32>,
    /// The output twin of an event memory (`check::output_events`): its source is evaluated
    /// with the outputs, after the step's phases, and it shifts after them, so an output
    /// compares what it sees now with what it saw one tick earlier. Read only by outputs and
    /// probes; never by a phase or a sub-stepped block.
    pub in_outputs: bool,
    /// The duration a line was declared with (`delay h[20 ms]`), in seconds: its `len` is that
    /// many steps of the `dt` it compiled with, so a run-time `dt` must keep it whole
    /// (`params::check_rates`). `None` for a length in steps.
    pub seconds: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub ty: Ty,
    pub span: Span,
    /// Built only from constants and parameters.
    pub is_static: bool,
}

#[derive(Clone, Copy, Debug)]
pub enum ExprKind {
    Const(f64),
    Param(ParamId),
    Input(InputId),
    State(StateId),
    Value(ValueId),
    /// Time at the start of the step (or of the Runge–Kutta stage): `tick * dt + c * dt`.
    Time,
    /// `delay[index]`: the source's value `index` steps ago.
    DelayRead {
        delay: DelayId,
        index: ExprId,
    },
    Unary {
        op: UnaryOp,
        arg: ExprId,
    },
    Binary {
        op: BinaryOp,
        lhs: ExprId,
        rhs: ExprId,
    },
    Call1 {
        func: Func,
        arg: ExprId,
    },
    Call2 {
        func: Func,
        a: ExprId,
        b: ExprId,
    },
    /// `clamp(x, lo, hi)`, the only three-argument function.
    Clamp {
        x: ExprId,
        lo: ExprId,
        hi: ExprId,
    },
    Select {
        cond: ExprId,
        then: ExprId,
        else_: ExprId,
    },
}

/// Structural equality in which constants compare by their bits: `0.0` and `-0.0` (or two NaNs
/// with different payloads) are different constants, because they compile to different code.
/// The JIT's compile cache relies on this to never hand out code for a different circuit.
impl PartialEq for ExprKind {
    fn eq(&self, other: &Self) -> bool {
        use ExprKind as K;
        match (*self, *other) {
            (K::Const(a), K::Const(b)) => a.to_bits() == b.to_bits(),
            (K::Param(a), K::Param(b)) => a == b,
            (K::Input(a), K::Input(b)) => a == b,
            (K::State(a), K::State(b)) => a == b,
            (K::Value(a), K::Value(b)) => a == b,
            (K::Time, K::Time) => true,
            (
                K::DelayRead {
                    delay: d1,
                    index: i1,
                },
                K::DelayRead {
                    delay: d2,
                    index: i2,
                },
            ) => d1 == d2 && i1 == i2,
            (K::Unary { op: o1, arg: a1 }, K::Unary { op: o2, arg: a2 }) => o1 == o2 && a1 == a2,
            (
                K::Binary {
                    op: o1,
                    lhs: l1,
                    rhs: r1,
                },
                K::Binary {
                    op: o2,
                    lhs: l2,
                    rhs: r2,
                },
            ) => o1 == o2 && l1 == l2 && r1 == r2,
            (K::Call1 { func: f1, arg: a1 }, K::Call1 { func: f2, arg: a2 }) => {
                f1 == f2 && a1 == a2
            }
            (
                K::Call2 {
                    func: f1,
                    a: a1,
                    b: b1,
                },
                K::Call2 {
                    func: f2,
                    a: a2,
                    b: b2,
                },
            ) => f1 == f2 && a1 == a2 && b1 == b2,
            (
                K::Clamp {
                    x: x1,
                    lo: l1,
                    hi: h1,
                },
                K::Clamp {
                    x: x2,
                    lo: l2,
                    hi: h2,
                },
            ) => x1 == x2 && l1 == l2 && h1 == h2,
            (
                K::Select {
                    cond: c1,
                    then: t1,
                    else_: e1,
                },
                K::Select {
                    cond: c2,
                    then: t2,
                    else_: e2,
                },
            ) => c1 == c2 && t1 == t2 && e1 == e2,
            _ => false,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnaryOp {
    Neg,
    Not,
}

/// The binary operators: the AST's own enum (one table of operators and their symbols). Lowering
/// turns `^` into the `pow` function, but every backend also evaluates `Pow` as the pinned `pow`.
pub use spinal_grammar::ast::BinaryOp;

/// Built-in functions. Their implementations are in `spinal_runtime::math` (see [`crate::ops`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    Tanh,
    Exp,
    Log,
    Sqrt,
    Abs,
    Sin,
    Cos,
    Sigmoid,
    Floor,
    Ceil,
    Round,
    Sinh,
    Cosh,
    Sign,
    Min,
    Max,
    Pow,
    Atan2,
    /// A standard normal sample `gauss(stream, counter)` (`spinal_runtime::math::gauss`):
    /// made by lowering for `noise` and `ou`, never written by a user (not in [`Func::ALL`]).
    Gauss,
}

impl Func {
    pub const ALL: &'static [Func] = &[
        Func::Tanh,
        Func::Exp,
        Func::Log,
        Func::Sqrt,
        Func::Abs,
        Func::Sin,
        Func::Cos,
        Func::Sigmoid,
        Func::Floor,
        Func::Ceil,
        Func::Round,
        Func::Sinh,
        Func::Cosh,
        Func::Sign,
        Func::Min,
        Func::Max,
        Func::Pow,
        Func::Atan2,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Func::Tanh => "tanh",
            Func::Exp => "exp",
            Func::Log => "log",
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Sigmoid => "sigmoid",
            Func::Floor => "floor",
            Func::Ceil => "ceil",
            Func::Round => "round",
            Func::Min => "min",
            Func::Max => "max",
            Func::Pow => "pow",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
            Func::Sign => "sign",
            Func::Atan2 => "atan2",
            Func::Gauss => "gauss",
        }
    }
    pub fn arity(self) -> usize {
        match self {
            Func::Min | Func::Max | Func::Pow | Func::Atan2 | Func::Gauss => 2,
            _ => 1,
        }
    }
    pub fn from_name(s: &str) -> Option<Func> {
        Func::ALL.iter().copied().find(|f| f.name() == s)
    }
}

impl ExprKind {
    /// The same expression with every operand replaced by `f(operand)` (leaves unchanged).
    pub fn map_operands(self, mut f: impl FnMut(ExprId) -> ExprId) -> ExprKind {
        use ExprKind as K;
        match self {
            K::Const(_) | K::Param(_) | K::Input(_) | K::State(_) | K::Value(_) | K::Time => self,
            K::DelayRead { delay, index } => K::DelayRead {
                delay,
                index: f(index),
            },
            K::Unary { op, arg } => K::Unary { op, arg: f(arg) },
            K::Binary { op, lhs, rhs } => K::Binary {
                op,
                lhs: f(lhs),
                rhs: f(rhs),
            },
            K::Call1 { func, arg } => K::Call1 { func, arg: f(arg) },
            K::Call2 { func, a, b } => K::Call2 {
                func,
                a: f(a),
                b: f(b),
            },
            K::Clamp { x, lo, hi } => K::Clamp {
                x: f(x),
                lo: f(lo),
                hi: f(hi),
            },
            K::Select { cond, then, else_ } => K::Select {
                cond: f(cond),
                then: f(then),
                else_: f(else_),
            },
        }
    }
}

impl FlatCircuit {
    /// The operands of an expression, in evaluation order.
    pub fn operands(&self, e: ExprId) -> impl Iterator<Item = ExprId> {
        let ops: [Option<ExprId>; 3] = match self.exprs[e].kind {
            ExprKind::Const(_)
            | ExprKind::Param(_)
            | ExprKind::Input(_)
            | ExprKind::State(_)
            | ExprKind::Value(_)
            | ExprKind::Time => [None, None, None],
            ExprKind::DelayRead { index, .. } => [Some(index), None, None],
            ExprKind::Unary { arg, .. } | ExprKind::Call1 { arg, .. } => [Some(arg), None, None],
            ExprKind::Binary { lhs, rhs, .. } => [Some(lhs), Some(rhs), None],
            ExprKind::Call2 { a, b, .. } => [Some(a), Some(b), None],
            ExprKind::Clamp { x, lo, hi } => [Some(x), Some(lo), Some(hi)],
            ExprKind::Select { cond, then, else_ } => [Some(cond), Some(then), Some(else_)],
        };
        ops.into_iter().flatten()
    }

    /// Follows `Value` references to the expression that defines the value.
    pub fn resolve(&self, mut e: ExprId) -> ExprId {
        // Bounded: check has verified values are acyclic; the bound guards unchecked IR.
        for _ in 0..=self.values.len() {
            match self.exprs[e].kind {
                ExprKind::Value(v) => match self.values[v].expr {
                    Some(x) => e = x,
                    None => return e,
                },
                _ => return e,
            }
        }
        e
    }

    pub fn dt_param(&self) -> ParamId {
        ParamId::from_u32(0)
    }

    /// The sub-stepped block a state belongs to (`None`: the root's phases update it).
    pub fn rate_of_state(&self, s: StateId) -> Option<usize> {
        self.rates.iter().position(|r| r.owns_state(s))
    }

    /// The sub-stepped block a delay line belongs to.
    pub fn rate_of_delay(&self, d: DelayId) -> Option<usize> {
        self.rates.iter().position(|r| r.owns_delay(d))
    }

    /// Like [`Self::resolve`], but stops at the values in `held` (read as held inputs inside a
    /// sub-stepped block).
    pub fn resolve_held(&self, mut e: ExprId, held: &[ValueId]) -> ExprId {
        if held.is_empty() {
            return self.resolve(e);
        }
        for _ in 0..=self.values.len() {
            match self.exprs[e].kind {
                ExprKind::Value(v) if held.contains(&v) => return e,
                ExprKind::Value(v) => match self.values[v].expr {
                    Some(x) => e = x,
                    None => return e,
                },
                _ => return e,
            }
        }
        e
    }
}

pub use cranelift_entity::EntityRef;

impl FlatCircuit {
    /// The memory the IR holds, in bytes: every entity's record plus the text of its path and
    /// unit (an estimate from lengths, not allocator capacities). `spinal bench` reports it per
    /// node instance, to show that it grows linearly with the node count.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let text = |s: &str| s.len();
        let unit = |u: &Option<String>| u.as_deref().map_or(0, str::len);
        let meta = |m: &spinal_runtime::PortMeta| {
            m.unit.as_deref().map_or(0, str::len) + m.quantity.as_deref().map_or(0, str::len)
        };
        let params: usize = self
            .params
            .values()
            .map(|p| size_of::<Param>() + text(&p.path) + unit(&p.unit))
            .sum();
        let inputs: usize = self
            .inputs
            .values()
            .map(|i| size_of::<Input>() + text(&i.name) + meta(&i.meta))
            .sum();
        let outputs: usize = self
            .outputs
            .values()
            .map(|o| size_of::<Output>() + text(&o.name) + meta(&o.meta))
            .sum();
        let states: usize = self
            .states
            .values()
            .map(|s| size_of::<State>() + text(&s.path) + unit(&s.unit))
            .sum();
        let values: usize = self
            .values
            .values()
            .map(|v| size_of::<Value>() + text(&v.path) + unit(&v.unit))
            .sum();
        let delays: usize = self
            .delays
            .values()
            .map(|d| size_of::<Delay>() + text(&d.path))
            .sum();
        let arrays: usize = self
            .arrays
            .iter()
            .map(|a| size_of::<NodeArray>() + text(&a.path))
            .sum();
        params
            + inputs
            + outputs
            + states
            + values
            + delays
            + self.exprs.len() * size_of::<Expr>()
            + arrays
            + self
                .rates
                .iter()
                .map(|r| size_of::<Rate>() + text(&r.path))
                .sum::<usize>()
    }
}
