//! The reference interpreter: the oracle the JIT is compared with, bit for bit.
//!
//! Checked IR is compiled once into straight-line register programs (one register per
//! expression; `Value` references alias the register of their definition). A step runs, in order:
//! for each phase, its evaluation program, the discrete updates, the integration of its
//! differential equations, and the commit; then the delay lines shift, the tick advances, and the
//! output program runs. Stepping allocates nothing.

use std::sync::Arc;

use cranelift_entity::EntityRef;
use spinal_runtime::{Circuit as CircuitTrait, PortInfo, StepError, math};

use crate::check::Checked;
use crate::ir::{
    BinaryOp, DelayId, ExprId, ExprKind, FlatCircuit, Func, Integrator, StateId, UnaryOp,
    UpdateKind, ValueId,
};
use crate::layout::{Layout, Probe, TICK_SLOT};
use crate::ops;

#[derive(Clone, Copy, Debug)]
pub(crate) enum Op {
    State(u32),
    Input(u32),
    Param(u32),
    /// A held input of a sub-stepped block (index into `Interp::held`).
    Held(u32),
    Time,
    /// Delay read: head slot, length, index register, source register.
    Delay {
        head: u32,
        len: u32,
        index: u32,
        source: u32,
    },
    Unary(UnaryOp, u32),
    Binary(BinaryOp, u32, u32),
    Call1(Func, u32),
    Call2(Func, u32, u32),
    Clamp(u32, u32, u32),
    Select(u32, u32, u32),
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Instr {
    pub(crate) dst: u32,
    pub(crate) op: Op,
}

/// One differential equation: state slot, right-hand-side register, coefficient register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ode {
    pub(crate) slot: u32,
    pub(crate) rhs: u32,
    pub(crate) coef: Option<u32>,
    /// `on` reset: registers of the condition and the value (read at the start of the phase).
    pub(crate) reset: Option<(u32, u32)>,
}

#[derive(Debug, Default)]
pub(crate) struct PhaseProgram {
    pub(crate) eval: Vec<Instr>,
    /// The part of `eval` that the ODE right-hand sides need (re-run at Runge–Kutta stages).
    pub(crate) deriv: Vec<Instr>,
    /// (state slot, register) of each discrete update.
    pub(crate) discrete: Vec<(u32, u32)>,
    pub(crate) odes: Vec<Ode>,
}

/// The programs of one sub-stepped block (`ir::Rate`).
#[derive(Debug)]
pub(crate) struct RateProgram {
    /// Parameter index of the block's `dt`.
    pub(crate) dt: u32,
    pub(crate) substeps: u32,
    pub(crate) integrator: Integrator,
    pub(crate) phases: Vec<PhaseProgram>,
    /// The block's delay lines, like `Code::delays`; samples at `samples..`.
    pub(crate) delays: Vec<(u32, u32, u32)>,
    pub(crate) samples: usize,
}

/// A compiled interpreter program, shareable between instances.
#[derive(Debug)]
pub struct Program {
    checked: Arc<Checked>,
    layout: Layout,
    code: Code,
}

/// The register programs of one circuit: what the interpreter runs, and what the portable C
/// artefact (`export::c_source`) spells out statement for statement. Registers are expression
/// indices; a `Value` reference aliases the register of its definition.
#[derive(Debug)]
pub(crate) struct Code {
    pub(crate) phases: Vec<PhaseProgram>,
    pub(crate) outputs: Vec<Instr>,
    /// Register of each output port, in order.
    pub(crate) output_regs: Vec<u32>,
    /// Delay lines of the root's phases: (head slot, len, source register).
    pub(crate) delays: Vec<(u32, u32, u32)>,
    /// The outputs' event twins (`ir::Delay::in_outputs`): their sources are computed by the
    /// output program, and they shift after it (after the probes too).
    pub(crate) out_delays: Vec<(u32, u32, u32)>,
    /// Sub-stepped blocks (`ir.rates`), run after the commit of phase 0.
    pub(crate) rates: Vec<RateProgram>,
    /// Registers (computed by phase 0) of every block's held inputs, in `Interp::held` order.
    pub(crate) held_src: Vec<u32>,
    /// Registers holding constants, filled once.
    pub(crate) consts: Vec<(u32, f64)>,
    pub(crate) n_regs: usize,
}

