//! `backend = "dynamixel"`: a [`Hardware`] that drives X-series servos over Protocol 2.0 on a
//! half-duplex serial bus. Per tick: one sync read of each servo's present current (or load),
//! velocity and position (10 bytes at address 126), then one sync write per goal register in
//! use (current, velocity or position, by each joint's operating mode; one in the usual case
//! where every joint has the same mode).
//!
//! Resources of a joint `name`: the sensors `name/position` (rad, 0 at count 2048),
//! `name/velocity` (rad/s), `name/effort` (N m, from the present current through the model's
//! torque constant, or from the present load), and one command, `name/goal_position`,
//! `name/goal_velocity` or `name/goal_effort`, by the joint's mode.
//!
//! Faults, latched (every later read returns the same error): a servo that sets the alert bit
//! (its Hardware Error Status is read and named), a status packet with an error field, and
//! `max_missed` sync reads in a row without a valid status packet from a servo (none, or a bad
//! CRC). A servo's sensors are fresh only in the ticks its status packet arrived, so the port's
//! `stale` guard sees the real replies.
//!
//! The safe state, per command: `limp` turns the servo's torque off; `hold` makes it hold the
//! position it last reported (switching it to position mode if it was in another); a fixed
//! `safe` value is sent in the joint's own mode.

use std::time::{Duration, Instant};

use super::budget::{Latency, Tick};
use super::packet::{BROADCAST, Decoded, HEADER, Packet, decode, error_name, inst, status_error};
use super::serial::{SerialPort, device_name, latency_timer_ms};
use super::table::{self, Mode, Model, addr};
use crate::hal::{Hardware, HwError, Resource};
use crate::joint_resources::{configured, joint_resources};
use crate::port::{CommandMode, SafePolicy};

mod start;

/// One servo of the bus, as the binding manifest declares it.
#[derive(Clone, Debug)]
pub struct Joint {
    pub id: u8,
    pub name: String,
    pub model: &'static Model,
    pub mode: Mode,
    /// The command's limit (port units of the mode), within the model's own; `None`: the
    /// model's (stall torque, no-load speed, one turn of position).
    pub limit: Option<(f64, f64)>,
}

/// The bus: device, speed and how patient to be.
#[derive(Clone, Debug)]
pub struct Options {
    pub device: String,
    pub baud: u32,
    /// How long a tick waits for the status packets of a sync read.
    pub timeout: Duration,
    /// This many sync reads in a row without a valid status packet from a servo are a fault.
    pub max_missed: u32,
    /// Written to every servo's Return Delay Time at start (2 us steps); `None` leaves it.
    pub return_delay_us: Option<u32>,
}

/// Link counters for the run report.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub sync_reads: u64,
    pub sync_writes: u64,
    pub status_packets: u64,
    pub missing: u64,
    /// The longest run of sync reads in a row one servo did not answer.
    pub longest_gap: u32,
    pub corrupt: u64,
    pub safe_frames: u64,
    /// From sending a sync read to the last status packet of the tick (ticks where all came).
    pub latency: Latency,
}

#[derive(Clone, Copy, Debug, Default)]
struct Present {
    effort: f64,
    velocity: f64,
    position: f64,
}

/// What a servo answered in this tick's sync read.
#[derive(Clone, Copy, Debug, Default)]
struct Reply {
    got: bool,
    error: u8,
    block: [u8; addr::PRESENT_BLOCK_LEN as usize],
}

pub struct DynamixelBus {
    opts: Options,
    joints: Vec<Joint>,
    resources: Vec<Resource>,
    port: SerialPort,
    /// Configured sensors: (joint, field 0 position / 1 velocity / 2 effort).
    sensors: Vec<(usize, usize)>,
    /// Configured commands: the joint of each.
    commands: Vec<usize>,
    policies: Vec<SafePolicy>,
    present: Vec<Present>,
    ever_read: Vec<bool>,
    replies: Vec<Reply>,
    missed: Vec<u32>,
    /// Why the last status packet of each servo was not used (for the fault message).
    last_problem: Vec<String>,
    return_delays_us: Vec<u32>,
    ids: Vec<u8>,
    tx: Vec<u8>,
    rx: Vec<u8>,
    fault: Option<String>,
    held: bool,
    /// The commanded servos' torque goes on with the first command, after its goals: a run
    /// that ends before it leaves them as activation left them, torque off.
    torque_pending: bool,
    /// Each servo's limit registers, as counts (read at activation).
    limits: Vec<start::Limits>,
    pub stats: Stats,
}

