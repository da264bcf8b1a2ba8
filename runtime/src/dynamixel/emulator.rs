//! An emulated bus of X-series servos, for testing a master without hardware: each servo keeps
//! its control table as bytes and answers what a master sends (ping, read, write, sync read,
//! sync write) as the servo's firmware does, with a hardware-error register and a simple motor
//! model, so that a commanded position settles. Faults can be injected per servo: silence, a
//! corrupted CRC, a hardware error.
//!
//! What the model is: in position mode the joint turns toward its goal at a speed proportional
//! to the error, up to the model's no-load speed; in velocity mode at the goal velocity; in
//! current mode it accelerates with the commanded torque against viscous friction. It moves
//! only with torque on. Present current (or load) is the torque the model uses.

use super::packet::{BROADCAST, Packet, inst, status_error};
use super::table::{self, Mode, Model, addr};

/// How big an emulated control table is (the X series' registers up to the present
/// temperature, 146).
const TABLE_LEN: usize = 160;

/// An injected fault of one servo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Injected {
    /// It answers nothing.
    Silent,
    /// Its status packets carry a wrong CRC.
    BadCrc,
}

/// One emulated servo.
#[derive(Clone, Debug)]
pub struct Servo {
    pub id: u8,
    pub model: &'static Model,
    table: Vec<u8>,
    /// Joint angle (rad, 0 = centre) and velocity (rad/s).
    pub angle: f64,
    pub velocity: f64,
    /// The torque the model applies (N m).
    pub torque: f64,
    pub fault: Option<Injected>,
    /// Reported instead of `angle` (an injected implausible reading).
    pub forced_angle: Option<f64>,
}

impl Servo {
    pub fn new(id: u8, model: &'static Model) -> Servo {
        let mut s = Servo {
            id,
            model,
            table: vec![0; TABLE_LEN],
            angle: 0.0,
            velocity: 0.0,
            torque: 0.0,
            fault: None,
            forced_angle: None,
        };
        s.put(addr::MODEL_NUMBER, &model.number.to_le_bytes());
        s.put(addr::FIRMWARE, &[46]);
        s.put(addr::ID, &[id]);
        s.put(addr::BAUD_RATE, &[3]);
        s.put(addr::RETURN_DELAY, &[250]);
        s.put(addr::OPERATING_MODE, &[Mode::Position as u8]);
        s.put(addr::VELOCITY_LIMIT, &model.velocity_limit.to_le_bytes());
        if let Some(c) = model.current_limit {
            s.put(addr::CURRENT_LIMIT, &c.to_le_bytes());
        }
        s.put(addr::MAX_POSITION_LIMIT, &4095i32.to_le_bytes());
        s.put(addr::MIN_POSITION_LIMIT, &0i32.to_le_bytes());
        s.put(
            addr::GOAL_POSITION,
            &table::position_counts(0.0).to_le_bytes(),
        );
        s.refresh();
        s
    }

    fn put(&mut self, at: u16, bytes: &[u8]) {
        let at = usize::from(at);
        self.table[at..at + bytes.len()].copy_from_slice(bytes);
    }

    fn get(&self, at: u16, n: usize) -> &[u8] {
        let at = usize::from(at);
        &self.table[at..at + n]
    }

    fn i32_at(&self, at: u16) -> i32 {
        let b = self.get(at, 4);
        i32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }

    pub fn torque_on(&self) -> bool {
        self.get(addr::TORQUE_ENABLE, 1)[0] == 1
    }

    /// Latches hardware-error bits (the alert bit of every later status packet); a servo with
    /// an error turns its torque off, as the firmware's shutdown does.
    pub fn set_hardware_error(&mut self, bits: u8) {
        let now = self.get(addr::HARDWARE_ERROR, 1)[0] | bits;
        self.put(addr::HARDWARE_ERROR, &[now]);
        self.put(addr::TORQUE_ENABLE, &[0]);
    }

    fn error_field(&self) -> u8 {
        if self.get(addr::HARDWARE_ERROR, 1)[0] != 0 {
            status_error::ALERT
        } else {
            0
        }
    }

    /// Writes the present registers from the motor state.
    fn refresh(&mut self) {
        let load: i16 = match self.model.amps_per_count {
            Some(a) => (self.torque / self.model.torque_constant / a).round() as i16,
            None => (self.torque / self.model.torque_constant * 1000.0).round() as i16,
        };
        self.put(addr::PRESENT_BLOCK, &load.to_le_bytes());
        self.put(
            addr::PRESENT_BLOCK + 2,
            &table::velocity_counts(self.velocity).to_le_bytes(),
        );
        self.put(
            addr::PRESENT_BLOCK + 6,
            &table::position_counts(self.forced_angle.unwrap_or(self.angle)).to_le_bytes(),
        );
    }

