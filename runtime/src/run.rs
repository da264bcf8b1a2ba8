//! The runner: drives a [`Circuit`] against a [`Hardware`] at a fixed rate and owns every safety
//! rule, whatever the backend.
//!
//! Per tick: read sensors → input guard (stale, non-finite, implausible → fault) → step →
//! output guard (non-finite → fault; clamp to the port's limit; slew limit; soft-start ramp) →
//! write. A fault latches the safe state: every command port gets its safe policy, and nothing
//! else is written until [`Runner::rearm`]. The loop runs on absolute deadlines of a monotonic
//! clock and skips (never bursts) after an overrun; in lockstep mode (simulators) it runs
//! without a wall clock. Nothing allocates inside a tick.

use std::time::{Duration, Instant};

use crate::bind::Binding;
use crate::hal::{Hardware, HwError};
use crate::port::{CommandMode, SafePolicy};
use crate::{Circuit, PortInfo};

#[derive(Clone, Debug)]
pub struct RunConfig {
    pub rate_hz: f64,
    /// Stop after this many ticks (`None`: until stopped).
    pub max_ticks: Option<u64>,
    /// This many overruns in a row trip the safe state.
    pub max_consecutive_overruns: u32,
    /// Simulator mode: no wall clock, the backend advances its own time.
    pub lockstep: bool,
    /// Commands ramp from 0 to full scale over this many seconds after start (0: off).
    pub soft_start_s: f64,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            rate_hz: 1000.0,
            max_ticks: None,
            max_consecutive_overruns: 10,
            lockstep: false,
            soft_start_s: 0.0,
        }
    }
}

/// Why the runner entered its safe state.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    NonFiniteOutput {
        port: String,
        tick: u64,
        value: f64,
    },
    NonFiniteInput {
        port: String,
        tick: u64,
        value: f64,
    },
    Implausible {
        port: String,
        tick: u64,
        value: f64,
        range: (f64, f64),
    },
    Stale {
        port: String,
        tick: u64,
        age_s: f64,
    },
    CircuitState {
        variable: String,
        tick: u64,
        value: f64,
    },
    Overruns {
        tick: u64,
        consecutive: u32,
    },
    Hardware {
        tick: u64,
        message: String,
    },
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::NonFiniteOutput { port, tick, value } => write!(
                f,
                "output `{port}` was {value} at tick {tick}; it was not written"
            ),
            Fault::NonFiniteInput { port, tick, value } => {
                write!(f, "input `{port}` read {value} at tick {tick}")
            }
            Fault::Implausible {
                port,
                tick,
                value,
                range,
            } => {
                write!(
                    f,
                    "input `{port}` read {value} at tick {tick}, outside its range {}..{}",
                    range.0, range.1
                )
            }
            Fault::Stale { port, tick, age_s } => write!(
                f,
                "input `{port}` is stale at tick {tick}: no new sample for {age_s:.4} s"
            ),
            Fault::CircuitState {
                variable,
                tick,
                value,
            } => write!(
                f,
                "circuit state `{variable}` became {value} at tick {tick}"
            ),
            Fault::Overruns { tick, consecutive } => {
                write!(f, "{consecutive} consecutive overruns at tick {tick}")
            }
            Fault::Hardware { tick, message } => {
                write!(f, "hardware error at tick {tick}: {message}")
            }
        }
    }
}

/// Loop-time histogram with 1 µs buckets up to 20 ms (fixed size: no allocation per tick).
const HIST_BUCKETS: usize = 20_000;

/// Counters of a run.
#[derive(Clone, Debug)]
pub struct Counters {
    pub ticks: u64,
    /// Input readings replaced by their port's default (`invalid default`).
    pub input_defaults: u64,
    pub overruns: u64,
    pub consecutive_overruns: u32,
    pub max_loop: Duration,
    hist: Vec<u32>,
}