/// Largest byte count one tick's answers may take in the receive buffer.
const RX_MAX: usize = 64 * 1024;

fn rad_limit(j: &Joint) -> (f64, f64) {
    let own = match j.mode {
        Mode::Current => (-j.model.stall_torque, j.model.stall_torque),
        Mode::Velocity => (-j.model.no_load_speed, j.model.no_load_speed),
        // Position mode spans counts 0..=4095.
        Mode::Position => (table::position_rad(0), table::position_rad(4095)),
    };
    match j.limit {
        Some((lo, hi)) => (lo.max(own.0), hi.min(own.1)),
        None => own,
    }
}

fn command_mode(m: Mode) -> CommandMode {
    match m {
        Mode::Current => CommandMode::Effort,
        Mode::Velocity => CommandMode::Velocity,
        Mode::Position => CommandMode::Position,
    }
}

/// The resources a bus of `joints` offers, four per joint (three sensors, one command).
pub fn resources(joints: &[Joint]) -> Vec<Resource> {
    joints
        .iter()
        .flat_map(|j| joint_resources(&j.name, command_mode(j.mode), Some(rad_limit(j))))
        .collect()
}

/// Checks what a manifest declares: IDs 0..=252 and distinct, names distinct, modes the
/// model has, limits finite and ordered.
pub fn check(joints: &[Joint]) -> Result<(), String> {
    if joints.is_empty() {
        return Err("the bus needs at least one servo".into());
    }
    for (k, j) in joints.iter().enumerate() {
        if j.id > 252 {
            return Err(format!(
                "servo `{}`: ID {} is not a servo's (0..=252)",
                j.name, j.id
            ));
        }
        if let Some(o) = joints[..k].iter().find(|o| o.id == j.id) {
            return Err(format!(
                "servos `{}` and `{}` both have ID {}",
                o.name, j.name, j.id
            ));
        }
        if joints[..k].iter().any(|o| o.name == j.name) {
            return Err(format!("two servos are named `{}`", j.name));
        }
        if j.name.is_empty() || j.name.contains('/') {
            return Err(format!(
                "servo {}: a name must be non-empty and have no `/`, not `{}`",
                j.id, j.name
            ));
        }
        if !j.model.has_mode(j.mode) {
            return Err(format!(
                "servo `{}`: an {} has no {:?} mode",
                j.name, j.model.name, j.mode
            ));
        }
        if let Some((lo, hi)) = j.limit
            && !(lo.is_finite() && hi.is_finite() && lo < hi)
        {
            return Err(format!(
                "servo `{}`: `limit` must be two finite numbers [lo, hi] with lo < hi, not [{lo}, {hi}]",
                j.name
            ));
        }
    }
    Ok(())
}

impl DynamixelBus {
    /// Opens the device; nothing is sent until `activate`.
    pub fn open(opts: Options, joints: Vec<Joint>) -> Result<DynamixelBus, HwError> {
        check(&joints).map_err(HwError)?;
        let port = SerialPort::open(&opts.device, opts.baud)?;
        let n = joints.len();
        let joints_limits = joints.iter().map(|j| start::Limits::of(j.model)).collect();
        Ok(DynamixelBus {
            resources: resources(&joints),
            ids: joints.iter().map(|j| j.id).collect(),
            joints,
            opts,
            port,
            sensors: Vec::new(),
            commands: Vec::new(),
            policies: Vec::new(),
            present: vec![Present::default(); n],
            ever_read: vec![false; n],
            replies: vec![Reply::default(); n],
            missed: vec![0; n],
            last_problem: vec![String::new(); n],
            return_delays_us: vec![0; n],
            tx: Vec::with_capacity(256),
            rx: Vec::with_capacity(4096),
            fault: None,
            held: false,
            torque_pending: false,
            limits: joints_limits,
            stats: Stats::default(),
        })
    }

    fn label(&self, k: usize) -> String {
        format!("servo {} (`{}`)", self.joints[k].id, self.joints[k].name)
    }

    fn send(&mut self, p: &Packet) -> Result<(), HwError> {
        self.tx.clear();
        self.tx.extend_from_slice(&p.encode());
        self.port.write_all(&self.tx, Duration::from_millis(20))
    }

