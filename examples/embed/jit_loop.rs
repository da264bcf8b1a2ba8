//! Embedding Spinal in a Rust control loop: a library controller (the four-oscillator
//! quadruped CPG, `std/bench/quad4`) compiled by the JIT at start-up, then stepped at 1 kHz on
//! absolute deadlines, as a robot's control thread would. Prints the step's cost and how late
//! each tick started.
//!
//!     cargo run --release -p spinal-lab --example jit_loop -- [SECONDS]
//!
//! Everything before the loop may allocate; the loop itself only calls `step` (which allocates
//! nothing), sleeps and spins the last 200 µs to each deadline. Measured on this project's
//! 2-core machine (release, 2 s): a step at most 12 µs, ticks starting 4 µs late on average
//! and 1.5 ms at worst (a non-real-time kernel: pin the thread and use SCHED_FIFO on a robot).

use std::time::{Duration, Instant};

use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::{self, Options};
use spinal_lab::FsLoader;

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("SECONDS is a number"))
        .unwrap_or(2.0);
    // The standard library is inside the binary; a file of your own works the same way.
    let path = std::path::Path::new("std/bench/quad4.circuit");
    let compiled = pipeline::compile(path, &mut FsLoader::from_env(), &Options::default())
        .unwrap_or_else(|f| {
            panic!(
                "{}",
                spinal_compiler::render::render_all(&f.diags, &f.sources)
            )
        });
    let mut ctl = instantiate(
        &compiled.sources,
        &compiled.checked,
        &[],
        Backend::Jit(Default::default()),
    )
    .expect("JIT");
    let inputs = vec![0.0; ctl.inputs().len()];
    let mut outputs = vec![0.0; ctl.outputs().len()];
    let period = Duration::from_millis(1);
    let ticks = (seconds * 1000.0).round() as u64;
    let (mut worst_late, mut late_sum) = (Duration::ZERO, Duration::ZERO);
    let mut step_max = Duration::ZERO;
    let start = Instant::now();
    for tick in 0..ticks {
        let deadline = start + period * tick as u32;
        // Sleep to just before the deadline (the kernel's timer slack is tens of µs), then spin.
        let spin = Duration::from_micros(200);
        let now = Instant::now();
        if deadline > now + spin {
            std::thread::sleep(deadline - now - spin);
        }
        while Instant::now() < deadline {
            std::hint::spin_loop();
        }
        let began = Instant::now();
        let late = began.saturating_duration_since(deadline);
        worst_late = worst_late.max(late);
        late_sum += late;
        ctl.step(&inputs, &mut outputs);
        step_max = step_max.max(began.elapsed());
    }
    if let Err(e) = ctl.check_finite() {
        panic!("the controller went non-finite: {e:?}");
    }
    println!(
        "{ticks} ticks at 1 kHz in {:.3} s: step at most {:.1} µs; a tick started {:.1} µs late \
         on average, {:.1} µs at worst; outputs now {:?}",
        start.elapsed().as_secs_f64(),
        step_max.as_secs_f64() * 1e6,
        late_sum.as_secs_f64() * 1e6 / ticks.max(1) as f64,
        worst_late.as_secs_f64() * 1e6,
        outputs
    );
}