impl Counters {
    fn new() -> Counters {
        Counters {
            ticks: 0,
            input_defaults: 0,
            overruns: 0,
            consecutive_overruns: 0,
            max_loop: Duration::ZERO,
            hist: vec![0; HIST_BUCKETS],
        }
    }
    fn record(&mut self, d: Duration) {
        self.max_loop = self.max_loop.max(d);
        let b = (d.as_micros() as usize).min(HIST_BUCKETS - 1);
        self.hist[b] += 1;
    }
    /// The 99th percentile of the loop time (work per tick, not including the wait).
    pub fn p99_loop(&self) -> Duration {
        let total: u64 = self.hist.iter().map(|&c| u64::from(c)).sum();
        if total == 0 {
            return Duration::ZERO;
        }
        let want = (total * 99).div_ceil(100);
        let mut acc = 0u64;
        for (i, &c) in self.hist.iter().enumerate() {
            acc += u64::from(c);
            if acc >= want {
                return Duration::from_micros(i as u64 + 1).min(self.max_loop);
            }
        }
        self.max_loop
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Report {
    pub ticks: u64,
    pub overruns: u64,
    pub elapsed: Duration,
    pub achieved_hz: f64,
    pub p99_loop: Duration,
    pub max_loop: Duration,
    pub input_defaults: u64,
    pub fault: Option<Fault>,
    /// The backend's own counters.
    pub backend: String,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "ticks        {}", self.ticks)?;
        writeln!(f, "elapsed      {:.3} s", self.elapsed.as_secs_f64())?;
        writeln!(f, "rate         {:.1} Hz achieved", self.achieved_hz)?;
        writeln!(f, "overruns     {}", self.overruns)?;
        writeln!(
            f,
            "loop time    p99 {} us, max {} us",
            self.p99_loop.as_micros(),
            self.max_loop.as_micros()
        )?;
        if self.input_defaults > 0 {
            writeln!(
                f,
                "defaults     {} invalid input readings replaced by their default",
                self.input_defaults
            )?;
        }
        if !self.backend.is_empty() {
            writeln!(f, "{}", self.backend)?;
        }
        match &self.fault {
            Some(fault) => writeln!(f, "fault        {fault}; safe state latched"),
            None => writeln!(f, "fault        none"),
        }
    }
}

/// Runs one circuit against one hardware backend.
pub struct Runner<'a> {
    circuit: &'a mut dyn Circuit,
    hw: &'a mut dyn Hardware,
    binding: Binding,
    cfg: RunConfig,
    in_ports: Vec<PortInfo>,
    out_ports: Vec<PortInfo>,
    raw_in: Vec<f64>,
    fresh: Vec<bool>,
    last_fresh_t: Vec<f64>,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    commands: Vec<f64>,
    /// Last command (port units) that passed the output guard.
    last_good: Vec<f64>,
    latched: Option<Fault>,
    pub counters: Counters,
}

