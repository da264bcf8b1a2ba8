//! An emulated Dynamixel bus on a pseudo-terminal: a thread that reads instruction packets from
//! the pty, answers them from an `emulator::Bus`, runs its motor model in real time and
//! injects scheduled faults. A master (Spinal's backend, ROBOTIS's SDK) opens [`FakeBus::path`]
//! as if it were a serial adapter. Used by `spinal fake-dynamixel` and by the tests.
//!
//! Each answer waits the servo's Return Delay Time first, as a servo does; the line itself has
//! no baud-rate timing (a pty moves bytes at memory speed).

use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::emulator::{Bus, Injected, Servo};
use super::packet::{Decoded, decode, inst};
use super::serial::{Pty, read_some, try_realtime, wait, write_some};
use super::table::{self, Model};

/// A fault to inject into one servo, some time after the first instruction packet.
#[derive(Clone, Debug, PartialEq)]
pub enum FaultKind {
    Silent,
    BadCrc,
    /// Hardware Error Status bits (the servo latches them and turns its torque off).
    HardwareError(u8),
    /// The servo reports this position (rad) whatever its motor does.
    Position(f64),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    pub id: u8,
    pub kind: FaultKind,
    pub at_s: f64,
}

impl Fault {
    /// `ID:KIND@SECONDS`, KIND one of `silent`, `bad-crc`, `position=RAD`, or a hardware error:
    /// `voltage`, `overheating`, `encoder`, `shock`, `overload`.
    pub fn parse(s: &str) -> Result<Fault, String> {
        let form = "a fault is ID:KIND@SECONDS, KIND one of silent, bad-crc, position=RAD, voltage, overheating, encoder, shock, overload";
        let (id, rest) = s.split_once(':').ok_or_else(|| format!("`{s}`: {form}"))?;
        let (kind, at) = rest
            .split_once('@')
            .ok_or_else(|| format!("`{s}`: {form}"))?;
        let id: u8 = id
            .trim()
            .parse()
            .map_err(|_| format!("`{s}`: `{id}` is not a servo ID (0..=252)"))?;
        let at_s: f64 = at
            .trim()
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| format!("`{s}`: `{at}` is not a time in seconds >= 0"))?;
        let bit = |b: u8| FaultKind::HardwareError(1 << b);
        let kind = match kind.trim() {
            "silent" => FaultKind::Silent,
            "bad-crc" => FaultKind::BadCrc,
            "voltage" => bit(0),
            "overheating" => bit(2),
            "encoder" => bit(3),
            "shock" => bit(4),
            "overload" => bit(5),
            k => match k.strip_prefix("position=").map(str::parse::<f64>) {
                Some(Ok(v)) if v.is_finite() => FaultKind::Position(v),
                _ => return Err(format!("`{s}`: unknown fault `{k}`; {form}")),
            },
        };
        Ok(Fault { id, kind, at_s })
    }
}

/// What the bus has seen.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub packets: u64,
    pub bad_packets: u64,
    pub pings: u64,
    pub reads: u64,
    pub writes: u64,
    pub sync_reads: u64,
    pub sync_writes: u64,
    pub status_sent: u64,
}

/// The state a test or the command's summary inspects.
#[derive(Debug, Default)]
pub struct Shared {
    pub bus: Bus,
    pub counts: Counts,
    /// Whether the bus thread runs with real-time priority ([`try_realtime`]).
    pub realtime: bool,
}

