//! The portable C artefact (`spinal build --target c`, and `sources/` of an FMU): the
//! interpreter's register programs (`interp::Code`) spelt out as C99, one statement per
//! instruction, in the interpreter's order, behind the same header and ABI as the object of
//! `spinal build` (`export::header`; no hoisted values, no scratch slots).
//!
//! The numerical contract is the interpreter's: IEEE double operations one at a time (each a
//! statement or a single operation inside one, so no compiler may fuse two), floating-point
//! contraction turned off by pragma for GCC, Clang and MSVC, a build with `-ffast-math` or with
//! excess precision (`FLT_EVAL_METHOD` other than 0) refused by `#error`; `sqrt`, `fabs`,
//! `floor` and `ceil` are exact in IEEE arithmetic, and the other math functions are the
//! `spinal_*` of `spinal_math.c`. So a circuit without math functions matches the interpreter
//! bit for bit on any conforming compiler, and one with them differs only where the C library's
//! libm does (as the object does).

use std::fmt::Write as _;

use cranelift_entity::EntityRef;

use crate::check::Checked;
use crate::interp::{Code, Instr, Ode, Op, PhaseProgram};
use crate::ir::{BinaryOp, ExprId, ExprKind, FlatCircuit, Func, Integrator, UnaryOp};
use crate::layout::{Layout, TICK_SLOT};

use super::c_names::{comment, double};

/// `NAME.c` for the header `NAME.h` (`header::Form::PortableC`).
pub fn c_source(checked: &Checked, layout: &Layout, prefix: &str, source: &str) -> String {
    let code = Code::new(checked, layout);
    let ir = checked.ir();
    let mut w = Writer {
        ir,
        s: String::new(),
        assigned: Vec::new(),
        twins: code.out_delays.iter().map(|&(h, _, _)| h).collect(),
        twins_one_back: false,
    };
    let p = prefix;
    let _ = write!(
        w.s,
        "/* {p}.c: circuit {name} of {source} as portable C (C99), by spinal {ver}.
 * Generated; do not edit. Rebuild with `spinal build {source} --target c`.
 * The interpreter's programs, one operation per statement in its order: the step matches
 * `spinal run --backend interp` bit for bit, except the results of the math functions of
 * spinal_math.c, which come from the C library's libm. {p}.h documents the functions. */
#include <float.h>
#include <math.h>
#include <stddef.h>

#include \"{p}.h\"

#if defined(__FAST_MATH__) || defined(_M_FP_FAST)
#error \"compile {p}.c without -ffast-math (MSVC: /fp:fast): it changes the results\"
#endif
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0 && FLT_EVAL_METHOD != -1
#error \"{p}.c needs double arithmetic without excess precision (FLT_EVAL_METHOD 0: SSE2 on x86)\"
#endif
/* No fused multiply-add: every product is rounded before it is added, as in the interpreter. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize(\"fp-contract=off\")
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

{HELPERS}",
        name = comment(&ir.name),
        source = comment(source),
        ver = env!("CARGO_PKG_VERSION"),
    );
    w.prepare(checked, p);
    w.init(layout, p);
    w.step(&code, layout, p);
    w.outputs_only(&code, p);
    run_many(&mut w.s, p, layout.n_state, layout.outputs.len());
    w.s
}

/// `{p}_run`: the object's many-steps entry (`codegen::run`) in C: `{p}_step` per row, every
/// step's states and outputs added up, and 1 when the sum is not finite.
fn run_many(s: &mut String, p: &str, n_state: usize, n_out: usize) {
    // No loop over zero slots (`j < 0u` is a warning under -Wextra).
    let states = if n_state > 0 {
        format!(
            "        for (j = 0; j < {n_state}u; j++) {{\n            acc += s->slot[j];\n        }}\n"
        )
    } else {
        String::new()
    };
    let (row, outputs) = if n_out > 0 {
        (
            format!("double *row = trace + k * {n_out}u;"),
            format!(
                "        for (j = 0; j < {n_out}u; j++) {{\n            acc += row[j];\n        }}\n"
            ),
        )
    } else {
        ("double *row = trace;".to_string(), String::new())
    };
    let _ = write!(
        s,
        "
/* `steps` steps (see {p}.h); the sum of every step's states and outputs is finite exactly when
 * they all were, unless finite values overflow it. */
uint32_t {p}_run({p}_state *s, const double *in, size_t in_stride, double *trace, const {p}_params *p, size_t steps) {{
    double acc = 0.0;
    size_t k, j;
    (void)j;
    for (k = 0; k < steps; k++) {{
        {row}
        /* No arithmetic on a null `in` (a circuit without inputs may be given none). */
        const double *ik = in_stride != 0 ? in + k * in_stride : in;
        {p}_step(s, ik, row, p);
{states}{outputs}    }}
    return (acc - acc == 0.0) ? 0u : 1u;
}}
"
    );
}

