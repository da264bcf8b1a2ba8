//! [`AlignedBuf`]: a buffer of `f64` that starts on a 64-byte boundary (a cache line), for the
//! state, parameter, input and output buffers compiled code runs over. A `Vec<f64>` is only
//! 8-byte aligned, so whether the vector loops' strided `f64x2` loads straddle cache lines
//! depended on where the allocator put each process's buffers (issue 35 item 0: the spread of
//! speeds between processes on one machine).

use std::ops::{Deref, DerefMut};

/// Eight doubles on a cache line: the unit the buffer is allocated in.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
struct Line([f64; 8]);

/// A fixed-length `[f64]` whose first element is 64-byte aligned.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AlignedBuf {
    lines: Vec<Line>,
    len: usize,
}

impl AlignedBuf {
    /// `len` zeros.
    pub fn zeroed(len: usize) -> AlignedBuf {
        AlignedBuf {
            lines: vec![Line::default(); len.div_ceil(8)],
            len,
        }
    }

    /// A copy of `values`.
    pub fn from_slice(values: &[f64]) -> AlignedBuf {
        let mut b = AlignedBuf::zeroed(values.len());
        b.copy_from_slice(values);
        b
    }
}

impl Deref for AlignedBuf {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        // SAFETY: `Line` is `repr(C)` over `[f64; 8]` with no padding (64 bytes, align 64), so
        // the lines are `8 * lines.len() >= len` contiguous, initialised doubles.
        unsafe { std::slice::from_raw_parts(self.lines.as_ptr().cast::<f64>(), self.len) }
    }
}

impl DerefMut for AlignedBuf {
    fn deref_mut(&mut self) -> &mut [f64] {
        // SAFETY: as in `deref`, and `&mut self` makes the borrow unique.
        unsafe { std::slice::from_raw_parts_mut(self.lines.as_mut_ptr().cast::<f64>(), self.len) }
    }
}

#[cfg(test)]
mod tests {
    use super::AlignedBuf;

    #[test]
    fn buffers_start_on_a_cache_line_and_hold_their_values() {
        for len in [0usize, 1, 7, 8, 9, 1000] {
            let values: Vec<f64> = (0..len).map(|k| k as f64 * 0.5).collect();
            let mut b = AlignedBuf::from_slice(&values);
            assert_eq!(b.len(), len);
            assert_eq!(b.as_ptr() as usize % 64, 0, "len {len}");
            assert_eq!(&b[..], &values[..]);
            if len > 0 {
                b[len - 1] = -1.0;
                assert_eq!(b[len - 1], -1.0);
            }
            assert_eq!(
                AlignedBuf::zeroed(len)
                    .iter()
                    .filter(|&&x| x != 0.0)
                    .count(),
                0
            );
        }
    }
}
