//! The runner: drives a [`Circuit`] against a [`Hardware`] at a fixed rate and owns every safety
//! rule, whatever the backend.
//!
//! Per tick: read sensors → input guard (stale, non-finite, implausible → fault) → step →
//! output guard (non-finite → fault; clamp to the port's limit; slew limit; soft-start ramp;
//! the raw command after the binding's transform must be finite) → write. Nothing is stepped or
//! written before every input has delivered one fresh sample since activation (the circuit never
//! acts on input defaults). A fault latches the safe state: every command port gets its safe
//! policy, and nothing else is written until [`Runner::rearm`]. The loop runs on absolute
//! deadlines of a monotonic clock and skips (never bursts) after an overrun; in lockstep mode
//! (simulators) it runs without a wall clock.
//!
//! Nothing allocates inside [`Runner::tick`], in any state: buffers are sized in
//! [`Runner::new`], port names are shared (`Arc<str>`), and a latched fault is cloned by
//! reference count. The one exception is a fault whose message was made by someone else (a
//! backend's [`HwError`], a circuit's [`crate::StepError`]): it is moved into the fault once.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::bind::Binding;
use crate::hal::{Hardware, HwError};
use crate::port::{CommandMode, SafePolicy};
use crate::{Circuit, PortInfo};

#[derive(Clone, Debug)]
pub struct RunConfig {
    pub rate_hz: f64,
    /// Stop after this many ticks (`None`: no tick limit).
    pub max_ticks: Option<u64>,
    /// Real-time mode: the run lasts this long on the wall clock (no tick starts at or after
    /// it, and the final safe frame goes out at it). Ignored in lockstep, where time is
    /// simulated: bound those runs with `max_ticks`.
    pub max_wall: Option<Duration>,
    /// This many overruns in a row trip the safe state.
    pub max_consecutive_overruns: u32,
    /// Simulator mode: no wall clock, the backend advances its own time.
    pub lockstep: bool,
    /// Commands ramp from 0 to full scale over this many seconds after start (0: off).
    pub soft_start_s: f64,
    /// Fault injection: these inputs read a fixed value from a given time on.
    pub holds: Vec<SensorHold>,
    /// Sensor models by input port (a whole array port's name covers its elements), applied
    /// in port units before the input guard ([`crate::sensor_model`]).
    pub sensors: Vec<(String, crate::sensor_model::SensorModel)>,
    /// The seed of the sensors' noise, bias and dropout.
    pub seed: u64,
}

pub use crate::sensor_hold::SensorHold;

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            rate_hz: 1000.0,
            max_ticks: None,
            max_wall: None,
            max_consecutive_overruns: 10,
            lockstep: false,
            soft_start_s: 0.0,
            holds: Vec::new(),
            sensors: Vec::new(),
            seed: 0,
        }
    }
}

/// Why a [`Runner`] could not start. Nothing was commanded.
#[derive(Clone, Debug, PartialEq)]
pub enum StartError {
    /// The configuration is unusable (rate, soft start).
    Config(String),
    /// The binding breaks a rule of [`crate::bind::check`].
    Binding(Vec<String>),
    /// The backend failed to configure or activate.
    Hardware(HwError),
}

impl std::fmt::Display for StartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartError::Config(m) => f.write_str(m),
            StartError::Binding(errors) => f.write_str(&errors.join("; ")),
            StartError::Hardware(e) => write!(f, "{e}"),
        }
    }
}