const HELPERS: &str = "/* The math functions of spinal_math.c. */
double spinal_tanh(double x);
double spinal_exp(double x);
double spinal_log(double x);
double spinal_sin(double x);
double spinal_cos(double x);
double spinal_sigmoid(double x);
double spinal_round(double x);
double spinal_pow(double x, double y);
double spinal_sinh(double x);
double spinal_cosh(double x);
double spinal_atan2(double y, double x);
double spinal_sign(double x);
double spinal_fmod(double a, double b);
double spinal_gauss(double stream, double key);

/* spinal_runtime::math's selects: NaN in `a` yields `b`. */
static inline double sp_max(double a, double b) { return a > b ? a : b; }
static inline double sp_min(double a, double b) { return a < b ? a : b; }

/* A delay-line read `k` steps back: floor(k) clamped to 0..=len, NaN reads 0 (the value now). */
static inline double sp_delay(const double *st, size_t head, size_t len, double k, double now) {
    size_t back;
    size_t h;
    if (!(k >= 1.0)) {
        return now;
    }
    back = k >= (double)len ? len : (size_t)k;
    h = (size_t)st[head];
    return st[head + 1 + (h + len - back) % len];
}
";

struct Writer<'a> {
    ir: &'a FlatCircuit,
    s: String,
    /// Registers a statement of the function being written assigns.
    assigned: Vec<bool>,
    /// Head slots of the outputs' event twins.
    twins: Vec<u32>,
    /// In `NAME_outputs`: the twins have shifted already, so they are read one step further
    /// back (as the object's `outputs` entry reads them).
    twins_one_back: bool,
}

