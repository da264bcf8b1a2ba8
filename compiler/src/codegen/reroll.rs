//! Finding node arrays that can be compiled as loops.
//!
//! A node array qualifies for a phase when every instance `k` updates the same local states with
//! the same kind of equation, and each right-hand side is *the same tree as instance 0's* once
//! every reference into the array is rewritten relative to `k`: a leaf of instance `q` in
//! instance 0's tree is a leaf of instance `(k + q) mod n` in instance `k`'s. Then one loop body,
//! emitted from instance 0's trees with leaves addressed relative to the loop counter, computes
//! exactly what the unrolled code would (same operations on the same operands, bit for bit).

use cranelift_entity::EntityRef;

use crate::ir::{ExprId, ExprKind, FlatCircuit, Integrator, NodeArray, UpdateKind};
use crate::layout::Layout;
/// Arrays up to this count with an even count are compiled straight-line, pair by pair
/// ([`LoopGroup::small`]); longer ones as loops.
pub const MAX_SMALL_LEN: u32 = 8;
/// Larger trees are not compared (the unrolled path handles them).
const MAX_TOKENS: usize = 20_000;

/// One update of the loop body: local state index, kind, and instance 0's expressions.
#[derive(Clone, Debug)]
pub struct LoopUpdate {
    pub local: u32,
    pub kind: UpdateKind,
    pub rhs: ExprId,
    /// Written in place inside the loop: nothing outside the loop reads the array before the
    /// commit, and no other instance reads this state in the phase (in a `small` group, which
    /// reads everything before its first store, other instances may).
    pub direct: bool,
}

/// A node array compiled as a loop in one phase.
#[derive(Clone, Debug)]
pub struct LoopGroup {
    pub array: NodeArray,
    pub phase: u32,
    pub updates: Vec<LoopUpdate>,
    /// First slot of this group's scratch region (new values, committed after the phase):
    /// `n` slots per update that goes through scratch, instance-minor like the state.
    pub scratch: u32,
    /// Every instance offset `d` the body reads (instance `(k + d) mod n`), ascending.
    pub offsets: Vec<u32>,
    /// Local parameters the body reads, ascending (`prepare` copies them strided).
    pub param_locals: Vec<u32>,
    /// A short array with an even count: compiled straight-line, pair by pair, with every
    /// read before the first store (`loops::emit_small_group`), so a state read across
    /// instances may still be stored in place.
    pub small: bool,
}

impl LoopGroup {
    pub fn owns_state(&self, s: u32) -> bool {
        s >= self.array.state_first
            && s < self.array.state_first + self.array.n * self.array.states_per
    }
}

#[derive(PartialEq, Eq, Debug)]
enum Token {
    Kind(u64),
    Const(u64),
    StateRel(u32, u32),
    StateAbs(u32),
    ParamRel(u32, u32),
    ParamAbs(u32),
    Input(u32),
    Time,
}

/// The signature of one update: its right-hand side and its ODE coefficient, if any.
type UpdateSignature = (Vec<Token>, Option<Vec<Token>>);

/// Relative form of `idx` in a range of `n` instances of `per` entities starting at `first`.
fn relative(idx: u32, first: u32, per: u32, n: u32, k: u32) -> Option<(u32, u32)> {
    if per == 0 || idx < first || idx >= first + n * per {
        return None;
    }
    let q = (idx - first) / per;
    let j = (idx - first) - q * per;
    // `(q - k) mod n` for `q, k < n`, without a division.
    Some((if q >= k { q - k } else { q + n - k }, j))
}

/// The tree of `root` (through values) as tokens relative to instance `k`; `None` if it holds
/// something the loop body cannot express.
fn signature(ir: &FlatCircuit, a: &NodeArray, k: u32, root: ExprId) -> Option<Vec<Token>> {
    let mut out = Vec::new();
    let mut stack = Vec::new();
    walk(ir, a, k, root, &mut stack, |t| {
        out.push(t);
        out.len() <= MAX_TOKENS
    })
    .then_some(out)
}

/// Whether instance `k`'s tree of `root` is exactly `expected` (instance 0's signature), token
/// by token, stopping at the first difference; `stack` is reused between calls.
fn matches(
    ir: &FlatCircuit,
    a: &NodeArray,
    k: u32,
    root: ExprId,
    expected: &[Token],
    stack: &mut Vec<ExprId>,
) -> bool {
    let mut at = 0;
    walk(ir, a, k, root, stack, |t| {
        let ok = expected.get(at) == Some(&t);
        at += 1;
        ok
    }) && at == expected.len()
}