/// Why the runner entered its safe state. Names are shared with the runner (`Arc<str>`), so
/// making and cloning a fault never allocates.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    NonFiniteOutput {
        port: Arc<str>,
        tick: u64,
        value: f64,
    },
    /// The circuit's output was finite, but the binding's transform made the raw command
    /// non-finite (an overflow): it was not written.
    NonFiniteCommand {
        port: Arc<str>,
        tick: u64,
        value: f64,
    },
    NonFiniteInput {
        port: Arc<str>,
        tick: u64,
        value: f64,
    },
    Implausible {
        port: Arc<str>,
        tick: u64,
        value: f64,
        range: (f64, f64),
    },
    Stale {
        port: Arc<str>,
        tick: u64,
        age_s: f64,
    },
    CircuitState {
        variable: Arc<str>,
        tick: u64,
        value: f64,
    },
    Overruns {
        tick: u64,
        consecutive: u32,
    },
    Hardware {
        tick: u64,
        message: Arc<str>,
    },
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::NonFiniteOutput { port, tick, value } => write!(
                f,
                "output `{port}` was {value} at tick {tick}; it was not written"
            ),
            Fault::NonFiniteCommand { port, tick, value } => write!(
                f,
                "output `{port}`: the binding's transform made its command {value} at tick {tick}; it was not written"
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
    /// Ticks spent waiting for every input's first fresh sample (nothing stepped or written).
    pub waiting: u64,
    /// Command frames written (not counting safe frames).
    pub writes: u64,
    /// Input readings replaced by their port's default (`invalid default`).
    pub input_defaults: u64,
    pub overruns: u64,
    /// Periods skipped after overruns (at least one each).
    pub skipped_periods: u64,
    pub consecutive_overruns: u32,
    pub max_loop: Duration,
    hist: Vec<u32>,
}

