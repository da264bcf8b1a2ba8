//! Where every run-time quantity lives in the flat buffers shared by the interpreter and the JIT.
//!
//! * `params[i]`   parameter `ParamId(i)`; `params[0]` is `dt`.
//! * `inputs[i]`   root input `InputId(i)`.
//! * `outputs[i]`  root output `OutputId(i)`, then one slot per probe.
//! * `state[0]`    the tick counter (steps taken, as an exact integer in f64);
//!   then one slot per state in `StateId` order — except inside a *strided* node array (see
//!   [`strided_arrays`]), whose states are stored local-state-major: local state `j` of
//!   instance `q` at `1 + state_first + j*n + q`, so the JIT loads two instances' copies of a
//!   state with one vector load; then, per delay line, a head slot (next write position)
//!   followed by `len` buffer slots.

use cranelift_entity::{EntityRef, SecondaryMap};
use spinal_runtime::{PortInfo, PortKind, SlotNames};

use crate::check::Checked;
use crate::ir::{DelayId, FlatCircuit, InputId, NodeArray, ParamId, StateId, Ty, ValueId};

pub const TICK_SLOT: usize = 0;

/// Most slots one buffer of a circuit may have: the state buffer (the tick, every state, every
/// delay line's head and cells, the JIT's loop scratch) and the parameter buffer (parameters,
/// then hoisted values). 2^24 slots are 128 MiB; generated code addresses a slot with a 32-bit
/// displacement `8 * slot`, which this keeps far from overflow. Lowering refuses a circuit over
/// it (`E0313`, [`state_slot_count`]) before anything is allocated, and code generation refuses
/// a layout over it again, in every build.
pub const MAX_SLOTS: usize = 1 << 24;

/// The state slots a circuit's layout needs: the tick, one per state, and per delay line a head
/// and its cells. Computed from the IR alone, without building the layout.
pub fn state_slot_count(ir: &FlatCircuit) -> u64 {
    1 + ir.states.len() as u64
        + ir.delays
            .values()
            .map(|d| 1 + u64::from(d.len))
            .sum::<u64>()
}

/// The byte displacement of slot `slot` in a buffer of `f64`s, for generated code. Every layout
/// code is generated for has at most [`MAX_SLOTS`] slots per buffer (checked before code
/// generation in every build), so this never fails for one; it panics rather than wrap.
pub fn byte_offset(slot: impl Into<u64>) -> i32 {
    let slot: u64 = slot.into();
    slot.checked_mul(8)
        .and_then(|b| i32::try_from(b).ok())
        .unwrap_or_else(|| panic!("slot {slot} lies beyond the {MAX_SLOTS}-slot buffer limit"))
}

/// `byte_offset(slot)` plus `shift` slots (a neighbour's displacement from instance `k`'s
/// address; `slot + shift` may be below 0 for an address `k` slots further on). The same limit.
pub fn shifted_byte_offset(slot: u32, shift: i64) -> i32 {
    (slot as i64 + shift)
        .checked_mul(8)
        .and_then(|b| i32::try_from(b).ok())
        .unwrap_or_else(|| panic!("slot {slot} lies beyond the {MAX_SLOTS}-slot buffer limit"))
}

/// Node arrays shorter than this keep `StateId` order and are never compiled as loops (short,
/// latency-bound steps are faster unrolled), except the even counts from 2, which the JIT
/// compiles straight-line as `f64x2` pairs (`codegen::reroll::MAX_SMALL_LEN`).
pub const MIN_STRIDED_LEN: u32 = 8;

/// Whether a node array of `n` instances is long enough to be stored strided.
pub fn strided_len(n: u32) -> bool {
    n >= MIN_STRIDED_LEN || (n >= 2 && n.is_multiple_of(2))
}

/// The node arrays whose states the layout stores strided (local-state-major): those of a
/// [`strided_len`] count with states, outside every sub-stepped block, and not inside another
/// strided array (an outer array's stride already covers its inner arrays). Long arrays are
/// chosen before short ones, so a short outer array (two legs, say) never takes the place of
/// the long arrays inside it. Only these can become loops (or pairs) in the JIT.
pub fn strided_arrays(ir: &FlatCircuit) -> Vec<NodeArray> {
    let mut cand: Vec<&NodeArray> = ir
        .arrays
        .iter()
        .filter(|a| strided_len(a.n) && a.states_per > 0)
        .filter(|a| {
            let end = a.state_first + a.n * a.states_per;
            !ir.rates
                .iter()
                .any(|r| r.states.start < end && a.state_first < r.states.end)
        })
        .collect();
    // Long arrays first, then outermost first: the widest state ranges.
    cand.sort_by_key(|a| (a.n < MIN_STRIDED_LEN, std::cmp::Reverse(a.n * a.states_per)));
    let mut out: Vec<NodeArray> = Vec::new();
    for a in cand {
        let end = a.state_first + a.n * a.states_per;
        let overlaps = out
            .iter()
            .any(|o| a.state_first < o.state_first + o.n * o.states_per && o.state_first < end);
        if !overlaps {
            out.push(a.clone());
        }
    }
    out.sort_by_key(|a| a.state_first);
    out
}