/// Visits the tree of `root` in pre-order as tokens relative to instance `k`, while `visit`
/// returns true; false if it stopped early or met something a loop body cannot express.
fn walk(
    ir: &FlatCircuit,
    a: &NodeArray,
    k: u32,
    root: ExprId,
    stack: &mut Vec<ExprId>,
    mut visit: impl FnMut(Token) -> bool,
) -> bool {
    stack.clear();
    stack.push(root);
    while let Some(e) = stack.pop() {
        let e = ir.resolve(e);
        let kind = ir.exprs[e].kind;
        let t = match kind {
            ExprKind::Const(v) => Token::Const(v.to_bits()),
            ExprKind::State(s) => {
                match relative(s.index() as u32, a.state_first, a.states_per, a.n, k) {
                    Some((d, j)) => Token::StateRel(d, j),
                    None => Token::StateAbs(s.index() as u32),
                }
            }
            ExprKind::Param(p) => {
                match relative(p.index() as u32, a.param_first, a.params_per, a.n, k) {
                    Some((d, j)) => Token::ParamRel(d, j),
                    None => Token::ParamAbs(p.index() as u32),
                }
            }
            ExprKind::Input(i) => Token::Input(i.index() as u32),
            ExprKind::Time => Token::Time,
            ExprKind::DelayRead { .. } | ExprKind::Value(_) => return false,
            _ => Token::Kind(op_code(kind)),
        };
        if !visit(t) {
            return false;
        }
        // Operands in reverse so that they pop in order.
        match kind {
            ExprKind::Unary { arg, .. } | ExprKind::Call1 { arg, .. } => stack.push(arg),
            ExprKind::Binary { lhs: a, rhs: b, .. } | ExprKind::Call2 { a, b, .. } => {
                stack.extend([b, a]);
            }
            ExprKind::Clamp { x: a, lo: b, hi: c }
            | ExprKind::Select {
                cond: a,
                then: b,
                else_: c,
            } => stack.extend([c, b, a]),
            _ => {}
        }
    }
    true
}

/// Distinguishes operators (and their sub-operator) in signatures.
fn op_code(k: ExprKind) -> u64 {
    let (tag, sub): (u64, u64) = match k {
        ExprKind::Unary { op, .. } => (1, op as u64),
        ExprKind::Binary { op, .. } => (2, op as u64),
        ExprKind::Call1 { func, .. } => (3, func as u64),
        ExprKind::Call2 { func, .. } => (4, func as u64),
        ExprKind::Clamp { .. } => (5, 0),
        ExprKind::Select { .. } => (6, 0),
        _ => (0, 0),
    };
    tag << 32 | sub
}

/// The loop groups of a circuit (empty for Runge–Kutta, which stays unrolled). Only the
/// layout's strided arrays qualify (long enough, outside sub-stepped blocks, outermost).
pub fn plan(ir: &FlatCircuit, layout: &Layout) -> Vec<LoopGroup> {
    let mut groups = Vec::new();
    let mut scratch = 0u32;
    for a in &layout.strided {
        let state = |k: u32, j: u32| {
            &ir.states[crate::ir::StateId::new((a.state_first + k * a.states_per + j) as usize)]
        };
        // Instance 0 decides which local states are updated, how, and in which phase.
        let mut updates = Vec::new();
        let mut phase = None;
        let mut ok = true;
        for j in 0..a.states_per {
            if let Some(u) = &state(0, j).update {
                // Runge–Kutta stages and `on` resets stay in the unrolled form.
                if (matches!(u.kind, UpdateKind::Ode { .. }) && ir.integrator == Integrator::Rk4)
                    || u.reset.is_some()
                {
                    ok = false;
                }
                if *phase.get_or_insert(u.phase) != u.phase {
                    ok = false;
                }
                updates.push(LoopUpdate {
                    local: j,
                    kind: u.kind,
                    rhs: u.rhs,
                    direct: false,
                });
            }
        }
        if !ok || updates.is_empty() {
            continue;
        }
        let sig0: Option<Vec<UpdateSignature>> = updates
            .iter()
            .map(|u| {
                let coef = match u.kind {
                    UpdateKind::Ode { coef: Some(c) } => Some(signature(ir, a, 0, c)?),
                    _ => None,
                };
                Some((signature(ir, a, 0, u.rhs)?, coef))
            })
            .collect();
        let Some(sig0) = sig0 else { continue };
        let mut stack = Vec::new();
        let same = (1..a.n).all(|k| {
            (0..a.states_per).all(|j| {
                let u0 = state(0, j).update.as_ref();
                let uk = state(k, j).update.as_ref();
                match (u0, uk) {
                    (None, None) => true,
                    (Some(u0), Some(uk)) => {
                        let Some(pos) = updates.iter().position(|x| x.local == j) else {
                            return false;
                        };
                        let kind_same = match (u0.kind, uk.kind) {
                            (UpdateKind::Next, UpdateKind::Next) => true,
                            (UpdateKind::Ode { coef: c0 }, UpdateKind::Ode { coef: ck }) => {
                                c0.is_some() == ck.is_some()
                            }
                            _ => false,
                        };
                        if !kind_same || u0.phase != uk.phase {
                            return false;
                        }
                        let rhs_same = matches(ir, a, k, uk.rhs, &sig0[pos].0, &mut stack);
                        let coef_same = match (uk.kind, &sig0[pos].1) {
                            (UpdateKind::Ode { coef: Some(c) }, Some(s0)) => {
                                matches(ir, a, k, c, s0, &mut stack)
                            }
                            (UpdateKind::Ode { coef: Some(_) }, None) => false,
                            _ => true,
                        };
                        rhs_same && coef_same
                    }
                    _ => false,
                }
            })
        });
        if !same {
            continue;
        }
        let phase = phase.unwrap_or(0);
        // States read across instances (a `StateRel(d != 0, j)` leaf) must go through scratch.
        let mut cross = vec![false; a.states_per as usize];
        for (rhs, coef) in &sig0 {
            for t in rhs.iter().chain(coef.iter().flatten()) {
                if let Token::StateRel(d, j) = t
                    && *d != 0
                {
                    cross[*j as usize] = true;
                }
            }
        }
        let outside_reads = reads_array_outside(ir, a, phase);
        let small = a.n <= MAX_SMALL_LEN && a.n.is_multiple_of(2);
        for u in &mut updates {
            u.direct = !outside_reads && (small || !cross[u.local as usize]);
        }
        let n_scratch = updates.iter().filter(|u| !u.direct).count() as u32;
        let mut offsets = vec![0u32];
        let mut param_locals = Vec::new();
        for (rhs, coef) in &sig0 {
            for t in rhs.iter().chain(coef.iter().flatten()) {
                match *t {
                    Token::StateRel(d, _) => offsets.push(d),
                    Token::ParamRel(d, j) => {
                        offsets.push(d);
                        param_locals.push(j);
                    }
                    _ => {}
                }
            }
        }
        offsets.sort_unstable();
        offsets.dedup();
        param_locals.sort_unstable();
        param_locals.dedup();
        groups.push(LoopGroup {
            array: a.clone(),
            phase,
            updates,
            scratch,
            offsets,
            param_locals,
            small,
        });
        scratch += a.n * n_scratch;
    }
    groups
}