impl Writer<'_> {
    fn line(&mut self, indent: usize, text: &str) {
        for _ in 0..indent {
            self.s.push_str("    ");
        }
        self.s.push_str(text);
        self.s.push('\n');
    }

    /// A register as an operand: a constant's literal, an assigned register's variable, or 0
    /// (a value without a definition, which the interpreter never writes).
    fn reg(&self, r: u32) -> String {
        match self.ir.exprs[ExprId::new(r as usize)].kind {
            ExprKind::Const(v) => double(v),
            _ if self.assigned.get(r as usize).copied().unwrap_or(false) => format!("r{r}"),
            _ => "0.0".into(),
        }
    }

    /// Declares the registers `programs` assign (at the top of a function).
    fn declare<'p>(&mut self, programs: impl Iterator<Item = &'p [Instr]>) {
        self.assigned = vec![false; self.ir.exprs.len()];
        for prog in programs {
            for ins in prog {
                self.assigned[ins.dst as usize] = true;
            }
        }
        let names: Vec<String> = (0..self.assigned.len())
            .filter(|&r| self.assigned[r])
            .map(|r| format!("r{r}"))
            .collect();
        for chunk in names.chunks(12) {
            self.line(1, &format!("double {};", chunk.join(", ")));
        }
    }

    fn op(&self, op: &Op) -> String {
        let r = |x: u32| self.reg(x);
        match *op {
            Op::State(s) => format!("st[{s}]"),
            Op::Input(i) => format!("in[{i}]"),
            Op::Param(p) => format!("pv[{p}]"),
            Op::Held(h) => format!("held[{h}]"),
            Op::Time => "time".into(),
            Op::Delay {
                head,
                len,
                index,
                source,
            } => {
                // A constant position of at least one never reads the source.
                let now = match self.ir.exprs[ExprId::new(index as usize)].kind {
                    ExprKind::Const(k) if k >= 1.0 => "0.0".to_string(),
                    _ => r(source),
                };
                let k = if self.twins_one_back && self.twins.contains(&head) {
                    format!("{} + 1.0", r(index))
                } else {
                    r(index)
                };
                format!("sp_delay(st, {head}u, {len}u, {k}, {now})")
            }
            Op::Unary(UnaryOp::Neg, a) => format!("-{}", r(a)),
            Op::Unary(UnaryOp::Not, a) => format!("({} != 0.0 ? 0.0 : 1.0)", r(a)),
            Op::Binary(op, a, b) => binary(op, &r(a), &r(b)),
            Op::Call1(f, a) => call1(f, &r(a)),
            Op::Call2(f, a, b) => call2(f, &r(a), &r(b)),
            Op::Clamp(x, lo, hi) => format!("sp_min(sp_max({}, {}), {})", r(x), r(lo), r(hi)),
            Op::Select(c, a, b) => format!("({} != 0.0 ? {} : {})", r(c), r(a), r(b)),
        }
    }

    fn program(&mut self, indent: usize, code: &[Instr]) {
        for ins in code {
            let text = format!("r{} = {};", ins.dst, self.op(&ins.op));
            self.line(indent, &text);
        }
    }

    /// A static expression (constants and parameters; `params::eval_static`'s order) as
    /// statements into `t<id>` temporaries; returns the operand that holds its value.
    fn static_expr(&mut self, indent: usize, root: ExprId) -> String {
        let ir = self.ir;
        match ir.exprs[root].kind {
            ExprKind::Const(v) => return double(v),
            ExprKind::Param(p) => return format!("pv[{}]", p.index()),
            _ => {}
        }
        let nodes = crate::params::static_order(ir, root);
        let t = |x: ExprId| match ir.exprs[x].kind {
            ExprKind::Const(v) => double(v),
            ExprKind::Param(p) => format!("pv[{}]", p.index()),
            _ => format!("t{}", x.index()),
        };
        for &e in &nodes {
            let value = match ir.exprs[e].kind {
                ExprKind::Const(_) | ExprKind::Param(_) => continue,
                ExprKind::Unary {
                    op: UnaryOp::Neg,
                    arg,
                } => format!("-{}", t(arg)),
                ExprKind::Unary {
                    op: UnaryOp::Not,
                    arg,
                } => format!("({} != 0.0 ? 0.0 : 1.0)", t(arg)),
                ExprKind::Binary { op, lhs, rhs } => binary(op, &t(lhs), &t(rhs)),
                ExprKind::Call1 { func, arg } => call1(func, &t(arg)),
                ExprKind::Call2 { func, a, b } => call2(func, &t(a), &t(b)),
                ExprKind::Clamp { x, lo, hi } => {
                    format!("sp_min(sp_max({}, {}), {})", t(x), t(lo), t(hi))
                }
                ExprKind::Select { cond, then, else_ } => {
                    format!("({} != 0.0 ? {} : {})", t(cond), t(then), t(else_))
                }
                // Not static (check rules these out); the static evaluator gives NaN.
                ExprKind::Input(_)
                | ExprKind::State(_)
                | ExprKind::Value(_)
                | ExprKind::Time
                | ExprKind::DelayRead { .. } => "NAN".to_string(),
            };
            let text = format!("const double t{} = {value};", e.index());
            self.line(indent, &text);
        }
        t(root)
    }

    fn prepare(&mut self, checked: &Checked, p: &str) {
        let ir = self.ir;
        let _ = write!(
            self.s,
            "\n/* Every parameter not pinned gets its default, in dependency order. */\nvoid {p}_prepare({p}_params *p) {{\n    double *pv = p->value;\n"
        );
        for &param in &checked.param_order {
            let k = param.index();
            self.line(1, &format!("if (!p->pinned[{k}]) {{"));
            let v = self.static_expr(2, ir.params[param].default);
            self.line(2, &format!("pv[{k}] = {v};"));
            self.line(1, "}");
        }
        self.s.push_str("}\n");
    }

    fn init(&mut self, layout: &Layout, p: &str) {
        let ir = self.ir;
        let _ = write!(
            self.s,
            "\n/* The initial state: every state at its initial value, every delay line full of its own. */\nvoid {p}_init({p}_state *s, const {p}_params *p) {{\n    double *st = s->slot;\n    const double *pv = p->value;\n    size_t k;\n    (void)pv;\n    for (k = 0; k < {n}u; k++) {{\n        st[k] = 0.0;\n    }}\n",
            n = layout.n_state,
        );
        for (s, st) in ir.states.iter() {
            self.line(1, "{");
            let v = self.static_expr(2, st.init);
            self.line(2, &format!("st[{}] = {v};", layout.state_slot[s]));
            self.line(1, "}");
        }
        for (d, dl) in ir.delays.iter() {
            let head = layout.delay_head[d];
            self.line(1, "{");
            let v = self.static_expr(2, dl.init);
            self.line(2, &format!("st[{head}] = 0.0;"));
            self.line(
                2,
                &format!(
                    "for (k = 0; k < {}u; k++) {{\n            st[{}u + k] = {v};\n        }}",
                    dl.len,
                    head + 1
                ),
            );
            self.line(1, "}");
        }
        self.s.push_str("}\n");
    }

    fn step(&mut self, code: &Code, layout: &Layout, p: &str) {
        assert!(
            layout.probes.is_empty(),
            "an artefact's layout has no probes"
        );
        let n_samples =
            code.delays.len() + code.rates.iter().map(|r| r.delays.len()).sum::<usize>();
        let _ = write!(
            self.s,
            "\n/* One step of dt = p->value[0] seconds (interp::Interp::step). */\nvoid {p}_step({p}_state *s, const double *in, double *out, const {p}_params *p) {{\n    double *st = s->slot;\n    const double *pv = p->value;\n    const double dt = pv[0];\n    const double tick = st[{TICK_SLOT}];\n    double time = tick * dt;\n    double smp[{}];\n    double held[{}];\n",
            n_samples.max(1),
            code.held_src.len().max(1),
        );
        let programs = code
            .phases
            .iter()
            .chain(code.rates.iter().flat_map(|r| r.phases.iter()))
            .flat_map(|ph| [&ph.eval[..], &ph.deriv[..]])
            .chain(std::iter::once(&code.outputs[..]));
        self.declare(programs);
        self.line(1, "(void)in;\n    (void)smp;\n    (void)held;");
        let root = self.ir.integrator;
        for (q, phase) in code.phases.iter().enumerate() {
            self.line(1, &format!("/* phase {q} */"));
            let (dl, hold): (&[(u32, u32, u32)], &[u32]) = if q == 0 {
                (&code.delays, &code.held_src)
            } else {
                (&[], &[])
            };
            self.phase(1, phase, root, "dt", dl, 0, hold);
            if q == 0 {
                for (ri, r) in code.rates.iter().enumerate() {
                    self.line(
                        1,
                        &format!("/* sub-stepped block {ri}: {} inner steps */", r.substeps),
                    );
                    self.line(1, "{");
                    self.line(2, &format!("const double rdt = pv[{}];", r.dt));
                    self.line(2, "int j;");
                    self.line(2, &format!("for (j = 0; j < {}; j++) {{", r.substeps));
                    self.line(
                        3,
                        &format!(
                            "time = (tick * {} + (double)j) * rdt;",
                            double(f64::from(r.substeps))
                        ),
                    );
                    for (k, ph) in r.phases.iter().enumerate() {
                        let dl: &[(u32, u32, u32)] = if k == 0 { &r.delays } else { &[] };
                        self.phase(3, ph, r.integrator, "rdt", dl, r.samples, &[]);
                    }
                    self.shift(3, &r.delays, r.samples);
                    self.line(2, "}");
                    self.line(1, "}");
                }
                if !code.rates.is_empty() {
                    self.line(1, "time = tick * dt;");
                }
            }
        }
        self.shift(1, &code.delays, 0);
        self.line(1, &format!("st[{TICK_SLOT}] += 1.0;"));
        self.line(1, &format!("time = st[{TICK_SLOT}] * dt;"));
        self.line(1, "(void)time;");
        self.line(1, "/* outputs */");
        self.program(1, &code.outputs);
        for (k, &r) in code.output_regs.iter().enumerate() {
            let text = format!("out[{k}] = {};", self.reg(r));
            self.line(1, &text);
        }
        for &(head, len, src) in &code.out_delays {
            let text = format!(
                "{{\n        size_t h = (size_t)st[{head}];\n        st[{head}u + 1u + h] = {};\n        st[{head}] = (double)((h + 1u) % {len}u);\n    }}",
                self.reg(src)
            );
            self.line(1, &text);
        }
        self.s.push_str("}\n");
    }

    /// `Interp::run_phase`: evaluate, sample, hold, compute the updates, integrate, commit.
    #[allow(clippy::too_many_arguments)]
    fn phase(
        &mut self,
        ind: usize,
        phase: &PhaseProgram,
        integrator: Integrator,
        dt: &str,
        delays: &[(u32, u32, u32)],
        at: usize,
        hold: &[u32],
    ) {
        self.program(ind, &phase.eval);
        for (i, &(_, _, src)) in delays.iter().enumerate() {
            let text = format!("smp[{}] = {};", at + i, self.reg(src));
            self.line(ind, &text);
        }
        for (h, &src) in hold.iter().enumerate() {
            let text = format!("held[{h}] = {};", self.reg(src));
            self.line(ind, &text);
        }
        if phase.discrete.is_empty() && phase.odes.is_empty() {
            return;
        }
        self.line(ind, "{");
        let i2 = ind + 1;
        let mut pending: Vec<(u32, String)> = Vec::new();
        for &(slot, reg) in &phase.discrete {
            let n = format!("n{}", pending.len());
            let text = format!("const double {n} = {};", self.reg(reg));
            self.line(i2, &text);
            pending.push((slot, n));
        }
        let deriv = |w: &Self, o: &Ode| match o.coef {
            Some(c) => format!("{} / {}", w.reg(o.rhs), w.reg(c)),
            None => w.reg(o.rhs),
        };
        match integrator {
            Integrator::Euler => {
                for o in &phase.odes {
                    let x = format!("st[{}]", o.slot);
                    let r = self.reg(o.rhs);
                    let new = match o.coef {
                        Some(c) => format!("{x} + ({dt} / {}) * {r}", self.reg(c)),
                        None => format!("{x} + {dt} * {r}"),
                    };
                    let new = match o.reset {
                        Some((c, v)) => {
                            format!("({} != 0.0 ? {} : {new})", self.reg(c), self.reg(v))
                        }
                        None => new,
                    };
                    let n = format!("n{}", pending.len());
                    self.line(i2, &format!("const double {n} = {new};"));
                    pending.push((o.slot, n));
                }
            }
            Integrator::Rk4 if !phase.odes.is_empty() => {
                self.line(i2, "const double t0 = time;");
                self.line(i2, &format!("const double half = {dt} / 2.0;"));
                self.line(i2, &format!("const double sixth = {dt} / 6.0;"));
                for (i, o) in phase.odes.iter().enumerate() {
                    let text = format!(
                        "const double x{i} = st[{}];\n{pad}const double a{i} = {};",
                        o.slot,
                        deriv(self, o),
                        pad = "    ".repeat(i2)
                    );
                    self.line(i2, &text);
                    if let Some((c, v)) = o.reset {
                        let text = format!(
                            "const double c{i} = {};\n{pad}const double v{i} = {};",
                            self.reg(c),
                            self.reg(v),
                            pad = "    ".repeat(i2)
                        );
                        self.line(i2, &text);
                    }
                }
                // k1..k4 are a, b, c', d: `a{i}` then `b{i}`, `e{i}`, `f{i}`.
                let names = ["a", "b", "e", "f"];
                for stage in 2..=4usize {
                    let (h, c) = if stage == 4 {
                        (dt.to_string(), "1.0")
                    } else {
                        ("half".to_string(), "0.5")
                    };
                    for (i, o) in phase.odes.iter().enumerate() {
                        let text =
                            format!("st[{}] = x{i} + {h} * {}{i};", o.slot, names[stage - 2]);
                        self.line(i2, &text);
                    }
                    self.line(i2, &format!("time = t0 + {c} * {dt};"));
                    self.program(i2, &phase.deriv);
                    for (i, o) in phase.odes.iter().enumerate() {
                        let text =
                            format!("const double {}{i} = {};", names[stage - 1], deriv(self, o));
                        self.line(i2, &text);
                    }
                }
                self.line(i2, "time = t0;");
                for (i, o) in phase.odes.iter().enumerate() {
                    self.line(i2, &format!("st[{}] = x{i};", o.slot));
                    let new = format!("x{i} + sixth * (((a{i} + 2.0 * b{i}) + 2.0 * e{i}) + f{i})");
                    let new = match o.reset {
                        Some(_) => format!("(c{i} != 0.0 ? v{i} : {new})"),
                        None => new,
                    };
                    let n = format!("n{}", pending.len());
                    self.line(i2, &format!("const double {n} = {new};"));
                    pending.push((o.slot, n));
                }
            }
            Integrator::Rk4 => {}
        }
        for (slot, n) in &pending {
            self.line(i2, &format!("st[{slot}] = {n};"));
        }
        self.line(ind, "}");
    }

    /// `Interp::shift`: each line takes its sample and moves its head.
    fn shift(&mut self, ind: usize, delays: &[(u32, u32, u32)], at: usize) {
        for (i, &(head, len, _)) in delays.iter().enumerate() {
            let text = format!(
                "{{\n{pad}    size_t h = (size_t)st[{head}];\n{pad}    st[{head}u + 1u + h] = smp[{}];\n{pad}    st[{head}] = (double)((h + 1u) % {len}u);\n{pad}}}",
                at + i,
                pad = "    ".repeat(ind)
            );
            self.line(ind, &text);
        }
    }

    fn outputs_only(&mut self, code: &Code, p: &str) {
        let _ = write!(
            self.s,
            "\n/* The outputs of the current state and inputs, without a step. */\nvoid {p}_outputs(const {p}_state *s, const double *in, double *out, const {p}_params *p) {{\n    const double *st = s->slot;\n    const double *pv = p->value;\n    const double dt = pv[0];\n    const double time = st[{TICK_SLOT}] * dt;\n"
        );
        self.declare(std::iter::once(&code.outputs[..]));
        self.line(1, "(void)in;\n    (void)time;");
        self.twins_one_back = true;
        self.program(1, &code.outputs);
        self.twins_one_back = false;
        // The twins' sources are computed for the step's shift, which this function leaves out.
        for &(_, _, src) in &code.out_delays {
            if self.assigned.get(src as usize).copied().unwrap_or(false) {
                self.line(1, &format!("(void)r{src};"));
            }
        }
        for (k, &r) in code.output_regs.iter().enumerate() {
            let text = format!("out[{k}] = {};", self.reg(r));
            self.line(1, &text);
        }
        self.s.push_str("}\n");
    }
}