impl Program {
    pub fn new(checked: Arc<Checked>, layout: Layout) -> Program {
        let code = Code::new(&checked, &layout);
        Program {
            checked,
            layout,
            code,
        }
    }

    pub fn checked(&self) -> &Checked {
        &self.checked
    }
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
}

impl Code {
    pub(crate) fn new(checked: &Checked, layout: &Layout) -> Code {
        let ir = checked.ir();
        let mut b = Builder {
            ir,
            layout,
            seen: vec![false; ir.exprs.len()],
            held: &[],
            held_base: 0,
        };
        let state_rate: Vec<Option<usize>> =
            ir.states.keys().map(|s| ir.rate_of_state(s)).collect();
        let root_delays: Vec<DelayId> = ir
            .delays
            .keys()
            .filter(|&d| ir.rate_of_delay(d).is_none() && !ir.delays[d].in_outputs)
            .collect();
        // Held inputs of every block, evaluated by the root's phase 0.
        let held_roots: Vec<ExprId> = ir
            .rates
            .iter()
            .flat_map(|r| r.held.iter().map(|&v| value_root(ir, v)))
            .collect();
        let mut delays = Vec::new();
        let phases: Vec<PhaseProgram> = (0..ir.n_phases)
            .map(|p| {
                let extra = if p == 0 { &held_roots[..] } else { &[] };
                let dl = if p == 0 { &root_delays[..] } else { &[] };
                b.phase(
                    p as usize,
                    |s| state_rate[s.index()].is_none(),
                    dl,
                    extra,
                    &mut delays,
                )
            })
            .collect();
        let held_src = held_roots.iter().map(|&e| b.reg(e)).collect();
        let mut rates = Vec::new();
        let mut n_samples = delays.len();
        let mut held_base = 0;
        for (ri, r) in ir.rates.iter().enumerate() {
            b.held = &r.held;
            b.held_base = held_base;
            held_base += r.held.len();
            let own: Vec<DelayId> = ir.delays.keys().filter(|&d| r.owns_delay(d)).collect();
            let mut rd = Vec::new();
            let phases = (0..r.n_phases)
                .map(|p| {
                    let dl = if p == 0 { &own[..] } else { &[] };
                    b.phase(
                        p as usize,
                        |s| state_rate[s.index()] == Some(ri),
                        dl,
                        &[],
                        &mut rd,
                    )
                })
                .collect();
            rates.push(RateProgram {
                dt: r.dt.index() as u32,
                substeps: r.substeps,
                integrator: r.integrator,
                phases,
                samples: n_samples,
                delays: std::mem::take(&mut rd),
            });
            n_samples += own.len();
        }
        b.held = &[];
        let mut out_roots: Vec<ExprId> = ir
            .outputs
            .values()
            .map(|o| value_root(ir, o.value))
            .collect();
        for p in &layout.probes {
            if let Probe::Value(v) = p {
                out_roots.push(value_root(ir, *v));
            }
        }
        let twins: Vec<DelayId> = ir
            .delays
            .keys()
            .filter(|&d| ir.delays[d].in_outputs)
            .collect();
        out_roots.extend(twins.iter().map(|&d| ir.delays[d].source));
        b.reset();
        let mut outputs = Vec::new();
        b.emit(&out_roots, &mut outputs);
        let out_delays = twins
            .iter()
            .map(|&d| {
                let dl = &ir.delays[d];
                (layout.delay_head[d], dl.len, b.reg(dl.source))
            })
            .collect();
        let output_regs = ir
            .outputs
            .values()
            .map(|o| b.reg(value_root(ir, o.value)))
            .collect();
        let consts = ir
            .exprs
            .iter()
            .filter_map(|(e, x)| match x.kind {
                ExprKind::Const(v) => Some((e.index() as u32, v)),
                _ => None,
            })
            .collect();
        let n_regs = ir.exprs.len();
        drop(b);
        Code {
            phases,
            outputs,
            output_regs,
            delays,
            out_delays,
            rates,
            held_src,
            consts,
            n_regs,
        }
    }
}

fn value_root(ir: &FlatCircuit, v: crate::ir::ValueId) -> ExprId {
    match ir.values[v].expr {
        Some(e) => ir.resolve(e),
        None => ExprId::new(0),
    }
}

struct Builder<'a> {
    ir: &'a FlatCircuit,
    layout: &'a Layout,
    seen: Vec<bool>,
    /// Inside a sub-stepped block: its held inputs (read as `Op::Held(held_base + i)`).
    held: &'a [ValueId],
    held_base: usize,
}