    /// One instruction to one servo and its status packet: (error field, data).
    fn ask(&mut self, k: usize, p: &Packet, timeout: Duration) -> Result<(u8, Vec<u8>), String> {
        self.port.discard_input();
        self.send(p).map_err(|e| e.0)?;
        let id = self.joints[k].id;
        let deadline = Instant::now() + timeout;
        self.rx.clear();
        let mut found: Option<Result<(u8, Vec<u8>), String>> = None;
        let mut scan = |buf: &[u8]| {
            let mut at = 0;
            while at < buf.len() {
                match decode(&buf[at..]) {
                    Decoded::Packet(q, used) => {
                        at += used;
                        if q.id == id
                            && let Some((e, d)) = q.status_parts()
                        {
                            found = Some(Ok((e, d.to_vec())));
                            return true;
                        }
                    }
                    Decoded::Incomplete => return false,
                    Decoded::Bad { skip, why } => {
                        found = Some(Err(format!("a bad status packet ({why})")));
                        at += skip;
                    }
                }
            }
            false
        };
        let ok = self
            .port
            .read_until(&mut self.rx, RX_MAX, deadline, &mut scan)
            .map_err(|e| e.0)?;
        match found {
            Some(Ok(r)) if ok => Ok(r),
            Some(Err(e)) => Err(e),
            _ => Err(format!(
                "no status packet within {} us",
                timeout.as_micros()
            )),
        }
    }

    fn write_reg(&mut self, k: usize, at: u16, data: &[u8]) -> Result<(), HwError> {
        let mut params = at.to_le_bytes().to_vec();
        params.extend_from_slice(data);
        let p = Packet::new(self.joints[k].id, inst::WRITE, params);
        match self.ask(k, &p, Duration::from_millis(200)) {
            Ok((0, _)) => Ok(()),
            Ok((e, _)) if e & status_error::ALERT != 0 => Err(HwError(self.alert_message(k))),
            Ok((e, _)) => Err(HwError(format!(
                "{} refused a write at address {at}: {}",
                self.label(k),
                error_name(e)
            ))),
            Err(e) => Err(HwError(format!(
                "{} did not confirm a write at address {at}: {e}",
                self.label(k)
            ))),
        }
    }

    fn read_reg(&mut self, k: usize, at: u16, n: u16) -> Result<(u8, Vec<u8>), String> {
        let mut params = at.to_le_bytes().to_vec();
        params.extend_from_slice(&n.to_le_bytes());
        let p = Packet::new(self.joints[k].id, inst::READ, params);
        let (e, d) = self.ask(k, &p, Duration::from_millis(200))?;
        if e & 0x7F != 0 {
            return Err(format!(
                "the read of address {at} was answered with {}",
                error_name(e)
            ));
        }
        if d.len() != usize::from(n) {
            return Err(format!("{} bytes where {n} were asked for", d.len()));
        }
        Ok((e, d))
    }

    /// The fault for a servo that set the alert bit: its Hardware Error Status, by name.
    fn alert_message(&mut self, k: usize) -> String {
        match self.read_reg(k, addr::HARDWARE_ERROR, 1) {
            Ok((_, d)) if !d.is_empty() && d[0] != 0 => format!(
                "{} reports a hardware error: {} (Hardware Error Status {:#04x}); the servo has turned its torque off",
                self.label(k),
                table::hardware_errors(d[0]).join(", "),
                d[0]
            ),
            Ok(_) => format!(
                "{} set the alert bit, but its Hardware Error Status reads 0",
                self.label(k)
            ),
            Err(e) => format!(
                "{} set the alert bit (a hardware error) and did not answer the read of its Hardware Error Status: {e}",
                self.label(k)
            ),
        }
    }

    /// Sends one sync write of `size`-byte values at `at` to the joints `ks`.
    fn sync_write(&mut self, at: u16, size: usize, ks: &[usize], value: &dyn Fn(usize) -> [u8; 4]) {
        if ks.is_empty() {
            return;
        }
        let mut params = Vec::with_capacity(4 + ks.len() * (1 + size));
        params.extend_from_slice(&at.to_le_bytes());
        params.extend_from_slice(&(size as u16).to_le_bytes());
        for &k in ks {
            params.push(self.joints[k].id);
            params.extend_from_slice(&value(k)[..size]);
        }
        let p = Packet::new(BROADCAST, inst::SYNC_WRITE, params);
        self.tx.clear();
        self.tx.extend_from_slice(&p.encode());
        // A write that cannot drain shows up as missing answers at the next read.
        let _ = self.port.write_all(&self.tx, Duration::from_millis(5));
        self.stats.sync_writes += 1;
    }

