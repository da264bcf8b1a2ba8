//! AST to IR: name resolution, instantiation of nodes (inlining), typing and constant folding.
//!
//! Each circuit instance is lowered in two passes over its statements:
//! 1. *declare*: every name gets its IR entities (parameters, states, values, delays), so
//!    declaration order never matters; then the `node` declarations are instantiated, recursively.
//! 2. *define*: expressions are lowered: parameter defaults, initial values, `let`s, outputs,
//!    equations and wirings (a parent's wiring replaces the default of a child's input).
//!
//! Errors are collected, not returned early; an erroneous expression lowers to a poison constant
//! so that one mistake produces one diagnostic.

mod budget;
mod consts;
mod declare;
mod define;
mod events;
mod expr;
mod frame;
mod functions;
mod load;
mod noise;
mod ports;
mod rates;
mod replicate;
mod timed_delays;

use std::collections::BTreeMap;
use std::path::PathBuf;

use cranelift_entity::PrimaryMap;
use spinal_grammar::ast;
use spinal_grammar::{Code, Diagnostic, SourceId, Span};

use crate::ir::{self, ExprId, ExprKind, Ty, ValueId};
use crate::sources::Loader;
use consts::{PortUse, written};
use frame::{Frame, Sym};

/// `k` with `parent = k * node` for a whole `k` from 1 to 10^6, decided exactly on the decimal
/// forms of both steps; `Err(quotient)` otherwise (the rule of `E0316`).
pub fn substeps_of(parent: f64, node: f64) -> Result<u32, f64> {
    rates::substeps(parent, node)
}

/// Most entities (expressions, states, ...) one flattened circuit may have.
pub const MAX_ENTITIES: usize = 4_000_000;
/// Largest array, node array, delay line or loop range.
pub const MAX_ARRAY_LEN: i64 = 1_000_000;
/// Most cells of a 2-D `let` table (the product of its dimensions).
pub const MAX_TABLE_CELLS: usize = 1_000_000;

/// One parsed file and the files it imports.
pub struct ParsedFile {
    pub id: SourceId,
    pub path: PathBuf,
    pub ast: ast::File,
    /// Indices into the file list of the files this file imports.
    pub imports: Vec<usize>,
}

/// Lowers `root` (a circuit of `files[root_file]`) to IR.
pub fn lower(
    files: &[ParsedFile],
    root_file: usize,
    root: &ast::Circuit,
    loader: &mut dyn Loader,
) -> Result<ir::FlatCircuit, Vec<Diagnostic>> {
    lower_with(files, root_file, root, loader, true)
}

/// [`lower`]; with `replicate` false every instance of a node array is inlined on its own
/// (the reference the copies of `replicate` are tested against).
pub fn lower_with(
    files: &[ParsedFile],
    root_file: usize,
    root: &ast::Circuit,
    loader: &mut dyn Loader,
    replicate: bool,
) -> Result<ir::FlatCircuit, Vec<Diagnostic>> {
    let mut l = Lowerer {
        replicate,
        files,
        loader,
        ir: ir::FlatCircuit {
            name: root.name.name.clone(),
            docs: root.docs.clone(),
            integrator: ir::Integrator::Euler,
            params: PrimaryMap::new(),
            inputs: PrimaryMap::new(),
            outputs: PrimaryMap::new(),
            states: PrimaryMap::new(),
            values: PrimaryMap::new(),
            delays: PrimaryMap::new(),
            exprs: PrimaryMap::new(),
            n_phases: 1,
            arrays: Vec::new(),
            rates: Vec::new(),
        },
        diags: Vec::new(),
        stack: Vec::new(),
        instances: Vec::new(),
        too_big: false,
        rate_ctx: Vec::new(),
        valid_units: rustc_hash::FxHashSet::default(),
        calls: Vec::new(),
        resets: Vec::new(),
        noise_streams: 0,
        noise_seed: None,
    };
    // Parameter 0 is always `dt`, defaulting to 1 ms unless the root circuit says otherwise.
    let dt_default = l.push(ExprKind::Const(0.001), Ty::Num, root.span);
    l.ir.params.push(ir::Param {
        path: "dt".into(),
        default: dt_default,
        span: root.span,
        unit: None,
    });
    l.inline_instance(
        root_file,
        root,
        String::new(),
        BTreeMap::new(),
        rates::NodeSettings::default(),
        None,
    );
    if l.diags.is_empty()
        && let Some(d) = budget::check(&l.ir, root.span)
    {
        l.diags.push(d);
    }
    if l.diags.is_empty() {
        Ok(l.ir)
    } else {
        Err(l.diags)
    }
}

