//! The experiment engine's threads: a queue of work items (parameter sets, kernels' chunks,
//! trials) taken by scoped worker threads, while the calling thread reports progress. The
//! progress callback can stop the run: the workers then take no further item, finish the one
//! each holds, and the run ends with [`Stopped`].

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A progress report's answer: `Continue` or `Break` (stop the run).
pub type Keep = ControlFlow<()>;

/// The run was stopped by its progress callback before every item was done.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stopped;

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("stopped by its progress callback")
    }
}

impl std::error::Error for Stopped {}

/// Items `0..len`, each handed out once, until the queue is stopped.
pub(crate) struct Queue {
    next: AtomicUsize,
    len: usize,
    done: AtomicUsize,
    stopped: AtomicBool,
}

impl Queue {
    pub(crate) fn new(len: usize) -> Queue {
        Queue {
            next: AtomicUsize::new(0),
            len,
            done: AtomicUsize::new(0),
            stopped: AtomicBool::new(false),
        }
    }

    /// The next item to work on; `None` once all are taken or the queue is stopped.
    pub(crate) fn take(&self) -> Option<usize> {
        if self.stopped.load(Ordering::Relaxed) {
            return None;
        }
        let k = self.next.fetch_add(1, Ordering::Relaxed);
        (k < self.len).then_some(k)
    }

    /// Counts `n` more as done: what progress reports (items, or another unit such as a
    /// kernel chunk's live lanes).
    pub(crate) fn finished(&self, n: usize) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
}

/// Runs `work` on `threads` scoped threads while the calling thread calls `progress(done)`
/// about ten times a second and once at the end (`done`: what the workers count with
/// [`Queue::finished`]). Workers never touch the terminal, so a caller holding its lock (the
/// `spinal` binary holds stderr's for the whole command) cannot deadlock them.
///
/// When `progress` answers `Break`, the queue hands out no further item; `Err(Stopped)` once
/// the workers have finished the items they hold.
pub(crate) fn on_threads(
    threads: usize,
    queue: &Queue,
    work: &(dyn Fn() + Sync),
    progress: &mut dyn FnMut(usize) -> Keep,
) -> Result<(), Stopped> {
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads.max(1)).map(|_| s.spawn(work)).collect();
        let mut shown = None;
        let mut last = std::time::Instant::now();
        loop {
            let finished = handles.iter().all(|h| h.is_finished());
            let d = queue.done.load(Ordering::Relaxed);
            let stopping = queue.stopped.load(Ordering::Relaxed);
            if !stopping && shown != Some(d) && (finished || last.elapsed().as_millis() >= 100) {
                if progress(d).is_break() {
                    queue.stopped.store(true, Ordering::Relaxed);
                }
                shown = Some(d);
                last = std::time::Instant::now();
            }
            if finished {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    });
    // Stopped after the last item was taken: every item ran, so the run is whole.
    let all_taken = queue.next.load(Ordering::Relaxed) >= queue.len;
    if queue.stopped.load(Ordering::Relaxed) && !all_taken {
        Err(Stopped)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_break_stops_handing_out_items() {
        let q = Queue::new(1_000_000);
        let taken = AtomicUsize::new(0);
        let work = || {
            while q.take().is_some() {
                taken.fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(std::time::Duration::from_millis(1));
                q.finished(1);
            }
        };
        let mut calls = 0;
        let r = on_threads(2, &q, &work, &mut |_| {
            calls += 1;
            ControlFlow::Break(())
        });
        assert_eq!(r, Err(Stopped));
        assert_eq!(calls, 1, "no report after the break");
        let n = taken.load(Ordering::Relaxed);
        assert!(
            n < 10_000,
            "{n} items taken after a break at the first report"
        );
    }

    #[test]
    fn a_run_that_continues_takes_every_item_once() {
        let q = Queue::new(500);
        let sum = AtomicUsize::new(0);
        let work = || {
            while let Some(k) = q.take() {
                sum.fetch_add(k, Ordering::Relaxed);
                q.finished(1);
            }
        };
        let mut last = 0;
        let r = on_threads(3, &q, &work, &mut |d| {
            last = d;
            ControlFlow::Continue(())
        });
        assert_eq!(r, Ok(()));
        assert_eq!(last, 500);
        assert_eq!(sum.load(Ordering::Relaxed), 499 * 500 / 2);
    }
}
