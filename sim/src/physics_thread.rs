//! The physics of a simulation on a thread of its own, which the caller supervises, so that a
//! MuJoCo error ends the simulation and not the process.
//!
//! MuJoCo reports an error (`mju_error`: its per-step memory arena overflowing, say) by calling
//! the process's error hook and assumes the hook does not return; unwinding a Rust panic
//! through MuJoCo's C frames is not sound either. So every call into MuJoCo that can fail while
//! a simulation runs happens on a `Supervised` thread that owns the physics state outright
//! (moved into it; nothing it holds is borrowed from the caller). When MuJoCo calls the hook on
//! that thread, `fail_if_supervised` posts MuJoCo's message to the supervisor and parks the
//! thread for good, inside MuJoCo's frames: the hook never returns, nothing unwinds, and the
//! state MuJoCo left half-written is never touched again (the parked thread keeps it; it is
//! leaked, about the size of one model and its data, once per such error). The caller meanwhile
//! waits for its call to finish, gets the message instead, and goes on: the runner latches the
//! fault, sends the safe state, and the report and record are written as for any other fault.
//!
//! The caller blocks while the thread works, so the two never run at once: a hand-off per
//! controller tick, not a parallel simulation. A panic on the thread (a bug) fails the call the
//! same way instead of leaving the caller waiting.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

/// How long a side spins before it sleeps.
const SPIN: std::time::Duration = std::time::Duration::from_micros(200);

/// Supervised threads of this process that are not lost.
static LIVE: AtomicU64 = AtomicU64::new(0);

/// Whether a waiting side may spin: only while every pair (a supervised thread and its caller)
/// can have a core of its own for each side. With more simulations than that (trials on every
/// core), a spinning waiter would take the core the other side needs, so waiters sleep.
fn may_spin() -> bool {
    static CORES: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    let cores =
        *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get() as u64));
    LIVE.load(Ordering::Relaxed) * 2 <= cores
}
use std::thread::JoinHandle;

enum State {
    /// Nothing to do.
    Idle,
    /// The caller has posted its mail.
    Posted,
    /// The thread has worked on it.
    Done,
    /// The thread is gone (parked for good, or ended by a panic), with the reason.
    Failed(String),
    /// The supervisor is dropped: the thread ends.
    Quit,
}

struct Slot<M> {
    state: State,
    mail: M,
}

struct Shared<M> {
    slot: Mutex<Slot<M>>,
    wake: Condvar,
    /// Bumped (under the lock) on every change of state: a waiter spins on it before it sleeps.
    changes: AtomicU64,
    /// Waiters asleep on `wake` (changed under the lock): a change with none skips the wake-up.
    sleepers: AtomicU64,
}

impl<M> Shared<M> {
    fn lock(&self) -> MutexGuard<'_, Slot<M>> {
        // No code holding this lock can panic; a poisoned lock still holds consistent data.
        self.slot.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn fail(&self, why: String) {
        let mut s = self.lock();
        s.state = State::Failed(why);
        self.changed();
    }

    /// Wakes the other side (call with the lock held, after changing the state).
    fn changed(&self) {
        self.changes.fetch_add(1, Ordering::Release);
        if self.sleepers.load(Ordering::Relaxed) > 0 {
            self.wake.notify_all();
        }
    }

    /// Waits for a change of state after `seen` (the count read under the lock): first by
    /// spinning for a while, since the other side usually answers within tens of microseconds and
    /// a sleep and wake-up cost about as much, then asleep on the condition variable.
    fn wait_after<'a>(&'a self, s: MutexGuard<'a, Slot<M>>, seen: u64) -> MutexGuard<'a, Slot<M>> {
        drop(s);
        let start = std::time::Instant::now();
        let mut spins = 0u32;
        while may_spin() && self.changes.load(Ordering::Acquire) == seen {
            spins += 1;
            if spins.is_multiple_of(64) {
                if start.elapsed() > SPIN {
                    break;
                }
                std::thread::yield_now();
            }
            std::hint::spin_loop();
        }
        let mut s = self.lock();
        while self.changes.load(Ordering::Acquire) == seen {
            self.sleepers.fetch_add(1, Ordering::Relaxed);
            s = self.wake.wait(s).unwrap_or_else(|e| e.into_inner());
            self.sleepers.fetch_sub(1, Ordering::Relaxed);
        }
        s
    }
}