    /// A write of `data` at `at`: the error field of its answer (0: done).
    fn write(&mut self, at: u16, data: &[u8]) -> u8 {
        let end = usize::from(at) + data.len();
        if end > TABLE_LEN || data.is_empty() {
            return status_error::DATA_LENGTH;
        }
        let eeprom = usize::from(at) < usize::from(addr::TORQUE_ENABLE);
        if eeprom && self.torque_on() {
            return status_error::ACCESS;
        }
        if at == addr::OPERATING_MODE {
            let ok = [Mode::Current, Mode::Velocity, Mode::Position]
                .iter()
                .any(|&m| m as u8 == data[0] && self.model.has_mode(m));
            if !ok {
                return status_error::DATA_RANGE;
            }
        }
        if at == addr::TORQUE_ENABLE && data[0] > 1 {
            return status_error::DATA_RANGE;
        }
        if !self.goal_in_range(at, data) {
            return status_error::DATA_RANGE;
        }
        // A servo with a latched hardware error keeps its torque off until it is rebooted.
        if at == addr::TORQUE_ENABLE && data[0] == 1 && self.hardware_error() != 0 {
            return 0;
        }
        let to_position = at == addr::OPERATING_MODE
            && data[0] == Mode::Position as u8
            && self.mode() != Some(Mode::Position);
        self.put(at, data);
        if to_position {
            // Entering position mode, Present Position is re-based to one turn.
            let c = table::position_counts(self.angle).rem_euclid(4096);
            self.angle = table::position_rad(c);
        }
        0
    }

    /// Goals beyond the limit registers are a range error (as the firmware answers).
    fn goal_in_range(&self, at: u16, data: &[u8]) -> bool {
        let i32_of =
            |d: &[u8]| (d.len() >= 4).then(|| i32::from_le_bytes([d[0], d[1], d[2], d[3]]));
        match at {
            addr::GOAL_POSITION => i32_of(data).is_none_or(|c| {
                c >= self.i32_at(addr::MIN_POSITION_LIMIT)
                    && c <= self.i32_at(addr::MAX_POSITION_LIMIT)
            }),
            addr::GOAL_VELOCITY => i32_of(data).is_none_or(|c| {
                c.unsigned_abs() <= self.i32_at(addr::VELOCITY_LIMIT).unsigned_abs()
            }),
            addr::GOAL_CURRENT if data.len() >= 2 && self.model.current_limit.is_some() => {
                let b = self.get(addr::CURRENT_LIMIT, 2);
                let limit = i16::from_le_bytes([b[0], b[1]]).unsigned_abs();
                i16::from_le_bytes([data[0], data[1]]).unsigned_abs() <= limit
            }
            _ => true,
        }
    }

    pub fn hardware_error(&self) -> u8 {
        self.get(addr::HARDWARE_ERROR, 1)[0]
    }

    /// Return Delay Time in us (the register counts 2 us steps).
    pub fn return_delay_us(&self) -> u32 {
        u32::from(self.get(addr::RETURN_DELAY, 1)[0]) * 2
    }

    pub fn set_return_delay_us(&mut self, us: u32) {
        self.put(addr::RETURN_DELAY, &[(us / 2).min(254) as u8]);
    }

    pub fn goal_position_counts(&self) -> i32 {
        self.i32_at(addr::GOAL_POSITION)
    }

    pub fn goal_velocity_counts(&self) -> i32 {
        self.i32_at(addr::GOAL_VELOCITY)
    }

    pub fn goal_current_counts(&self) -> i16 {
        let b = self.get(addr::GOAL_CURRENT, 2);
        i16::from_le_bytes([b[0], b[1]])
    }

    pub fn mode(&self) -> Option<Mode> {
        match self.get(addr::OPERATING_MODE, 1)[0] {
            0 => Some(Mode::Current),
            1 => Some(Mode::Velocity),
            3 => Some(Mode::Position),
            _ => None,
        }
    }