/// What a parent can see of a child instance: its ports and parameters.
pub(crate) struct InstanceInfo<'a> {
    pub circuit: &'a str,
    pub inputs: BTreeMap<&'a str, PortRef>,
    pub outputs: BTreeMap<&'a str, PortRef>,
    /// Span of the wiring that set each input element, to report double wiring.
    pub wired: rustc_hash::FxHashMap<(&'a str, usize), Span>,
}

/// One port of a child instance: a value, or one value per element of an array port.
#[derive(Clone)]
pub(crate) struct PortRef {
    pub len: Option<usize>,
    pub ids: Vec<ValueId>,
    pub ty: Ty,
}

pub(crate) struct Lowerer<'a> {
    files: &'a [ParsedFile],
    loader: &'a mut dyn Loader,
    pub ir: ir::FlatCircuit,
    diags: Vec<Diagnostic>,
    /// Instantiation chain, for recursion errors: (circuit name, span of the `node` declaration).
    stack: Vec<(String, Span)>,
    instances: Vec<InstanceInfo<'a>>,
    too_big: bool,
    /// The rate context of each instance being lowered, innermost last (see `rates`).
    rate_ctx: Vec<rates::RateCtx>,
    /// Unit texts already parsed and found valid (a node array repeats the same few).
    valid_units: rustc_hash::FxHashSet<String>,
    /// Copy the instances of a node array from the first one (`replicate`) when they match.
    replicate: bool,
    /// User functions being inlined, outermost first (for recursion errors).
    calls: Vec<&'a str>,
    /// Resets of the instance being defined (`on` blocks), attached after its pass 2.
    resets: Vec<PendingReset>,
    /// Noise calls lowered so far (each call's stream number) and the root's `noise_seed`.
    noise_streams: usize,
    noise_seed: Option<ir::ParamId>,
}

/// One assignment of an `on` block, waiting for the state's equation to be known.
pub(crate) struct PendingReset {
    pub state: ir::StateId,
    pub cond: ExprId,
    pub value: ExprId,
    pub span: Span,
    pub phase: u32,
}

/// A lowered expression with its type; `None` type marks a poisoned (already reported) result.
#[derive(Clone, Copy)]
pub(crate) struct Typed {
    pub id: ExprId,
    pub ty: Option<Ty>,
}

/// A parameter override given at a `node` declaration, lowered in the parent.
type Overrides<'a> = BTreeMap<&'a str, (Typed, Span)>;

impl<'a> Lowerer<'a> {
    pub(crate) fn error(&mut self, d: Diagnostic) {
        // Loop unrolling and array elements would repeat the same mistake once per element.
        if self.diags.iter().any(|x| {
            x.code == d.code && x.message == d.message && x.primary_span() == d.primary_span()
        }) {
            return;
        }
        if self.diags.len() < 500 {
            self.diags.push(d);
        }
    }

    /// Appends an expression, folding it to a constant when every operand is constant.
    pub(crate) fn push(&mut self, kind: ExprKind, ty: Ty, span: Span) -> ExprId {
        if self.ir.exprs.len() >= MAX_ENTITIES {
            if !self.too_big {
                self.too_big = true;
                self.error(Diagnostic::error(
                    Code::TooBig,
                    format!("the flattened circuit has more than {MAX_ENTITIES} expressions"),
                    span,
                ));
            }
            // Keep returning a valid id so that lowering can finish without indexing errors.
            if let Some((id, _)) = self.ir.exprs.iter().next() {
                return id;
            }
        }
        let kind = crate::fold::fold(&self.ir, kind);
        let is_static = match kind {
            ExprKind::Const(_) | ExprKind::Param(_) => true,
            ExprKind::Input(_)
            | ExprKind::State(_)
            | ExprKind::Value(_)
            | ExprKind::Time
            | ExprKind::DelayRead { .. } => false,
            _ => {
                let e = self.ir.exprs.push(ir::Expr {
                    kind,
                    ty,
                    span,
                    is_static: false,
                });
                let st = self.ir.operands(e).all(|o| self.ir.exprs[o].is_static);
                self.ir.exprs[e].is_static = st;
                return e;
            }
        };
        self.ir.exprs.push(ir::Expr {
            kind,
            ty,
            span,
            is_static,
        })
    }

    pub(crate) fn poison(&mut self, span: Span) -> Typed {
        Typed {
            id: self.push(ExprKind::Const(0.0), Ty::Num, span),
            ty: None,
        }
    }

    pub(super) fn budget_ok(&mut self, span: Span) -> bool {
        let n = self.ir.states.len()
            + self.ir.values.len()
            + self.ir.params.len()
            + self.ir.delays.len();
        if n > MAX_ENTITIES && !self.too_big {
            self.too_big = true;
            self.error(Diagnostic::error(
                Code::TooBig,
                format!("the flattened circuit has more than {MAX_ENTITIES} entities"),
                span,
            ));
        }
        !self.too_big
    }