impl<'a> Builder<'a> {
    fn reset(&mut self) {
        self.seen.iter_mut().for_each(|s| *s = false);
    }

    fn resolve(&self, e: ExprId) -> ExprId {
        self.ir.resolve_held(e, self.held)
    }

    fn reg(&self, e: ExprId) -> u32 {
        self.resolve(e).index() as u32
    }

    /// The program of phase `p` for the states `mine` selects; the delay lines `dl` are sampled
    /// (appended to `delays`) and `extra` roots evaluated too.
    fn phase(
        &mut self,
        p: usize,
        mine: impl Fn(StateId) -> bool,
        dl: &[DelayId],
        extra: &[ExprId],
        delays: &mut Vec<(u32, u32, u32)>,
    ) -> PhaseProgram {
        let ir = self.ir;
        let layout = self.layout;
        let mut phase = PhaseProgram::default();
        let mut ode_roots = Vec::new();
        let mut other_roots = Vec::new();
        for (s, st) in ir.states.iter() {
            let Some(u) = &st.update else { continue };
            if u.phase as usize != p || !mine(s) {
                continue;
            }
            let slot = layout.state_slot[s];
            match u.kind {
                UpdateKind::Next => {
                    other_roots.push(u.rhs);
                    phase.discrete.push((slot, self.reg(u.rhs)));
                }
                UpdateKind::Ode { coef } => {
                    ode_roots.push(u.rhs);
                    if let Some(c) = coef {
                        other_roots.push(c);
                    }
                    if let Some(r) = u.reset {
                        other_roots.extend([r.cond, r.value]);
                    }
                    phase.odes.push(Ode {
                        slot,
                        rhs: self.reg(u.rhs),
                        coef: coef.map(|c| self.reg(c)),
                        reset: u.reset.map(|r| (self.reg(r.cond), self.reg(r.value))),
                    });
                }
            }
        }
        for &d in dl {
            let dly = &ir.delays[d];
            other_roots.push(dly.source);
            delays.push((layout.delay_head[d], dly.len, self.reg(dly.source)));
        }
        other_roots.extend_from_slice(extra);
        self.reset();
        self.emit(&ode_roots, &mut phase.deriv);
        phase.eval = phase.deriv.clone();
        self.emit(&other_roots, &mut phase.eval);
        phase
    }

    /// Appends instructions computing `roots` (post-order, each expression once).
    fn emit(&mut self, roots: &[ExprId], out: &mut Vec<Instr>) {
        for &root in roots {
            let root = self.resolve(root);
            let mut stack = vec![(root, false)];
            while let Some((e, expanded)) = stack.pop() {
                if self.seen[e.index()] {
                    continue;
                }
                if !expanded {
                    stack.push((e, true));
                    for o in self.deps(e) {
                        if !self.seen[o.index()] {
                            stack.push((o, false));
                        }
                    }
                    continue;
                }
                self.seen[e.index()] = true;
                if let Some(op) = self.op(e) {
                    out.push(Instr {
                        dst: e.index() as u32,
                        op,
                    });
                }
            }
        }
    }

    /// What must be computed before `e` (values resolved to their definitions).
    fn deps(&self, e: ExprId) -> Vec<ExprId> {
        let ir = self.ir;
        let mut d: Vec<ExprId> = ir.operands(e).map(|o| self.resolve(o)).collect();
        if let ExprKind::DelayRead { delay, index } = ir.exprs[e].kind
            && !matches!(ir.exprs[index].kind, ExprKind::Const(k) if k >= 1.0)
        {
            d.push(self.resolve(ir.delays[delay].source));
        }
        d
    }