    /// The goal register, its size and its bytes for a command `v` (the mode's unit).
    fn goal(&self, k: usize, v: f64) -> (u16, usize, [u8; 4]) {
        let j = &self.joints[k];
        let lim = &self.limits[k];
        match j.mode {
            Mode::Position => {
                let c = table::position_counts(v).clamp(lim.min_position, lim.max_position);
                (addr::GOAL_POSITION, 4, c.to_le_bytes())
            }
            Mode::Velocity => {
                let c = table::velocity_counts(v).clamp(-lim.velocity, lim.velocity);
                (addr::GOAL_VELOCITY, 4, c.to_le_bytes())
            }
            Mode::Current => {
                let c = j.model.current_counts(v).unwrap_or(0);
                let c = lim.current.map_or(c, |m| c.clamp(-m, m));
                let b = c.to_le_bytes();
                (addr::GOAL_CURRENT, 2, [b[0], b[1], 0, 0])
            }
        }
    }

    /// Sends each joint in `ks` its command, one sync write per goal register.
    fn write_goals(&mut self, ks: &[usize], value_of: &dyn Fn(usize) -> f64) {
        for at in [addr::GOAL_CURRENT, addr::GOAL_VELOCITY, addr::GOAL_POSITION] {
            let group: Vec<usize> = ks
                .iter()
                .copied()
                .filter(|&k| self.goal(k, 0.0).0 == at)
                .collect();
            if group.is_empty() {
                continue;
            }
            let size = self.goal(group[0], 0.0).1;
            let bytes: Vec<[u8; 4]> = (0..self.joints.len())
                .map(|k| self.goal(k, value_of(k)).2)
                .collect();
            self.sync_write(at, size, &group, &|k| bytes[k]);
        }
    }

    /// One sync read: fills `replies`; returns when every servo answered or at the deadline.
    fn sync_read(&mut self) -> Result<(), HwError> {
        self.port.discard_input();
        let mut params = Vec::with_capacity(4 + self.ids.len());
        params.extend_from_slice(&addr::PRESENT_BLOCK.to_le_bytes());
        params.extend_from_slice(&addr::PRESENT_BLOCK_LEN.to_le_bytes());
        params.extend_from_slice(&self.ids);
        let p = Packet::new(BROADCAST, inst::SYNC_READ, params);
        self.send(&p)?;
        self.stats.sync_reads += 1;
        let t0 = Instant::now();
        let deadline = t0 + self.opts.timeout;
        for r in &mut self.replies {
            r.got = false;
        }
        self.rx.clear();
        let ids = &self.ids;
        let replies = &mut self.replies;
        let problems = &mut self.last_problem;
        let mut corrupt = 0u64;
        let mut at = 0usize;
        let mut scan = |buf: &[u8]| {
            while at < buf.len() {
                let rest = &buf[at..];
                match decode(rest) {
                    Decoded::Packet(q, used) => {
                        at += used;
                        if let (Some(k), Some((e, d))) =
                            (ids.iter().position(|&i| i == q.id), q.status_parts())
                        {
                            if d.len() == replies[k].block.len() || e & 0x7F != 0 {
                                let n = d.len().min(replies[k].block.len());
                                replies[k].block[..n].copy_from_slice(&d[..n]);
                                replies[k].error = e;
                                replies[k].got = true;
                            } else {
                                problems[k] = format!("a status packet of {} data bytes", d.len());
                            }
                        }
                    }
                    Decoded::Incomplete => break,
                    Decoded::Bad { skip, why } => {
                        corrupt += 1;
                        if let Some(h) = rest.windows(4).position(|w| w == HEADER)
                            && let Some(k) = rest
                                .get(h + 4)
                                .and_then(|id| ids.iter().position(|i| i == id))
                        {
                            problems[k] = format!("a status packet with {why}");
                        }
                        at += skip;
                    }
                }
            }
            replies.iter().all(|r| r.got)
        };
        let all = self
            .port
            .read_until(&mut self.rx, RX_MAX, deadline, &mut scan)?;
        self.stats.corrupt += corrupt;
        if all {
            self.stats.latency.record(t0.elapsed());
        }
        Ok(())
    }