impl Counters {
    fn new() -> Counters {
        Counters {
            ticks: 0,
            waiting: 0,
            writes: 0,
            input_defaults: 0,
            overruns: 0,
            skipped_periods: 0,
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
pub use crate::report::Report;

/// What [`Runner::run`] calls after each tick: tick number, time, readings received, frame sent.
pub type AfterTick<'f> = dyn FnMut(u64, f64, &[f64], Option<&[f64]>) + 'f;

/// Runs one circuit against one hardware backend.
pub struct Runner<'a> {
    circuit: &'a mut dyn Circuit,
    hw: &'a mut dyn Hardware,
    binding: Binding,
    cfg: RunConfig,
    in_ports: Vec<PortInfo>,
    out_ports: Vec<PortInfo>,
    in_names: Vec<Arc<str>>,
    out_names: Vec<Arc<str>>,
    raw_in: Vec<f64>,
    fresh: Vec<bool>,
    /// Every input has had a fresh sample since activation.
    ever_fresh: Vec<bool>,
    all_fresh: bool,
    last_fresh_t: Vec<f64>,
    /// This tick's readings in port units, before the input guard.
    received: Vec<f64>,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    /// Raw commands (after the binding's transform) of the frame being sent.
    commands: Vec<f64>,
    /// Guarded commands (port units) of the frame being built.
    staged: Vec<f64>,
    /// Last command (port units) that passed the output guard and was written.
    last_good: Vec<f64>,
    /// The last frame sent, command or safe, in port units; `sent_now`: during this tick.
    sent: Vec<f64>,
    sent_now: bool,
    latched: Option<Fault>,
    pub counters: Counters,
    /// Resolved [`RunConfig::holds`]: (input index, value, from time).
    holds: Vec<(usize, f64, f64)>,
    /// Each input's sensor model while the run goes, if it has one.
    channels: Vec<Option<crate::sensor_model::SensorChannel>>,
    /// Per output: its actuator's limit, if the hardware states one.
    actuator_limits: Vec<Option<ActuatorLimit>>,
}

/// An actuator's command limit, in raw units and mapped back through the binding's transform.
#[derive(Clone, Copy, Debug)]
struct ActuatorLimit {
    raw: (f64, f64),
    port: (f64, f64),
}

impl<'a> Runner<'a> {
    /// Checks the configuration and the binding ([`crate::bind::check`]), then configures and
    /// activates the hardware with the binding's resources.
    pub fn new(
        circuit: &'a mut dyn Circuit,
        hw: &'a mut dyn Hardware,
        binding: Binding,
        cfg: RunConfig,
    ) -> Result<Runner<'a>, StartError> {
        if !(cfg.rate_hz.is_finite() && (1e-3..=1e6).contains(&cfg.rate_hz)) {
            return Err(StartError::Config(format!(
                "the rate must be between 0.001 and 1000000 Hz, not {}",
                cfg.rate_hz
            )));
        }
        if !(cfg.soft_start_s.is_finite() && cfg.soft_start_s >= 0.0) {
            return Err(StartError::Config(format!(
                "the soft start must be a finite number of seconds >= 0, not {}",
                cfg.soft_start_s
            )));
        }
        let mut holds = Vec::new();
        for h in &cfg.holds {
            let Some(i) = circuit.inputs().iter().position(|p| p.name == h.port) else {
                let names: Vec<&str> = circuit.inputs().iter().map(|p| p.name.as_str()).collect();
                return Err(StartError::Config(format!(
                    "sensor fault on `{}`: the circuit has no such input (inputs: {})",
                    h.port,
                    names.join(", ")
                )));
            };
            if !(h.value.is_finite() && h.from_s.is_finite()) {
                return Err(StartError::Config(format!(
                    "sensor fault on `{}`: value and time must be finite",
                    h.port
                )));
            }
            holds.push((i, h.value, h.from_s));
        }
        let mut channels: Vec<Option<crate::sensor_model::SensorChannel>> =
            vec![None; circuit.inputs().len()];
        for (port, model) in &cfg.sensors {
            let mut targets = crate::port::array_elements(circuit.inputs(), port);
            if let Some(i) = circuit.inputs().iter().position(|p| &p.name == port) {
                targets = vec![i];
            }
            if targets.is_empty() {
                let names: Vec<&str> = circuit.inputs().iter().map(|p| p.name.as_str()).collect();
                return Err(StartError::Config(format!(
                    "sensor model of `{port}`: the circuit has no such input (inputs: {})",
                    names.join(", ")
                )));
            }
            if let Err(e) = model.check() {
                return Err(StartError::Config(format!("sensor model of `{port}`: {e}")));
            }
            for i in targets {
                channels[i] = Some(crate::sensor_model::SensorChannel::new(
                    *model,
                    cfg.seed,
                    i,
                    cfg.rate_hz,
                ));
            }
        }
        let errors =
            crate::bind::check(circuit.inputs(), circuit.outputs(), hw.describe(), &binding);
        if !errors.is_empty() {
            return Err(StartError::Binding(errors));
        }
        // The actuators' own limits, in raw and in port units: a command is clamped to them
        // even where the port states no `limit`.
        let actuator_limits: Vec<Option<ActuatorLimit>> = binding
            .outputs
            .iter()
            .map(|b| {
                let (lo, hi) = hw.describe()[b.resource].limit?;
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return None;
                }
                let back = |raw: f64| {
                    let v = (raw - b.offset) / b.scale;
                    if b.invert { -v } else { v }
                };
                let (a, c) = (back(lo), back(hi));
                if !(a.is_finite() && c.is_finite()) {
                    return None;
                }
                Some(ActuatorLimit {
                    raw: (lo, hi),
                    port: (a.min(c), a.max(c)),
                })
            })
            .collect();
        let sensors: Vec<usize> = binding.inputs.iter().map(|b| b.resource).collect();
        let commands: Vec<usize> = binding.outputs.iter().map(|b| b.resource).collect();
        hw.configure(&sensors, &commands)
            .map_err(StartError::Hardware)?;
        let policies: Vec<SafePolicy> = circuit.outputs().iter().map(|p| p.meta.safe).collect();
        hw.safe_policies(&policies);
        hw.activate().map_err(StartError::Hardware)?;
        let in_ports = circuit.inputs().to_vec();
        let out_ports = circuit.outputs().to_vec();
        let (ni, no) = (in_ports.len(), out_ports.len());
        Ok(Runner {
            circuit,
            hw,
            binding,
            cfg,
            in_names: in_ports
                .iter()
                .map(|p| Arc::from(p.name.as_str()))
                .collect(),
            out_names: out_ports
                .iter()
                .map(|p| Arc::from(p.name.as_str()))
                .collect(),
            raw_in: vec![0.0; ni],
            fresh: vec![false; ni],
            ever_fresh: vec![false; ni],
            all_fresh: ni == 0,
            last_fresh_t: vec![0.0; ni],
            received: vec![f64::NAN; ni],
            inputs: in_ports.iter().map(|p| p.default).collect(),
            outputs: vec![0.0; no],
            commands: vec![0.0; no],
            staged: vec![0.0; no],
            last_good: vec![0.0; no],
            sent: vec![0.0; no],
            sent_now: false,
            in_ports,
            out_ports,
            latched: None,
            counters: Counters::new(),
            holds,
            channels,
            actuator_limits,
        })
    }