    /// Finds a circuit visible from `file`: its own circuits first, then those of its imports.
    pub(super) fn find_circuit(
        &self,
        file: usize,
        name: &str,
    ) -> Option<(usize, &'a ast::Circuit)> {
        let files = self.files;
        if let Some(c) = files[file]
            .ast
            .circuits
            .iter()
            .find(|c| c.name.name == name)
        {
            return Some((file, c));
        }
        for &imp in &files[file].imports {
            if let Some(c) = files[imp].ast.circuits.iter().find(|c| c.name.name == name) {
                return Some((imp, c));
            }
        }
        None
    }

    pub(super) fn visible_circuits(&self, file: usize) -> Vec<String> {
        let mut v: Vec<String> = self.files[file]
            .ast
            .circuits
            .iter()
            .map(|c| c.name.name.clone())
            .collect();
        for &imp in &self.files[file].imports {
            v.extend(
                self.files[imp]
                    .ast
                    .circuits
                    .iter()
                    .map(|c| c.name.name.clone()),
            );
        }
        v
    }

    /// Lowers one instance of `circuit`; returns its index in `instances`.
    pub(super) fn inline_instance(
        &mut self,
        file: usize,
        circuit: &'a ast::Circuit,
        prefix: String,
        overrides: Overrides<'a>,
        settings: rates::NodeSettings,
        decl_span: Option<Span>,
    ) -> usize {
        let is_root = decl_span.is_none();
        let start = (self.ir.states.len() as u32, self.ir.delays.len() as u32);
        let mut fr = Frame::new(file, prefix, is_root);
        fr.runtime_params = overrides
            .iter()
            .filter(|(_, (t, _))| t.ty.is_some() && !self.ir.exprs[t.id].is_static)
            .map(|(n, _)| *n)
            .collect();
        self.stack.push((
            circuit.name.name.clone(),
            decl_span.unwrap_or(circuit.name.span),
        ));
        let info = self.instances.len();
        self.instances.push(InstanceInfo {
            circuit: circuit.name.name.as_str(),
            inputs: BTreeMap::new(),
            outputs: BTreeMap::new(),
            wired: rustc_hash::FxHashMap::default(),
        });

        let diags_before = self.diags.len();
        // Pass 1: declare every name, the file's own constants first.
        for stmt in &self.files[file].ast.consts {
            self.declare(&mut fr, stmt, info);
        }
        let mut nodes = Vec::new();
        for stmt in &circuit.body {
            match &stmt.kind {
                ast::StmtKind::Node { .. } => nodes.push(stmt),
                _ => self.declare(&mut fr, stmt, info),
            }
        }
        self.enter_rate(&fr, settings, decl_span.unwrap_or(circuit.name.span), start);
        self.resolve_timed_delays(&mut fr);
        // Overrides for parameters the child does not declare.
        let in_block = self.rate_ctx.last().is_some_and(|c| c.rate.is_some());
        for (name, (t, span)) in &overrides {
            let runtime = fr.runtime_params.contains(name);
            if runtime && in_block {
                self.error(
                    Diagnostic::error(
                        Code::NotStatic,
                        format!("parameter `{name}` of a node with its own `dt` or integrator is set from a run-time value"),
                        self.ir.exprs[t.id].span,
                    )
                    .with_label_text("changes during the run")
                    .with_hint("a sub-stepped node reads its parent through its inputs: make it an `input` of the node and wire it"),
                );
                continue;
            }
            let declared = match fr.syms.get(*name) {
                Some((Sym::Param { .. }, _)) => true,
                Some((Sym::Value { .. }, _)) => runtime,
                _ => false,
            };
            if !declared {
                let params = fr.names_where(|s| matches!(s, Sym::Param { .. }));
                let mut d = Diagnostic::error(
                    Code::UnknownParam,
                    format!("circuit `{}` has no parameter `{name}`", circuit.name.name),
                    *span,
                )
                .with_label_text("no such parameter");
                if let Some(h) = crate::suggest::hint(name, "parameters", &params) {
                    d = d.with_hint(h);
                }
                self.error(d);
            }
        }
        // Pass 1b: instantiate nodes (their overrides may use this instance's params and consts).
        for stmt in nodes {
            self.declare_node(&mut fr, stmt);
        }
        // Pass 2: define.
        for stmt in &circuit.body {
            self.define(&mut fr, stmt, &overrides, info, 0);
        }
        self.apply_resets();
        // A run-time parameter used where only constants may go: say where it comes from.
        if !fr.runtime_params.is_empty() {
            let names: Vec<String> = fr.runtime_params.iter().map(|n| format!("`{n}`")).collect();
            let hint = format!(
                "{} of `{}` {} set from a run-time value where the node is declared; a parameter used in an initial value, an ODE coefficient or a length must stay a constant there",
                names.join(", "),
                circuit.name.name,
                if names.len() == 1 { "is" } else { "are" }
            );
            for d in &mut self.diags[diags_before..] {
                if d.code == Code::NotStatic && !d.hints.contains(&hint) {
                    d.hints.push(hint.clone());
                }
            }
        }
        // Constants nobody referenced are still checked.
        for i in 0..fr.consts.len() {
            self.const_value(&mut fr, i);
        }
        // Unwired node inputs fall back to their defaults (set by the child); nothing to do.
        self.leave_rate(info);
        self.stack.pop();
        info
    }
}