    /// The motor model over `dt` seconds.
    pub fn advance(&mut self, dt: f64) {
        let vmax = self.model.no_load_speed;
        let (velocity, torque) = if !self.torque_on() {
            (0.0, 0.0)
        } else {
            match self.mode() {
                Some(Mode::Position) => {
                    let goal = table::position_rad(self.i32_at(addr::GOAL_POSITION));
                    let err = goal - self.angle;
                    let v = (err / 0.05).clamp(-vmax, vmax);
                    let t = (err / 0.1).clamp(-1.0, 1.0) * self.model.stall_torque;
                    (v, t)
                }
                Some(Mode::Velocity) => {
                    let v = table::velocity_rad_s(self.i32_at(addr::GOAL_VELOCITY));
                    (v.clamp(-vmax, vmax), 0.0)
                }
                Some(Mode::Current) => {
                    let b = self.get(addr::GOAL_CURRENT, 2);
                    let c = i16::from_le_bytes([b[0], b[1]]);
                    let t = self.model.effort_nm(c);
                    // Inertia 1e-3 kg m², friction stall torque / no-load speed.
                    let friction = self.model.stall_torque / vmax;
                    let v = self.velocity + dt * (t - friction * self.velocity) / 1e-3;
                    (v.clamp(-vmax, vmax), t)
                }
                None => (0.0, 0.0),
            }
        };
        self.velocity = velocity;
        self.torque = torque;
        self.angle += velocity * dt;
        self.refresh();
    }
}

/// A bus of servos and what it answers.
#[derive(Clone, Debug, Default)]
pub struct Bus {
    pub servos: Vec<Servo>,
}

impl Bus {
    pub fn new(servos: Vec<Servo>) -> Bus {
        Bus { servos }
    }

    pub fn servo_mut(&mut self, id: u8) -> Option<&mut Servo> {
        self.servos.iter_mut().find(|s| s.id == id)
    }

    /// The status packets (sender's ID and wire bytes, in the order the servos send them) that
    /// answer one instruction packet.
    pub fn handle(&mut self, p: &Packet) -> Vec<(u8, Vec<u8>)> {
        let mut out = Vec::new();
        match p.instruction {
            inst::PING => {
                for s in self
                    .servos
                    .iter()
                    .filter(|s| p.id == BROADCAST || s.id == p.id)
                {
                    let mut data = s.model.number.to_le_bytes().to_vec();
                    data.push(s.get(addr::FIRMWARE, 1)[0]);
                    answer(s, s.error_field(), &data, &mut out);
                }
            }
            inst::READ | inst::WRITE if p.id == BROADCAST => {}
            inst::READ => {
                if let Some(s) = self.servos.iter().find(|s| s.id == p.id) {
                    match parse_read(&p.params) {
                        Some((at, n)) if usize::from(at) + n <= TABLE_LEN => {
                            answer(s, s.error_field(), s.get(at, n), &mut out);
                        }
                        _ => answer(s, status_error::DATA_LENGTH, &[], &mut out),
                    }
                }
            }
            inst::WRITE => {
                if let Some(s) = self.servos.iter_mut().find(|s| s.id == p.id) {
                    let e = if p.params.len() < 3 {
                        status_error::DATA_LENGTH
                    } else {
                        let at = u16::from_le_bytes([p.params[0], p.params[1]]);
                        s.write(at, &p.params[2..])
                    };
                    let e = if e == 0 { s.error_field() } else { e };
                    answer(s, e, &[], &mut out);
                }
            }
            inst::SYNC_READ => {
                let fits = |&(at, n): &(u16, usize)| usize::from(at) + n <= TABLE_LEN;
                if let Some((at, n)) = parse_read(&p.params).filter(fits) {
                    for &id in &p.params[4..] {
                        if let Some(s) = self.servos.iter().find(|s| s.id == id) {
                            answer(s, s.error_field(), s.get(at, n), &mut out);
                        }
                    }
                }
            }
            inst::SYNC_WRITE => {
                if let Some((at, n)) = parse_read(&p.params).filter(|&(_, n)| n > 0) {
                    for chunk in p.params[4..].chunks_exact(n + 1) {
                        if let Some(s) = self.servos.iter_mut().find(|s| s.id == chunk[0]) {
                            s.write(at, &chunk[1..]);
                        }
                    }
                }
            }
            _ => {
                if let Some(s) = self.servos.iter().find(|s| s.id == p.id) {
                    answer(s, status_error::INSTRUCTION, &[], &mut out);
                }
            }
        }
        out
    }

    pub fn advance(&mut self, dt: f64) {
        for s in &mut self.servos {
            s.advance(dt);
        }
    }
}

/// An address and a length, as read, sync read and sync write begin.
fn parse_read(params: &[u8]) -> Option<(u16, usize)> {
    (params.len() >= 4).then(|| {
        (
            u16::from_le_bytes([params[0], params[1]]),
            usize::from(u16::from_le_bytes([params[2], params[3]])),
        )
    })
}