/// Something a trace can record besides the outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Probe {
    State(StateId),
    Value(ValueId),
    Input(InputId),
    Param(ParamId),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub n_state: usize,
    pub state_slot: SecondaryMap<StateId, u32>,
    /// Slot of each delay line's head; its buffer follows.
    pub delay_head: SecondaryMap<DelayId, u32>,
    /// Name of every state slot (for non-finite reports and hot reload), built on demand.
    pub slot_names: SlotNames,
    pub inputs: Vec<PortInfo>,
    /// Output ports, then probes.
    pub outputs: Vec<PortInfo>,
    pub n_ports: usize,
    pub probes: Vec<Probe>,
    pub params: Vec<PortInfo>,
    /// The node arrays stored strided ([`strided_arrays`]).
    pub strided: Vec<NodeArray>,
}

fn kind(t: Ty) -> PortKind {
    match t {
        Ty::Num => PortKind::Num,
        Ty::Bool => PortKind::Bool,
    }
}

impl Layout {
    pub fn new(checked: &Checked, probes: &[(String, Probe)]) -> Layout {
        let ir = checked.ir();
        let strided = strided_arrays(ir);
        let mut slot_names = vec![String::new(); 1 + ir.states.len()];
        slot_names[TICK_SLOT] = "<tick>".to_string();
        let mut state_slot = SecondaryMap::new();
        let mut next_array = strided.iter().peekable();
        let mut current: Option<&NodeArray> = None;
        for (s, st) in ir.states.iter() {
            let i = s.index() as u32;
            if current.is_some_and(|a| i >= a.state_first + a.n * a.states_per) {
                current = None;
            }
            if current.is_none() && next_array.peek().is_some_and(|a| a.state_first == i) {
                current = next_array.next();
            }
            let slot = match current {
                Some(a) => {
                    let (q, j) = (
                        (i - a.state_first) / a.states_per,
                        (i - a.state_first) % a.states_per,
                    );
                    1 + a.state_first + j * a.n + q
                }
                None => 1 + i,
            };
            state_slot[s] = slot;
            slot_names[slot as usize] = st.path.clone();
        }
        let mut slot_names = SlotNames::new(slot_names);
        let mut delay_head = SecondaryMap::new();
        for (d, dl) in ir.delays.iter() {
            delay_head[d] = slot_names.push_line(dl.path.clone(), dl.len) as u32;
        }
        let inputs = ir
            .inputs
            .values()
            .map(|i| PortInfo {
                name: i.name.clone(),
                kind: kind(i.ty),
                default: i.default,
                meta: i.meta.clone(),
            })
            .collect();
        let mut outputs: Vec<PortInfo> = ir
            .outputs
            .values()
            .map(|o| PortInfo {
                name: o.name.clone(),
                kind: kind(ir.values[o.value].ty),
                default: 0.0,
                meta: o.meta.clone(),
            })
            .collect();
        let n_ports = outputs.len();
        for (name, p) in probes {
            let k = match p {
                Probe::State(s) => kind(ir.states[*s].ty),
                Probe::Value(v) => kind(ir.values[*v].ty),
                Probe::Input(i) => kind(ir.inputs[*i].ty),
                Probe::Param(_) => PortKind::Num,
            };
            outputs.push(PortInfo {
                name: name.clone(),
                kind: k,
                default: 0.0,
                meta: Default::default(),
            });
        }
        let params = ir
            .params
            .values()
            .map(|p| PortInfo {
                name: p.path.clone(),
                kind: PortKind::Num,
                default: 0.0,
                meta: Default::default(),
            })
            .collect();
        Layout {
            n_state: slot_names.len(),
            state_slot,
            delay_head,
            slot_names,
            inputs,
            outputs,
            n_ports,
            probes: probes.iter().map(|(_, p)| *p).collect(),
            params,
            strided,
        }
    }
}

/// Finds what a dotted path names, for `--probe`.
pub fn find_probe(ir: &FlatCircuit, path: &str) -> Option<Probe> {
    if let Some((s, _)) = ir.states.iter().find(|(_, s)| s.path == path) {
        return Some(Probe::State(s));
    }
    if let Some((v, _)) = ir.values.iter().find(|(_, v)| v.path == path) {
        return Some(Probe::Value(v));
    }
    if let Some((i, _)) = ir.inputs.iter().find(|(_, i)| i.name == path) {
        return Some(Probe::Input(i));
    }
    ir.params
        .iter()
        .find(|(_, p)| p.path == path)
        .map(|(p, _)| Probe::Param(p))
}

/// Every probe-able path (for "valid names are ..." errors).
pub fn probe_names(ir: &FlatCircuit) -> Vec<String> {
    let mut v: Vec<String> = ir.states.values().map(|s| s.path.clone()).collect();
    v.extend(ir.values.values().map(|x| x.path.clone()));
    v
}
