//! Seeded noise sources: `noise(sigma)` and `ou(tau, sigma)` (docs/language.md, "Noise").
//!
//! Each call is a stream of standard normal samples `gauss(stream, n)`: `n` counts the steps
//! of the call's context (a hidden one-step delay line, `n = n[1] + 1`, like the event
//! memories), and `stream = noise_seed * 2^24 + k` with `k` the call's number in the circuit
//! (in lowering order) and `noise_seed` a parameter of the root (default 0; `--set
//! noise_seed=3`). The generator is counter-based (`spinal_runtime::math::gauss`), so the
//! interpreter, the JIT and AOT artefacts draw the same numbers, and a rerun with the same seed
//! the same trajectory. An output reading a noise source gets its output twin
//! (`check::output_events`): it sees the sample of the step, as the step's updates do.
//!
//! | call | value in step n |
//! |---|---|
//! | `noise(sigma)` | `sigma * xi_n` |
//! | `ou(tau, sigma)` | `x_n = a * x_(n-1) + sigma * sqrt(1 - a^2) * xi_n`, `a = exp(-dt / tau)`, `x_(-1) = 0`: the exact discretisation of `tau dx = -x dt + sigma sqrt(2 tau) dW` (stationary standard deviation `sigma`, correlation time `tau`) |

use spinal_grammar::{Code, Diagnostic, Span, ast};

use super::frame::Frame;
use super::{Lowerer, Typed};
use crate::ir::{self, BinaryOp, ExprKind, Func, Ty};

/// The names `noise_call` handles.
pub(super) const NOISE_FUNCTIONS: &[&str] = &["noise", "ou"];

/// Streams per seed: `stream = seed * 2^24 + k`, exact in an `f64` for seeds below 2^29.
const STREAMS_PER_SEED: f64 = 16_777_216.0;