/// The type of an un-annotated `let` or `state`, read from the shape of its expression:
/// comparisons, `and`/`or`/`not` and `true`/`false` are booleans, `if` takes its branches' type,
/// a name takes the type of what it names (if declared before). Anything else is a number; a
/// wrong guess surfaces as a type error whose hint says to annotate.
pub(super) fn infer_ty(fr: &Frame<'_>, mut e: &ast::Expr) -> Ty {
    use ast::BinaryOp as B;
    loop {
        return match &e.kind {
            ast::ExprKind::Bool(_) => Ty::Bool,
            ast::ExprKind::Unary {
                op: ast::UnaryOp::Not,
                ..
            } => Ty::Bool,
            ast::ExprKind::Binary {
                op: B::Eq | B::Ne | B::Lt | B::Le | B::Gt | B::Ge | B::And | B::Or,
                ..
            } => Ty::Bool,
            ast::ExprKind::Binary { .. } => Ty::Num,
            ast::ExprKind::Call { func, .. }
                if matches!(func.name.as_str(), "rising" | "falling" | "latch" | "pulse") =>
            {
                Ty::Bool
            }
            ast::ExprKind::If { then, .. } => {
                e = then;
                continue;
            }
            ast::ExprKind::Path(p) if p.segments.len() == 1 => {
                match fr.syms.get(p.segments[0].name.name.as_str()) {
                    Some((Sym::State { ty, .. }, _))
                    | Some((Sym::Value { ty, .. }, _))
                    | Some((Sym::RootInput { ty, .. }, _)) => *ty,
                    _ => Ty::Num,
                }
            }
            _ => Ty::Num,
        };
    }
}

pub(super) fn ty_of(t: Option<ast::Ty>) -> Ty {
    match t {
        Some(ast::Ty::Bool) => Ty::Bool,
        _ => Ty::Num,
    }
}

/// `[i][j]` suffix of element `flat` of a row-major array of `shape`.
pub(super) fn index_suffix(shape: &[usize], mut flat: usize) -> String {
    let mut idx = vec![0; shape.len()];
    for d in (0..shape.len()).rev() {
        idx[d] = flat % shape[d].max(1);
        flat /= shape[d].max(1);
    }
    idx.iter().map(|i| format!("[{i}]")).collect()
}

pub(crate) fn type_error(span: Span, want: Ty, got: Ty, what: &str) -> Diagnostic {
    if what == "the definition" || what == "the initial value" {
        let annot = if got == Ty::Bool { "bool" } else { "num" };
        return Diagnostic::error(
            Code::TypeMismatch,
            format!(
                "{what} is a {}, but the declaration is a {}",
                got.name(),
                want.name()
            ),
            span,
        )
        .with_label_text(format!("this is a {}", got.name()))
        .with_hint(format!("annotate the declaration with `: {annot}`"));
    }
    let hint = match (want, got) {
        (Ty::Num, Ty::Bool) => "turn a condition into a number with `if c then 1 else 0`",
        (Ty::Bool, Ty::Num) => "compare the number to get a condition, e.g. `x > 0`",
        _ => "",
    };
    let mut d = Diagnostic::error(
        Code::TypeMismatch,
        format!("{what} must be a {}, found a {}", want.name(), got.name()),
        span,
    )
    .with_label_text(format!("this is a {}", got.name()));
    if !hint.is_empty() {
        d = d.with_hint(hint);
    }
    d
}

pub(super) fn not_static(span: Span, what: &str) -> Diagnostic {
    Diagnostic::error(
        Code::NotStatic,
        format!("{what} must be built from constants and parameters"),
        span,
    )
    .with_label_text("depends on a run-time signal")
    .with_hint("states, inputs, `let`s and `t` change during a run; parameters do not")
}