/// How a supervised thread tells its supervisor that it is lost (with MuJoCo's message).
pub(crate) type Tell = Box<dyn Fn(String)>;

thread_local! {
    /// On a supervised thread: how to tell its supervisor.
    static SUPERVISOR: RefCell<Option<Tell>> = const { RefCell::new(None) };
}

/// Makes this thread a supervised one: a MuJoCo error on it calls `tell` and parks the thread
/// for good. Its owner must then never wait for the thread to end.
pub(crate) fn supervise_this_thread(tell: Tell) {
    SUPERVISOR.with(|s| *s.borrow_mut() = Some(tell));
}

/// Called by MuJoCo's error hook. On a supervised thread it posts `message` to the supervisor
/// and never returns (the thread parks for good); on any other thread it returns at once.
pub(crate) fn fail_if_supervised(message: &str) {
    let told = SUPERVISOR.with(|s| match s.try_borrow() {
        Ok(s) => s.as_ref().map(|tell| tell(message.to_string())).is_some(),
        Err(_) => false,
    });
    if told {
        loop {
            std::thread::park();
        }
    }
}

/// Posts a panic's message to the supervisor if the thread unwinds.
struct PanicGuard<M>(Arc<Shared<M>>);

impl<M> Drop for PanicGuard<M> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0
                .fail("the physics thread panicked (a bug in Spinal)".into());
        }
    }
}

/// A thread that owns some state and works on the caller's mail, one call at a time.
pub(crate) struct Supervised<M: Send + Default + 'static> {
    shared: Arc<Shared<M>>,
    thread: Option<JoinHandle<()>>,
    lost: Option<String>,
}

impl<M: Send + Default + 'static> Supervised<M> {
    /// Starts the thread; `work` (which owns its state) is called once per [`call`](Self::call).
    pub(crate) fn spawn(
        name: &str,
        mut work: impl FnMut(&mut M) + Send + 'static,
    ) -> std::io::Result<Supervised<M>> {
        let shared = Arc::new(Shared {
            slot: Mutex::new(Slot {
                state: State::Idle,
                mail: M::default(),
            }),
            wake: Condvar::new(),
            changes: AtomicU64::new(0),
            sleepers: AtomicU64::new(0),
        });
        let theirs = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name(name.to_string())
            .spawn(move || {
                let tell = Arc::clone(&theirs);
                supervise_this_thread(Box::new(move |m| tell.fail(m)));
                let _guard = PanicGuard(Arc::clone(&theirs));
                let mut mail = M::default();
                loop {
                    {
                        let mut s = theirs.lock();
                        while !matches!(s.state, State::Posted | State::Quit) {
                            let seen = theirs.changes.load(Ordering::Acquire);
                            s = theirs.wait_after(s, seen);
                        }
                        if matches!(s.state, State::Quit) {
                            return;
                        }
                        std::mem::swap(&mut mail, &mut s.mail);
                    }
                    // The lock is free while MuJoCo runs: the error hook takes it.
                    work(&mut mail);
                    let mut s = theirs.lock();
                    std::mem::swap(&mut mail, &mut s.mail);
                    s.state = State::Done;
                    theirs.changed();
                }
            })?;
        LIVE.fetch_add(1, Ordering::Relaxed);
        Ok(Supervised {
            shared,
            thread: Some(thread),
            lost: None,
        })
    }

    /// Hands `mail` to the thread and waits until it has worked on it. `Err` carries MuJoCo's
    /// error message (or a panic's): the thread and the state it owned are gone, and every
    /// later call fails the same way.
    pub(crate) fn call(&mut self, mail: &mut M) -> Result<(), String> {
        if let Some(why) = &self.lost {
            return Err(why.clone());
        }
        let mut s = self.shared.lock();
        std::mem::swap(mail, &mut s.mail);
        s.state = State::Posted;
        self.shared.changed();
        loop {
            match &s.state {
                State::Done => {
                    std::mem::swap(mail, &mut s.mail);
                    s.state = State::Idle;
                    return Ok(());
                }
                State::Failed(why) => {
                    let why = why.clone();
                    self.lost = Some(why.clone());
                    LIVE.fetch_sub(1, Ordering::Relaxed);
                    return Err(why);
                }
                _ => {
                    let seen = self.shared.changes.load(Ordering::Acquire);
                    s = self.shared.wait_after(s, seen);
                }
            }
        }
    }
}