impl<'a> Lowerer<'a> {
    /// Lowers a call of `noise` or `ou`; `None` if `func` is neither.
    pub(super) fn noise_call(
        &mut self,
        fr: &mut Frame<'a>,
        func: &ast::Ident,
        args: &'a [ast::Expr],
        span: Span,
    ) -> Option<Typed> {
        let name = func.name.as_str();
        let n_args = match name {
            "noise" => 1,
            "ou" => 2,
            _ => return None,
        };
        let vals: Vec<Typed> = args.iter().map(|a| self.expr(fr, a)).collect();
        if args.len() != n_args {
            let usage = if name == "noise" {
                "`noise(sigma)`: a standard deviation"
            } else {
                "`ou(tau, sigma)`: a correlation time in seconds and a standard deviation"
            };
            self.error(
                Diagnostic::error(
                    Code::Arity,
                    format!(
                        "`{name}` takes {n_args} argument{}, found {}",
                        if n_args == 1 { "" } else { "s" },
                        args.len()
                    ),
                    span,
                )
                .with_hint(usage),
            );
            return Some(self.poison(span));
        }
        for (a, t) in args.iter().zip(&vals) {
            if t.ty == Some(Ty::Bool) {
                self.expect_ty(*t, Ty::Num, a.span, &format!("an argument of `{name}`"));
            }
        }
        if vals.iter().any(|t| t.ty != Some(Ty::Num)) {
            return Some(self.poison(span));
        }
        let first_memory = self.ir.delays.len();
        // The call's step counter.
        let (counter, n) = self.noise_memory(fr, name, span);
        let one = self.push(ExprKind::Const(1.0), Ty::Num, span);
        let next = self.op(BinaryOp::Add, n, one, Ty::Num, span).id;
        self.ir.delays[counter].source = next;
        // Its stream: the seed and the call's number.
        let seed = self.noise_seed(span);
        let k = self.noise_streams as f64;
        self.noise_streams += 1;
        let per = self.push(ExprKind::Const(STREAMS_PER_SEED), Ty::Num, span);
        let scaled = self.op(BinaryOp::Mul, seed, per, Ty::Num, span).id;
        let kc = self.push(ExprKind::Const(k), Ty::Num, span);
        let stream = self.op(BinaryOp::Add, scaled, kc, Ty::Num, span).id;
        let xi = self.push(
            ExprKind::Call2 {
                func: Func::Gauss,
                a: stream,
                b: n,
            },
            Ty::Num,
            span,
        );
        let value = if name == "noise" {
            self.op(BinaryOp::Mul, vals[0].id, xi, Ty::Num, span).id
        } else {
            let (tau, sigma) = (vals[0].id, vals[1].id);
            // a = exp(-dt / tau), b = sigma * sqrt(1 - a^2)
            let dt = self.push(ExprKind::Param(self.dt_param_here()), Ty::Num, span);
            let ratio = self.op(BinaryOp::Div, dt, tau, Ty::Num, span).id;
            let neg = self.push(
                ExprKind::Unary {
                    op: ir::UnaryOp::Neg,
                    arg: ratio,
                },
                Ty::Num,
                span,
            );
            let a = self.push(
                ExprKind::Call1 {
                    func: Func::Exp,
                    arg: neg,
                },
                Ty::Num,
                span,
            );
            let a2 = self.op(BinaryOp::Mul, a, a, Ty::Num, span).id;
            let one = self.push(ExprKind::Const(1.0), Ty::Num, span);
            let rest = self.op(BinaryOp::Sub, one, a2, Ty::Num, span).id;
            let root = self.push(
                ExprKind::Call1 {
                    func: Func::Sqrt,
                    arg: rest,
                },
                Ty::Num,
                span,
            );
            let b = self.op(BinaryOp::Mul, sigma, root, Ty::Num, span).id;
            let (state, before) = self.noise_memory(fr, "ou state", span);
            let kept = self.op(BinaryOp::Mul, a, before, Ty::Num, span).id;
            let kick = self.op(BinaryOp::Mul, b, xi, Ty::Num, span).id;
            let x = self.op(BinaryOp::Add, kept, kick, Ty::Num, span).id;
            self.ir.delays[state].source = x;
            x
        };
        for d in first_memory..self.ir.delays.len() {
            self.ir.delays[ir::DelayId::new(d)].call = Some(first_memory as u32);
        }
        Some(Typed {
            id: value,
            ty: Some(Ty::Num),
        })
    }

    /// A hidden one-step memory of a noise call (initial value 0, its source set by the
    /// caller), and its read one step back.
    fn noise_memory(
        &mut self,
        fr: &Frame<'a>,
        what: &str,
        span: Span,
    ) -> (ir::DelayId, ir::ExprId) {
        let zero = self.push(ExprKind::Const(0.0), Ty::Num, span);
        let n = self.ir.delays.len();
        let d = self.ir.delays.push(ir::Delay {
            path: format!("{}{what}@{}#{n}", fr.prefix, span.start),
            len: 1,
            source: zero,
            init: zero,
            span,
            edge: Some("noise"),
            call: None,
            in_outputs: false,
            seconds: None,
        });
        let one = self.push(ExprKind::Const(1.0), Ty::Num, span);
        let read = self.push(
            ExprKind::DelayRead {
                delay: d,
                index: one,
            },
            Ty::Num,
            span,
        );
        (d, read)
    }

    /// The root's `noise_seed` parameter (made on the first noise call, default 0).
    fn noise_seed(&mut self, span: Span) -> ir::ExprId {
        let p = match self.noise_seed {
            Some(p) => p,
            None => {
                let zero = self.push(ExprKind::Const(0.0), Ty::Num, span);
                let p = self.ir.params.push(ir::Param {
                    path: "noise_seed".into(),
                    default: zero,
                    span,
                    unit: None,
                });
                self.noise_seed = Some(p);
                p
            }
        };
        self.push(ExprKind::Param(p), Ty::Num, span)
    }
}

use cranelift_entity::EntityRef as _;