    /// Turns this tick's replies into readings and faults.
    fn absorb(&mut self) -> Result<(), String> {
        let mut alerted = None;
        for k in 0..self.joints.len() {
            let r = self.replies[k];
            if !r.got {
                self.stats.missing += 1;
                self.missed[k] += 1;
                self.stats.longest_gap = self.stats.longest_gap.max(self.missed[k]);
                if self.last_problem[k].is_empty() {
                    self.last_problem[k] =
                        format!("none within {} us", self.opts.timeout.as_micros());
                }
                if self.missed[k] >= self.opts.max_missed {
                    return Err(format!(
                        "{}: no valid status packet in {} sync reads in a row (the last: {}); `max_missed` is {}",
                        self.label(k),
                        self.missed[k],
                        self.last_problem[k],
                        self.opts.max_missed
                    ));
                }
                continue;
            }
            self.stats.status_packets += 1;
            self.missed[k] = 0;
            self.last_problem[k].clear();
            if r.error & 0x7F != 0 {
                return Err(format!(
                    "{} answered the sync read with {}",
                    self.label(k),
                    error_name(r.error)
                ));
            }
            if r.error & status_error::ALERT != 0 && alerted.is_none() {
                alerted = Some(k);
            }
            let b = r.block;
            let j = &self.joints[k];
            self.present[k] = Present {
                effort: j.model.effort_nm(i16::from_le_bytes([b[0], b[1]])),
                velocity: table::velocity_rad_s(i32::from_le_bytes([b[2], b[3], b[4], b[5]])),
                position: table::position_rad(i32::from_le_bytes([b[6], b[7], b[8], b[9]])),
            };
            self.ever_read[k] = true;
        }
        if let Some(k) = alerted {
            return Err(self.alert_message(k));
        }
        Ok(())
    }

    /// The start-up warnings for a control rate: wire time and return delays against the
    /// period, the reply deadline against the period, and a USB adapter's latency timer.
    pub fn warnings_at(&self, rate_hz: f64) -> Vec<String> {
        let mut out = Vec::new();
        let mut writes = Vec::new();
        for at in [addr::GOAL_CURRENT, addr::GOAL_VELOCITY, addr::GOAL_POSITION] {
            let n = self
                .commands
                .iter()
                .filter(|&&k| self.goal(k, 0.0).0 == at)
                .count();
            if n > 0 {
                writes.push((if at == addr::GOAL_CURRENT { 2 } else { 4 }, n));
            }
        }
        let plan = Tick::plan(
            self.opts.baud,
            usize::from(addr::PRESENT_BLOCK_LEN),
            self.joints.len(),
            &writes,
            &self.return_delays_us,
        );
        out.extend(plan.warning(rate_hz, self.opts.baud, self.joints.len()));
        out.extend(self.limit_warnings());
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        if self.opts.timeout >= period {
            out.push(format!(
                "the reply deadline (`timeout_us` = {}) is not shorter than the period ({} us at {rate_hz} Hz): each missing status packet will also overrun the tick",
                self.opts.timeout.as_micros(),
                period.as_micros()
            ));
        }
        if let Some(ms) = latency_timer_ms(&self.opts.device)
            && ms > 1
        {
            out.push(format!(
                "`{}` is a USB serial adapter with a latency timer of {ms} ms: every reply waits that long; set it to 1 (`echo 1 > /sys/bus/usb-serial/devices/{}/latency_timer`)",
                self.opts.device,
                device_name(&self.opts.device)
            ));
        }
        out
    }
}

impl Hardware for DynamixelBus {
    fn describe(&self) -> &[Resource] {
        &self.resources
    }

    fn configure(&mut self, sensors: &[usize], commands: &[usize]) -> Result<(), HwError> {
        let c = configured(&self.resources, sensors, commands)?;
        (self.sensors, self.commands) = (c.sensors, c.commands);
        self.policies = self
            .commands
            .iter()
            .map(|&k| SafePolicy::default_for(command_mode(self.joints[k].mode)))
            .collect();
        Ok(())
    }

    fn safe_policies(&mut self, policies: &[SafePolicy]) {
        if policies.len() == self.policies.len() {
            self.policies = policies.to_vec();
        }
    }

    /// Pings every servo and checks its model and Hardware Error Status, reads its limits, sets
    /// the return delay if the manifest gives one, then for each commanded servo: torque off,
    /// its operating mode and a goal that does not move it. Torque goes on with the first
    /// command (`start`).
    fn activate(&mut self) -> Result<(), HwError> {
        self.start()
    }

