//! Long trace columns: a `Vec<f64>` reserved for a known number of values, which the kernel
//! may back with huge pages. A 2,000,000-step run's five columns are 80 MB: in 4 KiB pages that
//! is 20,000 page faults. Measured from Python (quad4, 2,000,000 steps, five runs in each of
//! three processes, alternating): 31–97 ns/step with huge pages (most runs 31–41), 35–89
//! without (most 55–89).

use std::collections::TryReserveError;

/// An empty vector with room for exactly `len` values.
pub fn column(len: usize) -> Result<Vec<f64>, TryReserveError> {
    let mut v = Vec::new();
    v.try_reserve_exact(len)?;
    #[cfg(target_os = "linux")]
    advise_huge_pages(&v);
    Ok(v)
}

/// The memory asked for is more than this process can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NoRoom;

/// `len` zeros. The allocator takes a block of this size from the system already zeroed
/// (`alloc_zeroed`), so its pages are first touched by the writes that fill them, with no pass
/// of zeroing before; the kernel may back it with huge pages, as a [`column`](fn@column).
pub fn zeroed(len: usize) -> Result<Vec<f64>, NoRoom> {
    let layout = std::alloc::Layout::array::<f64>(len).map_err(|_| NoRoom)?;
    if layout.size() == 0 {
        return Ok(Vec::new());
    }
    // SAFETY: `layout` has a non-zero size (checked above).
    let p = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<f64>();
    if p.is_null() {
        return Err(NoRoom);
    }
    // SAFETY: `p` was allocated by the global allocator with `layout`, an array of exactly
    // `len` `f64`s (the layout `Vec<f64>` uses for a capacity of `len`), all zero bits, which
    // is `0.0`: a valid value for every element.
    let v = unsafe { Vec::from_raw_parts(p, len, len) };
    #[cfg(target_os = "linux")]
    advise_huge_pages(&v);
    Ok(v)
}

/// Asks Linux to back the 2 MiB-aligned part of `v`'s allocation with transparent huge pages
/// (honoured when they are enabled for `madvise`, the usual setting; else nothing changes).
#[cfg(target_os = "linux")]
fn advise_huge_pages(v: &Vec<f64>) {
    const HUGE: usize = 2 << 20;
    let bytes = v.capacity() * std::mem::size_of::<f64>();
    if bytes < 2 * HUGE {
        return;
    }
    let start = v.as_ptr() as usize;
    let lo = start.next_multiple_of(HUGE);
    let hi = (start + bytes) / HUGE * HUGE;
    if hi > lo {
        // SAFETY: `lo..hi` lies inside the vector's allocation, which this process owns;
        // MADV_HUGEPAGE changes how the kernel backs the pages, never their contents, and
        // its failure (no huge pages on this system) leaves them as they were.
        unsafe {
            libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn zeroed_columns_are_zeros_and_take_writes() {
        for len in [0, 1, 1000, 3 << 20] {
            let mut c = super::zeroed(len).unwrap();
            assert_eq!(c.len(), len);
            assert!(c.iter().all(|&v| v.to_bits() == 0));
            c.iter_mut().enumerate().for_each(|(k, v)| *v = k as f64);
            assert!(c.iter().enumerate().all(|(k, &v)| v == k as f64));
        }
        assert_eq!(super::zeroed(usize::MAX), Err(super::NoRoom));
        // More than the address space can hold: refused, not an abort.
        assert_eq!(super::zeroed(usize::MAX / 16), Err(super::NoRoom));
    }

    #[test]
    fn a_column_has_room_for_its_values_and_holds_them() {
        for len in [0, 1, 1000, 3 << 20] {
            let mut c = super::column(len).unwrap();
            assert!(c.capacity() >= len);
            c.extend((0..len).map(|k| k as f64));
            assert_eq!(c.len(), len);
            assert!(c.iter().enumerate().all(|(k, &v)| v == k as f64));
        }
    }
}