    fn op(&self, e: ExprId) -> Option<Op> {
        let r = |x: ExprId| self.reg(x);
        Some(match self.ir.exprs[e].kind {
            ExprKind::Value(v) if self.held.contains(&v) => {
                let i = self.held.iter().position(|&h| h == v).unwrap_or(0);
                Op::Held((self.held_base + i) as u32)
            }
            ExprKind::Const(_) | ExprKind::Value(_) => return None,
            ExprKind::State(s) => Op::State(self.layout.state_slot[s]),
            ExprKind::Input(i) => Op::Input(i.index() as u32),
            ExprKind::Param(p) => Op::Param(p.index() as u32),
            ExprKind::Time => Op::Time,
            ExprKind::DelayRead { delay, index } => Op::Delay {
                head: self.layout.delay_head[delay],
                len: self.ir.delays[delay].len,
                index: r(index),
                source: r(self.ir.delays[delay].source),
            },
            ExprKind::Unary { op, arg } => Op::Unary(op, r(arg)),
            ExprKind::Binary { op, lhs, rhs } => Op::Binary(op, r(lhs), r(rhs)),
            ExprKind::Call1 { func, arg } => Op::Call1(func, r(arg)),
            ExprKind::Call2 { func, a, b } => Op::Call2(func, r(a), r(b)),
            ExprKind::Clamp { x, lo, hi } => Op::Clamp(r(x), r(lo), r(hi)),
            ExprKind::Select { cond, then, else_ } => Op::Select(r(cond), r(then), r(else_)),
        })
    }
}

/// One running instance of an interpreted circuit.
pub struct Interp {
    prog: Arc<Program>,
    params: Vec<f64>,
    pinned: Vec<Option<f64>>,
    state: Vec<f64>,
    regs: Vec<f64>,
    pending: Vec<(u32, f64)>,
    /// Runge–Kutta scratch: x0, k1..k4 per ODE of the current phase.
    /// x0, k1..k4, and the reset's (condition, value) as read before the stages.
    rk: Vec<[f64; 7]>,
    samples: Vec<f64>,
    /// Held inputs of the sub-stepped blocks, refreshed in phase 0 of every step.
    held: Vec<f64>,
    inputs: Vec<f64>,
    time: f64,
    scratch: Vec<f64>,
}

impl Interp {
    pub fn new(prog: Arc<Program>) -> Interp {
        let n_params = prog.checked.ir().params.len();
        let all_phases = || {
            prog.code
                .phases
                .iter()
                .chain(prog.code.rates.iter().flat_map(|r| r.phases.iter()))
        };
        let max_updates = all_phases()
            .map(|p| p.discrete.len() + p.odes.len())
            .max()
            .unwrap_or(0);
        let max_odes = all_phases().map(|p| p.odes.len()).max().unwrap_or(0);
        let n_samples = prog.code.delays.len()
            + prog
                .code
                .rates
                .iter()
                .map(|r| r.delays.len())
                .sum::<usize>();
        let mut regs = vec![0.0; prog.code.n_regs];
        for &(r, v) in &prog.code.consts {
            regs[r as usize] = v;
        }
        let mut it = Interp {
            params: vec![0.0; n_params],
            pinned: vec![None; n_params],
            state: vec![0.0; prog.layout.n_state],
            regs,
            pending: Vec::with_capacity(max_updates),
            rk: vec![[0.0; 7]; max_odes],
            samples: vec![0.0; n_samples],
            held: vec![0.0; prog.code.held_src.len()],
            inputs: prog.layout.inputs.iter().map(|i| i.default).collect(),
            time: 0.0,
            scratch: Vec::new(),
            prog,
        };
        it.reset();
        it
    }

    pub fn program(&self) -> &Arc<Program> {
        &self.prog
    }

    pub fn state(&self) -> &[f64] {
        &self.state
    }

    fn run(&mut self, code: &[Instr]) {
        let regs = &mut self.regs;
        for ins in code {
            let r = |i: u32| regs[i as usize];
            let v = match ins.op {
                Op::State(s) => self.state[s as usize],
                Op::Input(i) => self.inputs[i as usize],
                Op::Param(p) => self.params[p as usize],
                Op::Held(h) => self.held[h as usize],
                Op::Time => self.time,
                Op::Delay {
                    head,
                    len,
                    index,
                    source,
                } => {
                    let k = math::delay_position(r(index), len as usize);
                    if k == 0 {
                        r(source)
                    } else {
                        let h = self.state[head as usize] as usize;
                        let pos = (h + len as usize - k) % len as usize;
                        self.state[head as usize + 1 + pos]
                    }
                }
                Op::Unary(op, a) => ops::unary(op, r(a)),
                Op::Binary(op, a, b) => ops::binary(op, r(a), r(b)),
                Op::Call1(f, a) => ops::call1(f, r(a)),
                Op::Call2(f, a, b) => ops::call2(f, r(a), r(b)),
                Op::Clamp(x, lo, hi) => math::clamp(r(x), r(lo), r(hi)),
                Op::Select(c, a, b) => ops::select(r(c), r(a), r(b)),
            };
            regs[ins.dst as usize] = v;
        }
    }

