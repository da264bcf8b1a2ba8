//! `spinal view CIRCUIT --robot ROBOT.toml`: `spinal sim` in real time, in MuJoCo's viewer.
//!
//! The window's event loop must run on the process's main thread, so the `spinal` binary hands
//! that thread to [`main_thread`] and runs the simulation (`spinal sim`'s own code, with
//! `--watch`, `--set`, `--model` ... as there) on a worker thread. The worker paces the run to
//! real time and hands over its latest pose about 60 times a second of simulated time; the main
//! thread draws it. Typed into the terminal: Enter pauses and resumes, `s` Enter steps one tick
//! while paused, `q` Enter ends the run (closing the window does too); the report follows, as
//! for `spinal sim`.

use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the simulation tells the window.
pub(crate) enum Shown {
    /// The scene to draw (once, before the run).
    Scene { xml: String, torso: String },
    /// The run has ended (its report is printed).
    Done,
}

/// Between the simulation's thread and the window.
pub(crate) struct ViewLink {
    to_window: Mutex<Sender<Shown>>,
    /// The latest pose and its time.
    pose: Mutex<Option<(Vec<f64>, f64)>>,
    /// The window was closed or `q` typed: the run ends at the next tick.
    stop: AtomicBool,
    paused: AtomicBool,
    /// Ticks still to run while paused (`s`).
    steps: AtomicU64,
    /// Wall-clock start and simulated time of the pacing (reset on resume).
    pace: Mutex<(Instant, f64)>,
    /// Simulated time of the last pose handed over.
    last_shown: Mutex<f64>,
}

impl ViewLink {
    pub(crate) fn scene(&self, xml: String, torso: String) {
        if let Ok(tx) = self.to_window.lock() {
            let _ = tx.send(Shown::Scene { xml, torso });
        }
    }

    pub(crate) fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// After every tick: waits while paused, paces to real time, hands over the pose.
    pub(crate) fn after_tick(&self, body: &spinal_sim::BodySample) {
        while self.paused.load(Ordering::Relaxed) && !self.stopped() {
            if self
                .steps
                .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
                .is_ok()
            {
                break;
            }
            self.publish(body);
            std::thread::sleep(Duration::from_millis(10));
            if let Ok(mut p) = self.pace.lock() {
                *p = (Instant::now(), body.t);
            }
        }
        let (start, t0) = self
            .pace
            .lock()
            .map(|p| *p)
            .unwrap_or((Instant::now(), 0.0));
        let due = start + Duration::from_secs_f64((body.t - t0).max(0.0));
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        let mut last = self.last_shown.lock().unwrap_or_else(|e| e.into_inner());
        if body.t - *last >= 1.0 / 60.0 - 1e-9 {
            *last = body.t;
            drop(last);
            self.publish(body);
        }
    }

    fn publish(&self, body: &spinal_sim::BodySample) {
        if let Ok(mut p) = self.pose.lock() {
            *p = Some((body.qpos.clone(), body.t));
        }
    }
}

/// `spinal view`, on the main thread: the simulation on a worker, the window here.
pub fn main_thread(args: Vec<std::ffi::OsString>) -> i32 {
    let mut stderr = std::io::stderr();
    if let Some(why) = spinal_sim::viewer::no_display() {
        let _ = writeln!(stderr, "error: {why}");
        return 1;
    }
    let (tx, rx) = channel();
    let link = Arc::new(ViewLink {
        to_window: Mutex::new(tx),
        pose: Mutex::new(None),
        stop: AtomicBool::new(false),
        paused: AtomicBool::new(false),
        steps: AtomicU64::new(0),
        pace: Mutex::new((Instant::now(), 0.0)),
        last_shown: Mutex::new(f64::NEG_INFINITY),
    });
    let theirs = Arc::clone(&link);
    let worker = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let code = crate::run_view(args, &theirs);
            if let Ok(tx) = theirs.to_window.lock() {
                let _ = tx.send(Shown::Done);
            }
            code
        });
    let Ok(worker) = worker else {
        let _ = writeln!(stderr, "error: cannot start the simulation thread");
        return 1;
    };
    keys_from_terminal(Arc::clone(&link));
    let code = window(&link, &rx, &mut stderr);
    link.stop.store(true, Ordering::Relaxed);
    let joined = worker.join().unwrap_or(101);
    code.unwrap_or(joined)
}

/// Draws the poses until the run ends; `Some(code)` when the window failed.
fn window(link: &ViewLink, rx: &Receiver<Shown>, stderr: &mut dyn Write) -> Option<i32> {
    let mut view = None;
    loop {
        match rx.recv_timeout(Duration::from_millis(15)) {
            Ok(Shown::Scene { xml, torso }) => {
                match spinal_sim::viewer::LiveView::open(&xml, &torso, "spinal view") {
                    Ok(v) => view = Some(v),
                    Err(e) => {
                        let _ = writeln!(stderr, "error: {e}");
                        link.stop.store(true, Ordering::Relaxed);
                        // The run still ends with its report.
                        return Some(1);
                    }
                }
                // The run starts now: pace from here.
                if let Ok(mut p) = link.pace.lock() {
                    *p = (Instant::now(), 0.0);
                }
            }
            Ok(Shown::Done) => {
                if let Some(v) = &view {
                    let _ = writeln!(stderr, "view: {} frames drawn", v.frames());
                }
                return None;
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => return None,
        }
        if let Some(v) = view.as_mut() {
            let pose = link.pose.lock().ok().and_then(|mut p| p.take());
            let shown = match pose {
                Some((q, t)) => v.show(&q, t),
                None => v.show(&[], 0.0),
            };
            if let Err(e) = shown {
                let _ = writeln!(stderr, "error: {e}");
                link.stop.store(true, Ordering::Relaxed);
            }
            if !v.running() {
                link.stop.store(true, Ordering::Relaxed);
            }
        }
    }
}

/// Enter pauses and resumes, `s` steps a tick, `q` ends the run (a thread reading lines).
fn keys_from_terminal(link: Arc<ViewLink>) {
    let _ = std::thread::Builder::new()
        .name("spinal-keys".into())
        .spawn(move || {
            let mut line = String::new();
            while std::io::stdin().read_line(&mut line).is_ok_and(|n| n > 0) {
                match line.trim() {
                    "q" => link.stop.store(true, Ordering::Relaxed),
                    "s" => {
                        link.paused.store(true, Ordering::Relaxed);
                        link.steps.fetch_add(1, Ordering::Relaxed);
                    }
                    _ => {
                        let was = link.paused.fetch_xor(true, Ordering::Relaxed);
                        eprintln!(
                            "{}",
                            if was {
                                "resumed"
                            } else {
                                "paused (Enter resumes, s steps a tick)"
                            }
                        );
                    }
                }
                line.clear();
            }
        });
}