impl<M: Send + Default + 'static> Drop for Supervised<M> {
    fn drop(&mut self) {
        let thread = self.thread.take();
        if self.lost.is_some() {
            // Parked for good (or ended by a panic): leave it.
            return;
        }
        LIVE.fetch_sub(1, Ordering::Relaxed);
        {
            let mut s = self.shared.lock();
            s.state = State::Quit;
            self.shared.changed();
        }
        if let Some(t) = thread {
            let _ = t.join();
        }
    }
}

/// Runs `job` on a supervised thread of its own and waits for it: a whole simulation stepped
/// inline ([`crate::SimOptions::physics_thread`] off), as a campaign's trial runs. `Err` carries
/// MuJoCo's error message (the thread is then parked for good with everything `job` owned) or
/// says that `job` panicked. One hand-off per job instead of one per tick.
pub fn run_supervised<R: Send + 'static>(
    job: impl FnOnce() -> R + Send + 'static,
) -> Result<R, String> {
    let (tx, rx) = std::sync::mpsc::sync_channel::<Result<R, String>>(1);
    let tell = tx.clone();
    let spawned = std::thread::Builder::new()
        .name("spinal-run".into())
        .spawn(move || {
            supervise_this_thread(Box::new(move |m| {
                let _ = tell.send(Err(m));
            }));
            let r = job();
            let _ = tx.send(Ok(r));
        })
        .map_err(|e| format!("cannot start a simulation thread: {e}"))?;
    match rx.recv() {
        Ok(Ok(r)) => {
            let _ = spawned.join();
            Ok(r)
        }
        // Parked for good: left as it is.
        Ok(Err(why)) => Err(why),
        Err(_) => Err("the simulation thread panicked (a bug in Spinal)".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calls_hand_mail_back_and_forth() {
        let mut n = 0u64;
        let mut w = Supervised::spawn("test", move |m: &mut Vec<u64>| {
            n += 1;
            m.push(n);
        })
        .unwrap();
        let mut mail = Vec::new();
        for _ in 0..3 {
            w.call(&mut mail).unwrap();
        }
        assert_eq!(mail, [1, 2, 3]);
    }

    #[test]
    fn a_failure_on_the_thread_fails_the_call_and_every_later_one() {
        let mut w = Supervised::spawn("test", |m: &mut u32| {
            *m += 1;
            if *m == 2 {
                fail_if_supervised("out of memory");
                unreachable!("a supervised failure does not return");
            }
        })
        .unwrap();
        let mut mail = 0;
        assert_eq!(w.call(&mut mail), Ok(()));
        assert_eq!(w.call(&mut mail), Err("out of memory".to_string()));
        assert_eq!(w.call(&mut mail), Err("out of memory".to_string()));
        // Dropping a lost supervisor does not wait for the parked thread.
        drop(w);
        // Off a supervised thread, the call returns.
        fail_if_supervised("not here");
    }

    #[test]
    fn a_supervised_job_returns_its_result_or_the_failure() {
        assert_eq!(run_supervised(|| 6 * 7), Ok(42));
        let lost = run_supervised(|| {
            fail_if_supervised("stack overflow");
            unreachable!("a supervised failure does not return")
        });
        assert_eq!(lost, Err::<(), _>("stack overflow".to_string()));
    }

    #[test]
    fn a_panic_on_the_thread_fails_the_call() {
        let mut w = Supervised::spawn("test", |_: &mut u32| panic!("bug")).unwrap();
        let err = w.call(&mut 0).unwrap_err();
        assert!(err.contains("panicked"), "{err}");
    }
}