    /// Hands the run's report to the backend ([`Hardware::report`]).
    pub fn report_to_backend(&mut self, text: &str) {
        self.hw.report(text);
    }

    /// The backend's warnings for this run's rate ([`Hardware::warnings`]).
    pub fn warnings(&self) -> Vec<String> {
        self.hw.warnings(self.cfg.rate_hz)
    }

    pub fn fault(&self) -> Option<&Fault> {
        self.latched.as_ref()
    }
    /// What the circuit saw at the last tick (port units, after the input guard).
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }
    /// This tick's sensor readings in port units, before the input guard (a NaN that faulted
    /// is here, not in [`Runner::inputs`]).
    pub fn received(&self) -> &[f64] {
        &self.received
    }
    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }
    /// The last commands that passed the output guard and were written (port units).
    pub fn last_good(&self) -> &[f64] {
        &self.last_good
    }
    /// The frame sent during the last tick, command or safe (port units), if one was.
    pub fn sent(&self) -> Option<&[f64]> {
        self.sent_now.then_some(&self.sent[..])
    }

    /// Leaves the safe state (an explicit operator decision).
    pub fn rearm(&mut self) {
        self.latched = None;
        self.counters.consecutive_overruns = 0;
    }

    /// Writes every command port's safe policy (the lifecycle's safe stop). A run that never
    /// wrote a command sends nothing: there is no last good command to hold, and the robot is
    /// still in its own power-on state.
    fn write_safe(&mut self) {
        if self.counters.writes == 0 {
            return;
        }
        for (j, p) in self.out_ports.iter().enumerate() {
            let v = match p.meta.safe {
                SafePolicy::Hold => self.last_good[j],
                SafePolicy::Limp => match p.meta.mode {
                    CommandMode::Position => self.last_good[j],
                    _ => 0.0,
                },
                SafePolicy::Value(v) => v,
            };
            self.sent[j] = v;
            // Finite: `bind::check` accepted the transform and every constant safe value, and
            // `last_good` only holds commands whose raw value was finite when written.
            self.commands[j] = self.binding.outputs[j].to_raw(v);
        }
        self.hw.safe_stop(&self.commands);
        self.sent_now = true;
    }

    /// One control cycle at time `t` (seconds since start). In the safe state it only rewrites
    /// the safe commands.
    pub fn tick(&mut self, t: f64) -> Result<(), Fault> {
        let tick = self.counters.ticks;
        self.counters.ticks += 1;
        self.sent_now = false;
        if let Some(f) = &self.latched {
            let f = f.clone();
            self.write_safe();
            return Err(f);
        }
        match self.guarded_tick(t, tick) {
            Ok(()) => Ok(()),
            Err(f) => {
                self.write_safe();
                self.latched = Some(f.clone());
                Err(f)
            }
        }
    }

    fn guarded_tick(&mut self, t: f64, tick: u64) -> Result<(), Fault> {
        let dt = 1.0 / self.cfg.rate_hz;
        if let Err(e) = self.hw.read(t, &mut self.raw_in, &mut self.fresh) {
            return Err(Fault::Hardware {
                tick,
                message: Arc::from(e.0),
            });
        }
        for (i, p) in self.in_ports.iter().enumerate() {
            let mut v = self.binding.inputs[i].to_port(self.raw_in[i]);
            if let Some(c) = &mut self.channels[i] {
                v = c.read(t, v);
            }
            for &(k, value, from) in &self.holds {
                if k == i && t >= from {
                    v = value;
                }
            }
            self.received[i] = v;
            let problem = if self.fresh[i] {
                self.last_fresh_t[i] = t;
                self.ever_fresh[i] = true;
                None
            } else {
                // Never fresh: the age counts from activation (t = 0).
                let age = t - self.last_fresh_t[i];
                p.meta
                    .stale_s
                    .filter(|&limit| age > limit)
                    .map(|_| Fault::Stale {
                        port: Arc::clone(&self.in_names[i]),
                        tick,
                        age_s: age,
                    })
            };
            // A sensor that never delivered has no reading to judge yet.
            let problem = problem.or_else(|| {
                if !self.ever_fresh[i] {
                    None
                } else if !v.is_finite() {
                    Some(Fault::NonFiniteInput {
                        port: Arc::clone(&self.in_names[i]),
                        tick,
                        value: v,
                    })
                } else {
                    p.meta
                        .range
                        .filter(|&(lo, hi)| v < lo || v > hi)
                        .map(|range| Fault::Implausible {
                            port: Arc::clone(&self.in_names[i]),
                            tick,
                            value: v,
                            range,
                        })
                }
            });
            match problem {
                None if self.ever_fresh[i] => self.inputs[i] = v,
                None => {}
                Some(_) if p.meta.default_on_invalid => {
                    self.inputs[i] = p.default;
                    self.counters.input_defaults += 1;
                }
                Some(f) => return Err(f),
            }
        }
        if !self.all_fresh {
            self.all_fresh = self.ever_fresh.iter().all(|&f| f);
            if !self.all_fresh {
                // Not every sensor has spoken: do not act on defaults.
                self.counters.waiting += 1;
                return Ok(());
            }
        }
        self.circuit.step(&self.inputs, &mut self.outputs);
        for (j, name) in self.out_names.iter().enumerate() {
            if !self.outputs[j].is_finite() {
                return Err(Fault::NonFiniteOutput {
                    port: Arc::clone(name),
                    tick,
                    value: self.outputs[j],
                });
            }
        }
        if let Err(e) = self.circuit.check_finite() {
            return Err(Fault::CircuitState {
                variable: Arc::from(e.variable),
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
            let mut raw = self.binding.outputs[j].to_raw(v);
            if !raw.is_finite() {
                return Err(Fault::NonFiniteCommand {
                    port: Arc::clone(&self.out_names[j]),
                    tick,
                    value: raw,
                });
            }
            // The actuator's own limit holds even where the port states none; the frame
            // records what was sent.
            if let Some(a) = self.actuator_limits[j]
                && !(a.raw.0..=a.raw.1).contains(&raw)
            {
                raw = raw.clamp(a.raw.0, a.raw.1);
                v = v.clamp(a.port.0, a.port.1);
            }
            self.staged[j] = v;
            self.commands[j] = raw;
        }
        if let Err(e) = self.hw.write(t, &self.commands) {
            return Err(Fault::Hardware {
                tick,
                message: Arc::from(e.0),
            });
        }
        self.counters.writes += 1;
        self.last_good.copy_from_slice(&self.staged);
        self.sent.copy_from_slice(&self.staged);
        self.sent_now = true;
        Ok(())
    }

    /// Runs until `max_ticks`, `max_wall` (real time), a fault, or `stop()` returns true; then,
    /// unless a fault already did, sends the safe frame. `after_tick` sees each tick's number,
    /// time, the readings received (port units, before the guard) and the frame sent during the
    /// tick (port units; the safe frame on a fault tick; `None` if nothing was sent); it runs
    /// outside the timed work.
    pub fn run(&mut self, stop: &dyn Fn() -> bool, after_tick: &mut AfterTick<'_>) -> Report {
        let period = Duration::from_secs_f64(1.0 / self.cfg.rate_hz);
        let period_ns = period.as_nanos() as u64;
        // Start of period k, from integer nanoseconds (no drift, exact comparisons).
        let at = |k: u64| Duration::from_nanos(period_ns.saturating_mul(k));
        let max_wall = self.cfg.max_wall.filter(|_| !self.cfg.lockstep);
        let start = Instant::now();
        let mut k: u64 = 0; // index of the current period
        let mut fault = None;
        let mut stopped = None;
        let mut out_of_time = false;
        loop {
            if self.cfg.max_ticks.is_some_and(|m| self.counters.ticks >= m) {
                break;
            }
            if stop() {
                stopped = Some("stop request");
                break;
            }
            // Lockstep time from the exact rate (the `Duration` period is rounded to whole ns).
            let t = if self.cfg.lockstep {
                self.counters.ticks as f64 * (1.0 / self.cfg.rate_hz)
            } else {
                let offset = at(k);
                if max_wall.is_some_and(|w| offset >= w) {
                    out_of_time = true;
                    break;
                }
                wait_until(start + offset);
                (Instant::now() - start).as_secs_f64()
            };
            let t0 = Instant::now();
            let r = self.tick(t);
            let work = t0.elapsed();
            self.counters.record(work);
            if let Err(f) = r {
                fault = Some(f);
            } else if self.cfg.lockstep {
                self.hw.advance(1.0 / self.cfg.rate_hz);
            } else {
                // The tick of period k must finish before the start of period k + 1.
                let now = Instant::now();
                let end_of_period = start + at(k + 1);
                if now > end_of_period {
                    self.counters.overruns += 1;
                    self.counters.consecutive_overruns += 1;
                    // Skip to the next period boundary after now (no burst of catch-up ticks).
                    let behind = (now - start).as_secs_f64() / period.as_secs_f64();
                    let next = (behind.ceil() as u64).max(k + 2);
                    self.counters.skipped_periods += next - (k + 1);
                    k = next;
                    if self.counters.consecutive_overruns >= self.cfg.max_consecutive_overruns {
                        let f = Fault::Overruns {
                            tick: self.counters.ticks - 1,
                            consecutive: self.counters.consecutive_overruns,
                        };
                        self.write_safe();
                        self.latched = Some(f.clone());
                        fault = Some(f);
                    }
                } else {
                    self.counters.consecutive_overruns = 0;
                    k += 1;
                }
            }
            let sent = self.sent_now.then_some(&self.sent[..]);
            after_tick(self.counters.ticks - 1, t, &self.received, sent);
            if fault.is_some() {
                break;
            }
        }
        // However the run ended (duration, stop request), leave the robot safe; after a fault
        // the safe frame already went out.
        if fault.is_none() {
            if let (true, Some(w)) = (out_of_time, max_wall) {
                wait_until(start + w);
            }
            self.write_safe();
        }
        let elapsed = start.elapsed();
        let seconds = if self.cfg.lockstep {
            self.counters.ticks as f64 * (1.0 / self.cfg.rate_hz)
        } else {
            elapsed.as_secs_f64()
        };
        Report {
            ticks: self.counters.ticks,
            seconds,
            lockstep: self.cfg.lockstep,
            overruns: self.counters.overruns,
            skipped_periods: self.counters.skipped_periods,
            elapsed,
            achieved_hz: if seconds > 0.0 {
                self.counters.ticks as f64 / seconds
            } else {
                0.0
            },
            p99_loop: self.counters.p99_loop(),
            max_loop: self.counters.max_loop,
            input_defaults: self.counters.input_defaults,
            waiting: self.counters.waiting,
            fault,
            stopped,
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