/// Signed form of instance offset `d` in an array of `n`: `(k + d) mod n = k + signed(d)` for
/// every `k` with `0 <= k + signed(d) < n`.
pub fn signed_offset(d: u32, n: u32) -> i64 {
    if d > n / 2 {
        d as i64 - n as i64
    } else {
        d as i64
    }
}

impl LoopGroup {
    /// The instances `lo..hi` whose every neighbour read stays inside `0..n` without wrapping
    /// around: the loop's interior, where two instances run per vector iteration.
    pub fn interior(&self) -> (u32, u32) {
        let n = self.array.n as i64;
        let s: Vec<i64> = self
            .offsets
            .iter()
            .map(|&d| signed_offset(d, self.array.n))
            .collect();
        let lo = s.iter().map(|&x| (-x).max(0)).max().unwrap_or(0);
        let hi = n - s.iter().map(|&x| x.max(0)).max().unwrap_or(0);
        if lo >= hi {
            (0, 0)
        } else {
            (lo as u32, hi as u32)
        }
    }
}

/// Scratch slots the groups need.
pub fn scratch_len(groups: &[LoopGroup]) -> u32 {
    groups
        .iter()
        .map(|g| g.array.n * g.updates.iter().filter(|u| !u.direct).count() as u32)
        .sum()
}

/// Whether any update of `phase` outside the array, or any delay source, reads a state of it.
fn reads_array_outside(ir: &FlatCircuit, a: &NodeArray, phase: u32) -> bool {
    let owns = |s: u32| s >= a.state_first && s < a.state_first + a.n * a.states_per;
    let mut roots: Vec<ExprId> = ir.delays.values().map(|d| d.source).collect();
    for (sid, st) in ir.states.iter() {
        if owns(sid.index() as u32) {
            continue;
        }
        if let Some(u) = &st.update
            && u.phase == phase
        {
            roots.push(u.rhs);
            if let UpdateKind::Ode { coef: Some(c) } = u.kind {
                roots.push(c);
            }
            if let Some(r) = u.reset {
                roots.extend([r.cond, r.value]);
            }
        }
    }
    let mut seen = vec![false; ir.exprs.len()];
    while let Some(e) = roots.pop() {
        let e = ir.resolve(e);
        if std::mem::replace(&mut seen[e.index()], true) {
            continue;
        }
        match ir.exprs[e].kind {
            ExprKind::State(s) if owns(s.index() as u32) => return true,
            ExprKind::DelayRead { delay, .. } => roots.push(ir.delays[delay].source),
            _ => {}
        }
        roots.extend(ir.operands(e));
    }
    false
}