    /// One phase: evaluate, sample the delay lines `delays` (into `samples[at..]`), compute
    /// the held inputs `hold`, compute the discrete updates, integrate with `integrator` over
    /// `dt`, commit.
    fn run_phase(
        &mut self,
        phase: &PhaseProgram,
        integrator: Integrator,
        dt: f64,
        delays: &[(u32, u32, u32)],
        at: usize,
        hold: &[u32],
    ) {
        self.run(&phase.eval);
        for (i, &(_, _, src)) in delays.iter().enumerate() {
            self.samples[at + i] = self.regs[src as usize];
        }
        // The held inputs of the sub-stepped blocks, before any Runge–Kutta stage.
        for (h, &src) in self.held.iter_mut().zip(hold) {
            *h = self.regs[src as usize];
        }
        self.pending.clear();
        for &(slot, reg) in &phase.discrete {
            self.pending.push((slot, self.regs[reg as usize]));
        }
        if !phase.odes.is_empty() {
            let deriv = |it: &Self, o: &Ode| {
                let r = it.regs[o.rhs as usize];
                match o.coef {
                    Some(c) => r / it.regs[c as usize],
                    None => r,
                }
            };
            match integrator {
                Integrator::Euler => {
                    for o in &phase.odes {
                        let x = self.state[o.slot as usize];
                        let r = self.regs[o.rhs as usize];
                        let new = match o.coef {
                            Some(c) => x + (dt / self.regs[c as usize]) * r,
                            None => x + dt * r,
                        };
                        let new = match o.reset {
                            Some((c, v)) => {
                                ops::select(self.regs[c as usize], self.regs[v as usize], new)
                            }
                            None => new,
                        };
                        self.pending.push((o.slot, new));
                    }
                }
                Integrator::Rk4 => {
                    let t0 = self.time;
                    let half = dt / 2.0;
                    for (i, o) in phase.odes.iter().enumerate() {
                        self.rk[i][0] = self.state[o.slot as usize];
                        self.rk[i][1] = deriv(self, o);
                        if let Some((c, v)) = o.reset {
                            self.rk[i][5] = self.regs[c as usize];
                            self.rk[i][6] = self.regs[v as usize];
                        }
                    }
                    for stage in 2..=4 {
                        let (h, c) = if stage == 4 { (dt, 1.0) } else { (half, 0.5) };
                        for (i, o) in phase.odes.iter().enumerate() {
                            self.state[o.slot as usize] = self.rk[i][0] + h * self.rk[i][stage - 1];
                        }
                        self.time = t0 + c * dt;
                        self.run(&phase.deriv);
                        for (i, o) in phase.odes.iter().enumerate() {
                            self.rk[i][stage] = deriv(self, o);
                        }
                    }
                    self.time = t0;
                    let sixth = dt / 6.0;
                    for (i, o) in phase.odes.iter().enumerate() {
                        let [x0, k1, k2, k3, k4, cond, value] = self.rk[i];
                        self.state[o.slot as usize] = x0;
                        let new = x0 + sixth * (((k1 + 2.0 * k2) + 2.0 * k3) + k4);
                        let new = match o.reset {
                            Some(_) => ops::select(cond, value, new),
                            None => new,
                        };
                        self.pending.push((o.slot, new));
                    }
                }
            }
        }
        for &(slot, v) in &self.pending {
            self.state[slot as usize] = v;
        }
    }

    /// Shifts the delay lines `delays` with the samples at `samples[at..]`.
    fn shift(&mut self, delays: &[(u32, u32, u32)], at: usize) {
        for (i, &(head, len, _)) in delays.iter().enumerate() {
            let h = self.state[head as usize] as usize;
            self.state[head as usize + 1 + h] = self.samples[at + i];
            self.state[head as usize] = ((h + 1) % len as usize) as f64;
        }
    }

    /// A sub-stepped block: `substeps` inner steps, each all of its phases and its delay shift,
    /// at `t = (tick * substeps + j) * dt`; its inputs were held by the root's phase 0.
    fn run_rate(&mut self, r: &RateProgram, tick: f64) {
        let dt = self.params[r.dt as usize];
        let k = r.substeps as f64;
        for j in 0..r.substeps {
            self.time = (tick * k + j as f64) * dt;
            for (q, phase) in r.phases.iter().enumerate() {
                let dl: &[(u32, u32, u32)] = if q == 0 { &r.delays } else { &[] };
                self.run_phase(phase, r.integrator, dt, dl, r.samples, &[]);
            }
            self.shift(&r.delays, r.samples);
        }
    }
}

