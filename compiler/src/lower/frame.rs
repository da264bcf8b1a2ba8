//! The scope of one circuit instance during lowering.

use std::rc::Rc;

use rustc_hash::FxHashMap;

use spinal_grammar::{Span, ast};

use crate::ir::{DelayId, InputId, ParamId, StateId, Ty, ValueId};

/// What a name in a circuit body refers to.
#[derive(Clone, Debug)]
pub(crate) enum Sym {
    /// A (possibly multi-dimensional) parameter array; `shape` is empty for a scalar.
    Param {
        shape: Rc<[usize]>,
        ids: Rc<[ParamId]>,
    },
    /// Index into `Frame::consts`.
    Const(usize),
    /// A root input, or an array of root inputs (`len` is `Some`), one IR input per element.
    RootInput {
        len: Option<usize>,
        ids: Rc<[InputId]>,
        ty: Ty,
    },
    State {
        len: Option<usize>,
        ids: Rc<[StateId]>,
        ty: Ty,
    },
    /// A `let` (array when `len` is `Some`), a node input seen from inside, or an output.
    Value {
        len: Option<usize>,
        ids: Rc<[ValueId]>,
        ty: Ty,
        is_let: bool,
    },
    /// Child instances (indices into `Lowerer::instances`). Shared, so that looking a node
    /// array up (a clone of its symbol) does not copy its instance list.
    Node {
        len: Option<usize>,
        insts: Rc<[usize]>,
    },
    Delay(DelayId),
    /// Variant names; `E.V` is the index of `V`.
    Enum(Rc<[String]>),
    /// An argument of the function being inlined: the caller's lowered expression.
    Arg {
        id: crate::ir::ExprId,
        ty: Ty,
    },
    /// A 2-D `let`: `rows * cols` values, row-major (`c[i][j]` is `ids[i * cols + j]`).
    Grid {
        rows: usize,
        cols: usize,
        ids: Rc<[ValueId]>,
        ty: Ty,
    },
}

impl Sym {
    pub fn describe(&self) -> &'static str {
        match self {
            Sym::Param { .. } => "a parameter",
            Sym::Const(_) => "a constant",
            Sym::RootInput { .. } => "an input",
            Sym::State { .. } => "a state",
            Sym::Value { is_let: true, .. } => "a `let` definition",
            Sym::Value { .. } => "an input or output",
            Sym::Node { .. } => "a node",
            Sym::Delay(_) => "a delay line",
            Sym::Enum(_) => "an enum",
            Sym::Arg { .. } => "a function argument",
            Sym::Grid { .. } => "a `let` table",
        }
    }
}

pub(crate) enum ConstState {
    Pending,
    Busy,
    Done(f64, Ty),
    Failed,
}

pub(crate) struct ConstEntry<'a> {
    pub name: String,
    pub expr: &'a ast::Expr,
    pub state: ConstState,
}

pub(crate) struct Frame<'a> {
    /// Index of the file that defines the circuit (for circuit lookup and `load` paths).
    pub file: usize,
    /// Path prefix of every entity of this instance, e.g. `legs[2].`.
    pub prefix: String,
    pub is_root: bool,
    pub syms: FxHashMap<&'a str, (Sym, Span)>,
    pub consts: Vec<ConstEntry<'a>>,
    /// Loop and array-index variables in scope, innermost last.
    pub loops: Vec<(&'a str, f64)>,
    pub in_loop: u32,
    /// Number of `then` blocks seen so far.
    pub phase_count: u32,
    /// The circuit's own `dt = ...` / `integrator = ...` lines (a node's; see `rates`).
    pub own_dt: Option<(f64, Span)>,
    pub own_integrator: Option<(crate::ir::Integrator, Span)>,
    /// Inside a user function's body: its name (the body sees only its arguments, the file's
    /// constants, functions and built-ins).
    pub function: Option<&'a str>,
    /// Parameters this instance's declaration sets from run-time values (`node osc =
    /// Hopf(omega = 2 * pi * f_in)`): declared as values, not parameters.
    pub runtime_params: Vec<&'a str>,
    /// Delay lines whose length is a duration (`delay h[20 ms]`): (line, seconds, length's
    /// span), converted to steps once the instance's `dt` is known.
    pub timed_delays: Vec<(crate::ir::DelayId, f64, Span)>,
}

impl<'a> Frame<'a> {
    pub fn new(file: usize, prefix: String, is_root: bool) -> Frame<'a> {
        Frame {
            file,
            prefix,
            is_root,
            syms: FxHashMap::default(),
            consts: Vec::new(),
            loops: Vec::new(),
            in_loop: 0,
            phase_count: 0,
            own_dt: None,
            own_integrator: None,
            function: None,
            runtime_params: Vec::new(),
            timed_delays: Vec::new(),
        }
    }

    /// The symbol the declaration of `name` made (not an earlier one of the same name).
    pub fn own(&self, name: &ast::Ident) -> Option<Sym> {
        self.syms
            .get(name.name.as_str())
            .filter(|(_, s)| *s == name.span)
            .map(|s| s.0.clone())
    }

    pub fn loop_var(&self, name: &str) -> Option<f64> {
        self.loops
            .iter()
            .rev()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }

    /// `prefix` + `name` (+ `[i]`), built without the formatting machinery.
    pub fn path(&self, name: &str, index: Option<usize>) -> String {
        let mut s = String::with_capacity(self.prefix.len() + name.len() + 8);
        s.push_str(&self.prefix);
        s.push_str(name);
        if let Some(i) = index {
            s.push('[');
            s.push_str(&itoa(i));
            s.push(']');
        }
        s
    }

    pub fn names_where(&self, pred: impl Fn(&Sym) -> bool) -> Vec<String> {
        self.syms
            .iter()
            .filter(|(_, (s, _))| pred(s))
            .map(|(n, _)| n.to_string())
            .collect()
    }

    /// Every name visible in expressions, for "did you mean" hints.
    pub fn all_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.syms.keys().map(|k| k.to_string()).collect();
        v.extend(self.loops.iter().map(|(n, _)| n.to_string()));
        let builtins: &[&str] = if self.function.is_some() {
            &["dt", "pi"]
        } else {
            &["t", "dt", "pi"]
        };
        v.extend(builtins.iter().map(|s| s.to_string()));
        v
    }
}

fn itoa(mut i: usize) -> String {
    if i == 0 {
        return "0".into();
    }
    let mut b = Vec::with_capacity(8);
    while i > 0 {
        b.push(b'0' + (i % 10) as u8);
        i /= 10;
    }
    b.reverse();
    String::from_utf8(b).unwrap_or_default()
}