/// A running emulated bus; stops (and joins its thread) on drop.
pub struct FakeBus {
    pub path: String,
    pub shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// Servos `ids`, all of `model`, each with a Return Delay Time of `return_delay_us`.
pub fn servos(ids: &[u8], model: &'static Model, return_delay_us: u32) -> Vec<Servo> {
    ids.iter()
        .map(|&id| {
            let mut s = Servo::new(id, model);
            s.set_return_delay_us(return_delay_us);
            s
        })
        .collect()
}

impl FakeBus {
    pub fn spawn(servos: Vec<Servo>, faults: Vec<Fault>) -> Result<FakeBus, String> {
        let pty = Pty::open()?;
        let path = pty.path.clone();
        let shared = Arc::new(Mutex::new(Shared {
            bus: Bus::new(servos),
            counts: Counts::default(),
            realtime: false,
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let shared = Arc::clone(&shared);
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name("fake-dynamixel".into())
                .spawn(move || serve(pty, &shared, &stop, faults))
                .map_err(|e| format!("cannot start the bus thread: {e}"))?
        };
        Ok(FakeBus {
            path,
            shared,
            stop,
            thread: Some(thread),
        })
    }

    pub fn counts(&self) -> Counts {
        self.shared
            .lock()
            .map(|s| s.counts.clone())
            .unwrap_or_default()
    }

    /// Runs `f` on the bus (its servos, their registers).
    pub fn with_bus<R>(&self, f: impl FnOnce(&mut Bus) -> R) -> R {
        let mut g = self.shared.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut g.bus)
    }

    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for FakeBus {
    fn drop(&mut self) {
        self.stop();
    }
}

/// One line per servo: what it was last told and where it is.
pub fn summary(bus: &Bus) -> Vec<String> {
    bus.servos
        .iter()
        .map(|s| {
            format!(
                "servo {} {}: torque {}, {} mode, goal position {:.4} rad, goal current {} counts, goal velocity {} counts, position {:.4} rad, hardware error {:#04x}",
                s.id,
                s.model.name,
                if s.torque_on() { "on" } else { "off" },
                s.mode().map_or("unknown", |m| match m {
                    table::Mode::Current => "current",
                    table::Mode::Velocity => "velocity",
                    table::Mode::Position => "position",
                }),
                table::position_rad(s.goal_position_counts()),
                s.goal_current_counts(),
                s.goal_velocity_counts(),
                s.angle,
                s.hardware_error(),
            )
        })
        .collect()
}

fn apply(bus: &mut Bus, f: &Fault) {
    let Some(s) = bus.servo_mut(f.id) else {
        return;
    };
    match f.kind {
        FaultKind::Silent => s.fault = Some(Injected::Silent),
        FaultKind::BadCrc => s.fault = Some(Injected::BadCrc),
        FaultKind::HardwareError(bits) => s.set_hardware_error(bits),
        FaultKind::Position(v) => s.forced_angle = Some(v),
    }
}

fn serve(pty: Pty, shared: &Mutex<Shared>, stop: &AtomicBool, mut faults: Vec<Fault>) {
    let realtime = try_realtime();
    if let Ok(mut g) = shared.lock() {
        g.realtime = realtime;
    }
    let fd = pty.master.as_raw_fd();
    let mut buf: Vec<u8> = Vec::with_capacity(4096);
    let mut chunk = [0u8; 1024];
    let mut first: Option<Instant> = None;
    let mut last_model = Instant::now();
    // After a stop request, keep serving until the line has been quiet for 20 ms (at most
    // 500 ms): the master's last packets, its safe stop, are still in the pty.
    let mut quiet_since: Option<Instant> = None;
    let mut stopping_since: Option<Instant> = None;
    loop {
        if stop.load(Ordering::SeqCst) {
            let now = Instant::now();
            let since = *stopping_since.get_or_insert(now);
            let quiet = quiet_since.is_some_and(|q| now - q > Duration::from_millis(20));
            if quiet || now - since > Duration::from_millis(500) {
                break;
            }
        }
        wait(fd, libc::POLLIN, Duration::from_millis(1));
        let n = read_some(fd, &mut chunk);
        if n <= 0 {
            quiet_since.get_or_insert_with(Instant::now);
        } else {
            quiet_since = None;
        }
        if n > 0 {
            buf.extend_from_slice(&chunk[..n as usize]);
        }
        let now = Instant::now();
        let mut g = shared.lock().unwrap_or_else(|e| e.into_inner());
        // The motor model in steps of at most 1 ms.
        let mut dt = (now - last_model).as_secs_f64().min(0.1);
        last_model = now;
        while dt > 0.0 {
            let h = dt.min(0.001);
            g.bus.advance(h);
            dt -= h;
        }
        if let Some(t0) = first {
            let t = (now - t0).as_secs_f64();
            faults.retain(|f| {
                if t >= f.at_s {
                    apply(&mut g.bus, f);
                    false
                } else {
                    true
                }
            });
        }
        loop {
            match decode(&buf) {
                Decoded::Packet(p, used) => {
                    buf.drain(..used);
                    if p.instruction == inst::STATUS {
                        continue;
                    }
                    first.get_or_insert(now);
                    let c = &mut g.counts;
                    c.packets += 1;
                    match p.instruction {
                        inst::PING => c.pings += 1,
                        inst::READ => c.reads += 1,
                        inst::WRITE => c.writes += 1,
                        inst::SYNC_READ => c.sync_reads += 1,
                        inst::SYNC_WRITE => c.sync_writes += 1,
                        _ => {}
                    }
                    let answers = g.bus.handle(&p);
                    g.counts.status_sent += answers.len() as u64;
                    for (id, bytes) in answers {
                        let delay = g.bus.servo_mut(id).map_or(0, |s| s.return_delay_us());
                        if delay > 0 {
                            spin_for(Duration::from_micros(u64::from(delay)));
                        }
                        write_all(fd, &bytes);
                    }
                }
                Decoded::Incomplete => break,
                Decoded::Bad { skip, .. } => {
                    g.counts.bad_packets += 1;
                    buf.drain(..skip.min(buf.len()));
                }
            }
        }
        drop(g);
        if buf.len() > 64 * 1024 {
            buf.clear();
        }
    }
}

fn spin_for(d: Duration) {
    let until = Instant::now() + d;
    if d > Duration::from_micros(200) {
        std::thread::sleep(d - Duration::from_micros(100));
    }
    while Instant::now() < until {
        std::hint::spin_loop();
    }
}

fn write_all(fd: libc::c_int, mut bytes: &[u8]) {
    let until = Instant::now() + Duration::from_millis(50);
    while !bytes.is_empty() && Instant::now() < until {
        let n = write_some(fd, bytes);
        if n > 0 {
            bytes = &bytes[n as usize..];
        } else {
            wait(fd, libc::POLLOUT, Duration::from_micros(200));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_with_clear_errors() {
        assert_eq!(
            Fault::parse("3:overload@0.5").unwrap(),
            Fault {
                id: 3,
                kind: FaultKind::HardwareError(0x20),
                at_s: 0.5
            }
        );
        assert_eq!(
            Fault::parse("1:position=4.5@0").unwrap().kind,
            FaultKind::Position(4.5)
        );
        for bad in [
            "3overload@1",
            "3:hot@1",
            "x:silent@1",
            "3:silent@-1",
            "3:silent@nan",
        ] {
            let e = Fault::parse(bad).unwrap_err();
            assert!(e.starts_with(&format!("`{bad}`")), "{e}");
        }
    }
}
