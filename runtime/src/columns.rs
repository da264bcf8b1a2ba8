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
