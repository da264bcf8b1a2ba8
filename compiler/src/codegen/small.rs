//! Short node arrays compiled straight-line as `f64x2` pairs (`loops::emit_small_group`): the
//! pair vectors every read of the array goes through.

use std::collections::HashMap;

use cranelift_codegen::ir::{self, InstBuilder, MemFlagsData, Value, types};

use super::emit::{Buf, Emitter, vector_flags};
use crate::layout::byte_offset;

/// The pairs of a short node array, compiled one after another with every load before the
/// first store: a read of instances `(a, a + 1) mod n` is one pair vector when `a` is even and
/// a shuffle of two neighbouring pair vectors when it is odd.
#[derive(Default)]
pub(super) struct SmallPairs {
    /// Instance `k` of the pair being emitted (even).
    pub k: u32,
    /// Loaded pair vectors by (buffer, slot of instance 0, pair index).
    pub vectors: HashMap<(Buf, u32, u32), Value>,
}

impl Emitter<'_, '_> {
    /// Instances `a` and `(a + 1) mod n` of the strided entity at `slot` (instance `q` at
    /// `slot + q*stride`) as one `f64x2`, in a short array's straight-line pairs. With stride 1
    /// an even `a` is the pair vector `a / 2`, and an odd `a` takes the upper lane of pair
    /// `a / 2` and the lower lane of the next one; a wider stride reads two scalars.
    pub(super) fn small_pair_load(
        &mut self,
        buf: Buf,
        slot: u32,
        stride: u32,
        a: u32,
        n: u32,
    ) -> Value {
        let ro = buf != Buf::State;
        if ro && let Some(x) = self.uniform_spec(slot, stride, n) {
            return self.fw(x);
        }
        // Specialised values that differ between the two instances: one vector constant.
        let b = (a + 1) % n;
        if ro
            && let Some((values, fixed)) = self.spec
            && let [lo, hi] = [slot + a * stride, slot + b * stride].map(|s| s as usize)
            && fixed.get(lo) == Some(&true)
            && fixed.get(hi) == Some(&true)
        {
            let bytes: Vec<u8> = values[lo]
                .to_le_bytes()
                .into_iter()
                .chain(values[hi].to_le_bytes())
                .collect();
            let c = self.b.func.dfg.constants.insert(bytes.into());
            return self.b.ins().vconst(types::F64X2, c);
        }
        let base = if buf == Buf::State {
            self.state
        } else {
            self.params
        };
        let scalar_flags = if ro { self.mem_ro } else { self.mem };
        if stride != 1 {
            let lo = self.b.ins().load(
                types::F64,
                scalar_flags,
                base,
                byte_offset(slot + a * stride),
            );
            let hi = self.b.ins().load(
                types::F64,
                scalar_flags,
                base,
                byte_offset(slot + b * stride),
            );
            let v = self.b.ins().scalar_to_vector(types::F64X2, lo);
            return self.b.ins().insertlane(v, hi, 1);
        }
        let pair = |em: &mut Self, q: u32| {
            let key = (buf, slot, q);
            if let Some(v) = em
                .lane
                .as_ref()
                .and_then(|l| l.small.as_ref()?.vectors.get(&key))
            {
                return *v;
            }
            let flags = vector_flags(ro, em.mem_ro.can_move());
            let v =
                em.b.ins()
                    .load(types::F64X2, flags, base, byte_offset(slot + 2 * q));
            if let Some(p) = em.lane.as_mut().and_then(|l| l.small.as_mut()) {
                p.vectors.insert(key, v);
            }
            v
        };
        if a.is_multiple_of(2) {
            return pair(self, a / 2);
        }
        let lo = pair(self, a / 2);
        let hi = pair(self, ((a + 1) % n) / 2);
        // Bytes 8..16 of `lo`, then bytes 0..8 of `hi`.
        let mask: Vec<u8> = (8..16).chain(16..24).collect();
        let mask = self.b.func.dfg.immediates.push(mask.as_slice().into());
        let flags = MemFlagsData::new().with_endianness(ir::Endianness::Little);
        let (lo, hi) = (
            self.b.ins().bitcast(types::I8X16, flags, lo),
            self.b.ins().bitcast(types::I8X16, flags, hi),
        );
        let v = self.b.ins().shuffle(lo, hi, mask);
        self.b.ins().bitcast(types::F64X2, flags, v)
    }
}