    fn read(&mut self, _t: f64, values: &mut [f64], fresh: &mut [bool]) -> Result<(), HwError> {
        if let Some(f) = &self.fault {
            return Err(HwError(f.clone()));
        }
        self.sync_read()?;
        if let Err(f) = self.absorb() {
            self.fault = Some(f.clone());
            return Err(HwError(f));
        }
        for (i, &(k, field)) in self.sensors.iter().enumerate() {
            let p = self.present[k];
            values[i] = match field {
                0 => p.position,
                1 => p.velocity,
                _ => p.effort,
            };
            fresh[i] = self.replies[k].got;
        }
        Ok(())
    }

    fn write(&mut self, _t: f64, commands: &[f64]) -> Result<(), HwError> {
        let mut value = vec![0.0; self.joints.len()];
        for (j, &k) in self.commands.iter().enumerate() {
            value[k] = commands[j];
        }
        let ks = self.commands.clone();
        self.write_goals(&ks, &|k| value[k]);
        if self.torque_pending {
            self.sync_write(addr::TORQUE_ENABLE, 1, &ks, &|_| [1, 0, 0, 0]);
            self.torque_pending = false;
        }
        Ok(())
    }

    fn safe_stop(&mut self, commands: &[f64]) {
        self.stats.safe_frames += 1;
        if self.torque_pending {
            // Nothing was commanded: the servos are still torque off, as activation left them.
            return;
        }
        let mut limp = Vec::new();
        let mut hold_switch = Vec::new();
        let mut hold = Vec::new();
        let mut fixed = Vec::new();
        let mut value = vec![0.0; self.joints.len()];
        for (j, &k) in self.commands.iter().enumerate() {
            match self.policies[j] {
                SafePolicy::Limp => limp.push(k),
                SafePolicy::Hold => {
                    // The position it last reported. A servo that never reported: in position
                    // mode its last command; in another mode there is no position to hold,
                    // so limp.
                    let position_mode = self.joints[k].mode == Mode::Position;
                    if self.ever_read[k] {
                        value[k] = self.present[k].position;
                    } else if position_mode {
                        value[k] = commands[j];
                    } else {
                        limp.push(k);
                        continue;
                    }
                    if position_mode {
                        hold.push(k);
                    } else {
                        hold_switch.push(k);
                    }
                }
                SafePolicy::Value(_) => {
                    value[k] = commands[j];
                    fixed.push(k);
                }
            }
        }
        self.sync_write(addr::TORQUE_ENABLE, 1, &limp, &|_| [0; 4]);
        self.write_goals(&fixed, &|k| value[k]);
        self.write_goals(&hold, &|k| value[k]);
        if !hold_switch.is_empty() && !self.held {
            // Position mode is an EEPROM setting: torque off, mode, goal, torque on.
            self.sync_write(addr::TORQUE_ENABLE, 1, &hold_switch, &|_| [0; 4]);
            self.sync_write(addr::OPERATING_MODE, 1, &hold_switch, &|_| {
                [Mode::Position as u8, 0, 0, 0]
            });
            // Outside position mode the position counts whole turns; entering position mode the
            // servo re-bases it to one turn, so the goal is the reading modulo a turn.
            let goals: Vec<[u8; 4]> = (0..self.joints.len())
                .map(|k| {
                    let c = table::position_counts(value[k]).rem_euclid(4096);
                    c.clamp(self.limits[k].min_position, self.limits[k].max_position)
                        .to_le_bytes()
                })
                .collect();
            self.sync_write(addr::GOAL_POSITION, 4, &hold_switch, &|k| goals[k]);
            self.sync_write(addr::TORQUE_ENABLE, 1, &hold_switch, &|_| [1, 0, 0, 0]);
            self.held = true;
        }
    }

    fn warnings(&self, rate_hz: f64) -> Vec<String> {
        self.warnings_at(rate_hz)
    }

    fn status(&self) -> String {
        let s = &self.stats;
        let q = |x| {
            s.latency
                .quantile_us(x)
                .map_or("-".into(), |v| v.to_string())
        };
        format!(
            "dynamixel    {} servos at {} bit/s: {} sync reads, {} sync writes, {} status packets, {} missing (at most {} in a row), {} corrupt\n\
             reply        median {} us, p99 {} us (a sync read sent to its last status packet)",
            self.joints.len(),
            self.opts.baud,
            s.sync_reads,
            s.sync_writes,
            s.status_packets,
            s.missing,
            s.longest_gap,
            s.corrupt,
            q(0.5),
            q(0.99)
        )
    }
}