impl CircuitTrait for Interp {
    fn inputs(&self) -> &[PortInfo] {
        &self.prog.layout.inputs
    }
    fn outputs(&self) -> &[PortInfo] {
        &self.prog.layout.outputs
    }
    fn params(&self) -> &[PortInfo] {
        &self.prog.layout.params
    }
    fn param_values(&self) -> &[f64] {
        &self.params
    }
    fn set_param(&mut self, index: usize, value: f64) {
        if let Some(p) = self.pinned.get_mut(index) {
            *p = Some(value);
        }
        crate::params::compute(
            &self.prog.checked,
            &self.pinned,
            &mut self.params,
            &mut self.scratch,
        );
    }
    fn reset(&mut self) {
        let prog = Arc::clone(&self.prog);
        let ir = prog.checked.ir();
        crate::params::compute(
            &prog.checked,
            &self.pinned,
            &mut self.params,
            &mut self.scratch,
        );
        self.state.iter_mut().for_each(|s| *s = 0.0);
        for (s, st) in ir.states.iter() {
            self.state[prog.layout.state_slot[s] as usize] =
                crate::params::eval_static(ir, st.init, &self.params, &mut self.scratch);
        }
        for (d, dl) in ir.delays.iter() {
            let v = crate::params::eval_static(ir, dl.init, &self.params, &mut self.scratch);
            let h = prog.layout.delay_head[d] as usize;
            self.state[h] = 0.0;
            self.state[h + 1..h + 1 + dl.len as usize]
                .iter_mut()
                .for_each(|x| *x = v);
        }
        self.time = 0.0;
    }
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        let n = self.inputs.len().min(inputs.len());
        self.inputs[..n].copy_from_slice(&inputs[..n]);
        let dt = self.params[0];
        let tick = self.state[TICK_SLOT];
        self.time = tick * dt;
        let prog = Arc::clone(&self.prog);
        let integrator = prog.checked.ir().integrator;
        for (p, phase) in prog.code.phases.iter().enumerate() {
            let (dl, hold): (&[(u32, u32, u32)], &[u32]) = if p == 0 {
                (&prog.code.delays, &prog.code.held_src)
            } else {
                (&[], &[])
            };
            self.run_phase(phase, integrator, dt, dl, 0, hold);
            if p == 0 && !prog.code.rates.is_empty() {
                for r in &prog.code.rates {
                    self.run_rate(r, tick);
                }
                self.time = tick * dt;
            }
        }
        self.shift(&prog.code.delays, 0);
        self.state[TICK_SLOT] += 1.0;
        self.time = self.state[TICK_SLOT] * dt;
        self.run(&prog.code.outputs);
        for (o, &r) in outputs.iter_mut().zip(&prog.code.output_regs) {
            *o = self.regs[r as usize];
        }
        let ir = prog.checked.ir();
        for (k, p) in prog.layout.probes.iter().enumerate() {
            let v = match *p {
                Probe::State(s) => self.state[prog.layout.state_slot[s] as usize],
                Probe::Value(v) => self.regs[value_root(ir, v).index()],
                Probe::Input(i) => self.inputs[i.index()],
                Probe::Param(p) => self.params[p.index()],
            };
            if let Some(o) = outputs.get_mut(prog.layout.n_ports + k) {
                *o = v;
            }
        }
        for &(head, len, src) in &prog.code.out_delays {
            let h = self.state[head as usize] as usize;
            self.state[head as usize + 1 + h] = self.regs[src as usize];
            self.state[head as usize] = ((h + 1) % len as usize) as f64;
        }
    }
    fn state_names(&self) -> &spinal_runtime::SlotNames {
        &self.prog.layout.slot_names
    }
    fn state_values(&self) -> &[f64] {
        &self.state
    }
    fn set_state_value(&mut self, slot: usize, value: f64) {
        if let Some(s) = self.state.get_mut(slot) {
            *s = value;
        }
    }
    fn check_finite(&self) -> Result<(), StepError> {
        match self.state.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(StepError {
                variable: self.prog.layout.slot_names.name(i),
                value: self.state[i],
            }),
        }
    }
}