fn binary(op: BinaryOp, a: &str, b: &str) -> String {
    let cmp = |c: &str| format!("({a} {c} {b} ? 1.0 : 0.0)");
    match op {
        BinaryOp::Add => format!("{a} + {b}"),
        BinaryOp::Sub => format!("{a} - {b}"),
        BinaryOp::Mul => format!("{a} * {b}"),
        BinaryOp::Div => format!("{a} / {b}"),
        BinaryOp::Rem => format!("spinal_fmod({a}, {b})"),
        BinaryOp::Pow => format!("spinal_pow({a}, {b})"),
        BinaryOp::Eq => cmp("=="),
        BinaryOp::Ne => cmp("!="),
        BinaryOp::Lt => cmp("<"),
        BinaryOp::Le => cmp("<="),
        BinaryOp::Gt => cmp(">"),
        BinaryOp::Ge => cmp(">="),
        BinaryOp::And => format!("({a} != 0.0 && {b} != 0.0 ? 1.0 : 0.0)"),
        BinaryOp::Or => format!("({a} != 0.0 || {b} != 0.0 ? 1.0 : 0.0)"),
    }
}

fn call1(f: Func, a: &str) -> String {
    let name = match f {
        Func::Tanh => "spinal_tanh",
        Func::Exp => "spinal_exp",
        Func::Log => "spinal_log",
        Func::Sqrt => "sqrt",
        Func::Abs => "fabs",
        Func::Sin => "spinal_sin",
        Func::Cos => "spinal_cos",
        Func::Sigmoid => "spinal_sigmoid",
        Func::Floor => "floor",
        Func::Ceil => "ceil",
        Func::Round => "spinal_round",
        Func::Sinh => "spinal_sinh",
        Func::Cosh => "spinal_cosh",
        Func::Sign => "spinal_sign",
        // Two-argument functions never reach here (ops::call1 gives NaN).
        Func::Min | Func::Max | Func::Pow | Func::Atan2 | Func::Gauss => return "NAN".into(),
    };
    format!("{name}({a})")
}

fn call2(f: Func, a: &str, b: &str) -> String {
    let name = match f {
        Func::Min => "sp_min",
        Func::Max => "sp_max",
        Func::Pow => "spinal_pow",
        Func::Atan2 => "spinal_atan2",
        Func::Gauss => "spinal_gauss",
        _ => return "NAN".into(),
    };
    format!("{name}({a}, {b})")
}