impl<'a> Runner<'a> {
    /// Configures and activates the hardware with the binding's resources.
    pub fn new(
        circuit: &'a mut dyn Circuit,
        hw: &'a mut dyn Hardware,
        binding: Binding,
        cfg: RunConfig,
    ) -> Result<Runner<'a>, HwError> {
        let sensors: Vec<usize> = binding.inputs.iter().map(|b| b.resource).collect();
        let commands: Vec<usize> = binding.outputs.iter().map(|b| b.resource).collect();
        hw.configure(&sensors, &commands)?;
        hw.activate()?;
        let in_ports = circuit.inputs().to_vec();
        let out_ports = circuit.outputs().to_vec();
        let (ni, no) = (in_ports.len(), out_ports.len());
        Ok(Runner {
            circuit,
            hw,
            binding,
            cfg,
            raw_in: vec![0.0; ni],
            fresh: vec![false; ni],
            last_fresh_t: vec![0.0; ni],
            inputs: in_ports.iter().map(|p| p.default).collect(),
            outputs: vec![0.0; no],
            commands: vec![0.0; no],
            last_good: vec![0.0; no],
            in_ports,
            out_ports,
            latched: None,
            counters: Counters::new(),
        })
    }

    pub fn fault(&self) -> Option<&Fault> {
        self.latched.as_ref()
    }
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }
    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }
    /// The commands sent at the last tick (port units, after the output guard).
    pub fn commands(&self) -> &[f64] {
        &self.last_good
    }

    /// Leaves the safe state (an explicit operator decision).
    pub fn rearm(&mut self) {
        self.latched = None;
        self.counters.consecutive_overruns = 0;
    }

    /// Writes every command port's safe policy (the lifecycle's safe stop).
    fn write_safe(&mut self) {
        for (j, p) in self.out_ports.iter().enumerate() {
            let v = match p.meta.safe {
                SafePolicy::Hold => self.last_good[j],
                SafePolicy::Limp => match p.meta.mode {
                    CommandMode::Position => self.last_good[j],
                    _ => 0.0,
                },
                SafePolicy::Value(v) => v,
            };
            self.commands[j] = self.binding.outputs[j].to_raw(v);
        }
        self.hw.safe_stop(&self.commands);
    }

    /// Latches `fault` and writes every command port's safe policy.
    fn enter_safe(&mut self, fault: Fault) {
        self.write_safe();
        if self.latched.is_none() {
            self.latched = Some(fault);
        }
    }

    /// One control cycle at time `t` (seconds since start). In the safe state it only rewrites
    /// the safe commands.
    pub fn tick(&mut self, t: f64) -> Result<(), Fault> {
        let tick = self.counters.ticks;
        self.counters.ticks += 1;
        if let Some(f) = &self.latched {
            let f = f.clone();
            self.enter_safe(f.clone());
            return Err(f);
        }
        match self.guarded_tick(t, tick) {
            Ok(()) => Ok(()),
            Err(f) => {
                self.enter_safe(f.clone());
                Err(f)
            }
        }
    }

    fn guarded_tick(&mut self, t: f64, tick: u64) -> Result<(), Fault> {
        let dt = 1.0 / self.cfg.rate_hz;
        if let Err(e) = self.hw.read(t, &mut self.raw_in, &mut self.fresh) {
            return Err(Fault::Hardware { tick, message: e.0 });
        }
        for (i, p) in self.in_ports.iter().enumerate() {
            let v = self.binding.inputs[i].to_port(self.raw_in[i]);
            let problem = if self.fresh[i] || tick == 0 {
                self.last_fresh_t[i] = t;
                None
            } else {
                let age = t - self.last_fresh_t[i];
                p.meta
                    .stale_s
                    .filter(|&limit| age > limit)
                    .map(|_| Fault::Stale {
                        port: p.name.clone(),
                        tick,
                        age_s: age,
                    })
            };
            let problem = problem.or_else(|| {
                if !v.is_finite() {
                    Some(Fault::NonFiniteInput {
                        port: p.name.clone(),
                        tick,
                        value: v,
                    })
                } else {
                    p.meta
                        .range
                        .filter(|&(lo, hi)| v < lo || v > hi)
                        .map(|range| Fault::Implausible {
                            port: p.name.clone(),
                            tick,
                            value: v,
                            range,
                        })
                }
            });
            match problem {
                None => self.inputs[i] = v,
                Some(_) if p.meta.default_on_invalid => {
                    self.inputs[i] = p.default;
                    self.counters.input_defaults += 1;
                }
                Some(f) => return Err(f),
            }
        }
        self.circuit.step(&self.inputs, &mut self.outputs);
        for (j, p) in self.out_ports.iter().enumerate() {
            if !self.outputs[j].is_finite() {
                return Err(Fault::NonFiniteOutput {
                    port: p.name.clone(),
                    tick,
                    value: self.outputs[j],
                });
            }
        }
        if let Err(e) = self.circuit.check_finite() {
            return Err(Fault::CircuitState {
                variable: e.variable,
                tick,
                value: e.value,
            });
        }
        let ramp = if self.cfg.soft_start_s > 0.0 {
            (t / self.cfg.soft_start_s).clamp(0.0, 1.0)
        } else {
            1.0
        };
        for (j, p) in self.out_ports.iter().enumerate() {
            let mut v = self.outputs[j] * ramp;
            if let Some((lo, hi)) = p.meta.limit {
                v = v.clamp(lo, hi);
            }
            if let Some(rate) = p.meta.slew_per_s {
                let step = rate * dt;
                v = v.clamp(self.last_good[j] - step, self.last_good[j] + step);
            }
            self.last_good[j] = v;
            self.commands[j] = self.binding.outputs[j].to_raw(v);
        }
        if let Err(e) = self.hw.write(t, &self.commands) {
            return Err(Fault::Hardware { tick, message: e.0 });
        }
        Ok(())
    }

    /// Runs until `max_ticks`, a fault, or `stop()` returns true. `after_tick` sees each tick's
    /// number, time, inputs and commands (for recording); it runs outside the timed work.
    pub fn run(
        &mut self,
        stop: &dyn Fn() -> bool,
        after_tick: &mut dyn FnMut(u64, f64, &[f64], &[f64]),
    ) -> Report {
        let period = Duration::from_secs_f64(1.0 / self.cfg.rate_hz);
        let start = Instant::now();
        let mut k: u64 = 0; // index of the current period
        let mut fault = None;
        while self.cfg.max_ticks.is_none_or(|m| self.counters.ticks < m) && !stop() {
            let t = if self.cfg.lockstep {
                self.counters.ticks as f64 * period.as_secs_f64()
            } else {
                let deadline = start + Duration::from_secs_f64(period.as_secs_f64() * k as f64);
                wait_until(deadline);
                (Instant::now() - start).as_secs_f64()
            };
            let t0 = Instant::now();
            let r = self.tick(t);
            let work = t0.elapsed();
            self.counters.record(work);
            after_tick(self.counters.ticks - 1, t, &self.inputs, &self.last_good);
            if let Err(f) = r {
                fault = Some(f);
                break;
            }
            if self.cfg.lockstep {
                self.hw.advance(period.as_secs_f64());
                continue;
            }
            // The tick of period k must finish before the start of period k + 1.
            let now = Instant::now();
            let end_of_period =
                start + Duration::from_secs_f64(period.as_secs_f64() * (k + 1) as f64);
            if now > end_of_period {
                self.counters.overruns += 1;
                self.counters.consecutive_overruns += 1;
                // Skip to the next period boundary after now (no burst of catch-up ticks).
                let behind = (now - start).as_secs_f64() / period.as_secs_f64();
                k = behind.ceil() as u64;
                if self.counters.consecutive_overruns >= self.cfg.max_consecutive_overruns {
                    let f = Fault::Overruns {
                        tick: self.counters.ticks - 1,
                        consecutive: self.counters.consecutive_overruns,
                    };
                    self.enter_safe(f.clone());
                    fault = Some(f);
                    break;
                }
            } else {
                self.counters.consecutive_overruns = 0;
                k += 1;
            }
        }
        // However the run ended (duration, stop request, fault), leave the robot safe.
        if fault.is_none() {
            self.write_safe();
        }
        let elapsed = start.elapsed();
        let secs = if self.cfg.lockstep {
            self.counters.ticks as f64 * period.as_secs_f64()
        } else {
            elapsed.as_secs_f64()
        };
        Report {
            ticks: self.counters.ticks,
            overruns: self.counters.overruns,
            elapsed,
            achieved_hz: if secs > 0.0 {
                self.counters.ticks as f64 / secs
            } else {
                0.0
            },
            p99_loop: self.counters.p99_loop(),
            max_loop: self.counters.max_loop,
            input_defaults: self.counters.input_defaults,
            fault,
            backend: self.hw.status(),
        }
    }
}

impl Drop for Runner<'_> {
    fn drop(&mut self) {
        self.hw.deactivate();
    }
}

/// Sleeps until shortly before `deadline`, then spins (sleep granularity is ~50-100 µs).
fn wait_until(deadline: Instant) {
    loop {
        let now = Instant::now();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > Duration::from_micros(200) {
            std::thread::sleep(left - Duration::from_micros(150));
        } else {
            std::hint::spin_loop();
        }
    }
}
