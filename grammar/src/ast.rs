//! The syntax tree of a `.circuit` file. Every node carries a byte [`Span`]; no pest types appear here.

use crate::span::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct File {
    pub imports: Vec<Import>,
    /// File-level `const` declarations (`StmtKind::Const`): seen by every circuit and test of
    /// the file, not by files that import it.
    pub consts: Vec<Stmt>,
    pub functions: Vec<Function>,
    pub circuits: Vec<Circuit>,
    pub tests: Vec<Test>,
}

/// `fn name(a, b) = expr`: a pure function, inlined at every call. Its body sees its arguments,
/// the file-level constants of its file, other functions and the built-ins.
#[derive(Clone, Debug, PartialEq)]
pub struct Function {
    pub docs: Vec<String>,
    pub name: Ident,
    pub params: Vec<Ident>,
    pub body: Expr,
    pub span: Span,
}

/// `test name { ... }`: a scenario. `body` is a circuit body (the harness); `settings` say how
/// to run it and what to check.
#[derive(Clone, Debug, PartialEq)]
pub struct Test {
    pub docs: Vec<String>,
    pub name: Ident,
    pub body: Vec<Stmt>,
    pub settings: Vec<TestSetting>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // a handful per test block; boxing would only add noise
pub enum TestSetting {
    Steps(Expr),
    /// `expect measure(signal[, signal2]) [from step] in lo..hi`
    Expect {
        measure: Ident,
        /// `first(rising(c))`: the event (`rising`, `falling`) whose first step is measured.
        event: Option<Ident>,
        signals: Vec<Ident>,
        /// The window: steps `from..=to` (`at s` is `from s to s`).
        from: Option<Expr>,
        to: Option<Expr>,
        at: Option<Expr>,
        /// `in lo..hi`, each bound with an optional unit (`s`, `ms`, `Hz`); `None` with
        /// `equals`.
        range: Option<Range>,
        range_units: [Option<Ident>; 2],
        /// `== other within tolerance`
        equals: Option<ExpectEquals>,
        span: Span,
    },
    /// `snapshot every k` (`None`: `snapshot none`)
    Snapshot(Option<Expr>, Span),
    Tolerance {
        kind: Ident,
        value: Expr,
    },
    Inputs {
        path: String,
        span: Span,
    },
}

/// `== period(b) within 1%` or `≈ 0.25 within 0.02`: a measure compared with another measure
/// of the same kind (`other`) or with a value (`value`, with an optional unit).
#[derive(Clone, Debug, PartialEq)]
pub struct ExpectEquals {
    pub other: Option<(Ident, Vec<Ident>)>,
    pub value: Option<(Expr, Option<Ident>)>,
    pub within: Expr,
    /// `within 1%`: relative to the right-hand side
    pub percent: bool,
    pub span: Span,
}

/// `import "relative/path.circuit"`: brings every circuit of that file into scope.
#[derive(Clone, Debug, PartialEq)]
pub struct Import {
    pub docs: Vec<String>,
    pub path: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Circuit {
    pub docs: Vec<String>,
    pub name: Ident,
    pub body: Vec<Stmt>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    pub docs: Vec<String>,
    pub kind: StmtKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Num,
    Bool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum StmtKind {
    /// `param name[d0][d1] = init`
    Param {
        name: Ident,
        dims: Vec<Expr>,
        init: ParamInit,
        /// `{ unit "s" }`
        meta: Vec<MetaItem>,
    },
    Const {
        name: Ident,
        value: Expr,
    },
    /// `input name: ty = default { attributes }`; `input name[N] ...` / `input name[i in 0..N]
    /// ...` declares N ports `name[0]`..`name[N-1]` sharing the attributes.
    Input {
        name: Ident,
        index: Option<IndexDim>,
        ty: Option<Ty>,
        default: Option<Expr>,
        meta: Vec<MetaItem>,
    },
    /// `output name = value { attributes }`; with `[N]` or `[i in 0..N]`, N ports.
    Output {
        name: Ident,
        index: Option<IndexDim>,
        value: Expr,
        meta: Vec<MetaItem>,
    },
    State {
        name: Ident,
        index: Option<IndexDim>,
        ty: Option<Ty>,
        init: Expr,
        meta: Vec<MetaItem>,
    },
    Let {
        name: Ident,
        index: Option<IndexDim>,
        /// The second dimension of a 2-D `let` (`let c[i in 0..6][j in 0..6] = ...`).
        cols: Option<Box<IndexDim>>,
        ty: Option<Ty>,
        value: Expr,
        meta: Vec<MetaItem>,
    },
    Node {
        name: Ident,
        index: Option<IndexDim>,
        circuit: Ident,
        args: Vec<Arg>,
        /// `{ dt = ..., integrator = ... }` after the overrides (empty when absent).
        settings: Vec<NodeSetting>,
    },
    Delay {
        name: Ident,
        len: Expr,
        /// `delay h[20 ms]`: the length is a duration in this unit, not a number of steps.
        len_unit: Option<TimeUnit>,
        source: Expr,
        init: Option<Expr>,
    },
    /// `enum Name { A, B, C }`: `Name.A` is 0, `Name.B` is 1, ...
    Enum {
        name: Ident,
        variants: Vec<Ident>,
    },
    Dt(Expr),
    Integrator(Ident),
    For {
        var: Ident,
        range: Range,
        body: Vec<Stmt>,
    },
    /// A later phase of the step: it sees the values committed by earlier phases.
    Then(Vec<Stmt>),
    /// `if cond { ... } else { ... }` with `cond` known at compile time: only the chosen
    /// block's equations and wirings exist.
    If {
        cond: Expr,
        then: Vec<Stmt>,
        else_: Vec<Stmt>,
    },
    /// `on cond { x = value ... }`: while `cond` holds at the start of a step, each named state
    /// is set to its value instead of following its equation. The body holds only assignments
    /// (`Wire` statements; lowering says so otherwise).
    On {
        cond: Expr,
        body: Vec<Stmt>,
    },
    /// `coef * d(target)/dt = rhs`
    Ode {
        coef: Option<Expr>,
        target: Path,
        rhs: Expr,
    },
    /// `target(t+1) = rhs`
    Next {
        target: Path,
        rhs: Expr,
    },
    /// `node.port = value`
    Wire {
        target: Path,
        value: Expr,
    },
}

/// One port attribute: `unit "rad"`, `range -1..1`, `mode effort`, `stale 0.05`.
#[derive(Clone, Debug, PartialEq)]
pub struct MetaItem {
    pub key: Ident,
    pub value: MetaValue,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum MetaValue {
    Str(String),
    Range(Range),
    Expr(Expr),
}

/// `[N]` or `[i in 0..N]` after an array declaration.
#[derive(Clone, Debug, PartialEq)]
pub enum IndexDim {
    Size(Expr),
    Named { var: Ident, range: Range },
}

/// A setting given at a node's instantiation: `{ dt = 0.0005, integrator = rk4 }`.
#[derive(Clone, Debug, PartialEq)]
pub enum NodeSetting {
    Dt { value: Expr, span: Span },
    Integrator { name: Ident, span: Span },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub name: Ident,
    pub value: Expr,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ParamInit {
    Expr(Expr),
    Array(ArrayLit),
    Load { path: String, span: Span },
}

#[derive(Clone, Debug, PartialEq)]
pub struct ArrayLit {
    pub elems: Vec<ArrayElem>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ArrayElem {
    Array(ArrayLit),
    Expr(Expr),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    pub start: Expr,
    pub end: Expr,
    pub span: Span,
}

/// `a[1].b[i][j]`: segments separated by dots, each with zero or more indices.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    pub segments: Vec<Segment>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub name: Ident,
    pub indices: Vec<Expr>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Number(f64),
    Bool(bool),
    Path(Path),
    Call {
        func: Ident,
        args: Vec<Expr>,
    },
    /// `sum(var in range: body)`, unrolled left to right at lowering.
    Sum {
        var: Ident,
        range: Box<Range>,
        body: Box<Expr>,
    },
    Unary {
        op: UnaryOp,
        operand: Box<Expr>,
    },
    Binary {
        op: BinaryOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    If {
        cond: Box<Expr>,
        then: Box<Expr>,
        else_: Box<Expr>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnaryOp {
    Neg,
    Not,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Rem,
    Pow,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    And,
    Or,
}

impl BinaryOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Rem => "%",
            BinaryOp::Pow => "^",
            BinaryOp::Eq => "==",
            BinaryOp::Ne => "!=",
            BinaryOp::Lt => "<",
            BinaryOp::Le => "<=",
            BinaryOp::Gt => ">",
            BinaryOp::Ge => ">=",
            BinaryOp::And => "and",
            BinaryOp::Or => "or",
        }
    }
}

impl Path {
    /// The path as written, indices shown as `[..]` (for messages).
    pub fn display(&self) -> String {
        let mut s = String::new();
        for (i, seg) in self.segments.iter().enumerate() {
            if i > 0 {
                s.push('.');
            }
            s.push_str(&seg.name.name);
            for _ in &seg.indices {
                s.push_str("[..]");
            }
        }
        s
    }
}

/// The unit of a delay length given in time (`delay h[20 ms] = x`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeUnit {
    S,
    Ms,
}

impl TimeUnit {
    /// Seconds per unit.
    pub fn seconds(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e-3,
        }
    }

    /// As written: `s`, `ms`.
    pub fn name(self) -> &'static str {
        match self {
            TimeUnit::S => "s",
            TimeUnit::Ms => "ms",
        }
    }
}