/// `s`'s status packet, unless it is silent; with a corrupted CRC if it is told to.
fn answer(s: &Servo, error: u8, data: &[u8], out: &mut Vec<(u8, Vec<u8>)>) {
    match s.fault {
        Some(Injected::Silent) => {}
        Some(Injected::BadCrc) => {
            let mut w = Packet::status(s.id, error, data).encode();
            let n = w.len();
            w[n - 1] ^= 0x5A;
            out.push((s.id, w));
        }
        None => out.push((s.id, Packet::status(s.id, error, data).encode())),
    }
}

#[cfg(test)]
mod tests {
    use super::super::packet::{Decoded, decode};
    use super::super::table::XM430_W350;
    use super::*;

    fn status(w: &[u8]) -> Packet {
        match decode(w) {
            Decoded::Packet(p, _) => p,
            other => panic!("{other:?}"),
        }
    }

    fn write(id: u8, at: u16, data: &[u8]) -> Packet {
        let mut params = at.to_le_bytes().to_vec();
        params.extend_from_slice(data);
        Packet::new(id, inst::WRITE, params)
    }

    #[test]
    fn a_position_settles_and_a_sync_read_reports_it() {
        let mut bus = Bus::new(vec![Servo::new(1, &XM430_W350), Servo::new(2, &XM430_W350)]);
        let ping = bus.handle(&Packet::new(BROADCAST, inst::PING, vec![]));
        assert_eq!(ping.len(), 2);
        assert_eq!(
            status(&ping[0].1).status_parts(),
            Some((0, &[0xFC, 0x03, 46][..]))
        );
        for id in [1, 2] {
            let r = bus.handle(&write(id, addr::TORQUE_ENABLE, &[1]));
            assert_eq!(status(&r[0].1).status_parts().unwrap().0, 0);
        }
        // Goal 3072 (+90°) for servo 1 by sync write; servo 2 stays at the centre.
        let mut params = addr::GOAL_POSITION.to_le_bytes().to_vec();
        params.extend_from_slice(&4u16.to_le_bytes());
        params.push(1);
        params.extend_from_slice(&3072i32.to_le_bytes());
        assert!(
            bus.handle(&Packet::new(BROADCAST, inst::SYNC_WRITE, params))
                .is_empty()
        );
        for _ in 0..1000 {
            bus.advance(0.001);
        }
        let mut params = addr::PRESENT_BLOCK.to_le_bytes().to_vec();
        params.extend_from_slice(&addr::PRESENT_BLOCK_LEN.to_le_bytes());
        params.extend_from_slice(&[1, 2]);
        let r = bus.handle(&Packet::new(BROADCAST, inst::SYNC_READ, params));
        assert_eq!(r.len(), 2);
        let p = status(&r[0].1);
        let (_, d) = p.status_parts().unwrap();
        let pos = i32::from_le_bytes([d[6], d[7], d[8], d[9]]);
        assert!((pos - 3072).abs() <= 1, "{pos}");
        assert_eq!(status(&r[1].1).id, 2);
    }

    #[test]
    fn errors_faults_and_the_rules_of_the_table() {
        let mut bus = Bus::new(vec![Servo::new(1, &XM430_W350)]);
        bus.handle(&write(1, addr::TORQUE_ENABLE, &[1]));
        let r = bus.handle(&write(1, addr::OPERATING_MODE, &[0]));
        assert_eq!(
            status(&r[0].1).status_parts().unwrap().0,
            status_error::ACCESS
        );
        bus.servo_mut(1).unwrap().set_hardware_error(1 << 5);
        let mut params = addr::HARDWARE_ERROR.to_le_bytes().to_vec();
        params.extend_from_slice(&1u16.to_le_bytes());
        let r = bus.handle(&Packet::new(1, inst::READ, params.clone()));
        let p = status(&r[0].1);
        assert_eq!(p.status_parts(), Some((status_error::ALERT, &[0x20][..])));
        assert!(!bus.servos[0].torque_on(), "an error turns the torque off");
        bus.servo_mut(1).unwrap().fault = Some(Injected::BadCrc);
        let r = bus.handle(&Packet::new(1, inst::READ, params.clone()));
        assert!(matches!(decode(&r[0].1), Decoded::Bad { .. }));
        bus.servo_mut(1).unwrap().fault = Some(Injected::Silent);
        assert!(bus.handle(&Packet::new(1, inst::READ, params)).is_empty());
        let xl = Servo::new(3, &super::super::table::XL430_W250);
        let mut bus = Bus::new(vec![xl]);
        let r = bus.handle(&write(3, addr::OPERATING_MODE, &[0]));
        assert_eq!(
            status(&r[0].1).status_parts().unwrap().0,
            status_error::DATA_RANGE,
            "an XL430 has no current mode"
        );
    }
}
