//! The control tables of the Dynamixel models Spinal drives, in one place: the addresses of the
//! registers a tick reads and writes, and the units of their counts (from ROBOTIS's e-manual
//! pages for each model, Protocol 2.0 firmware).
//!
//! A tick reads one block, `PRESENT_BLOCK` (10 bytes from address 126: current or load, 2
//! bytes; velocity, 4; position, 4), with one sync read, and writes one goal register (current,
//! velocity or position, by the joint's operating mode) with one sync write.

use std::f64::consts::PI;

/// Registers common to the X series (address, size in bytes).
pub mod addr {
    pub const MODEL_NUMBER: u16 = 0;
    pub const FIRMWARE: u16 = 6;
    pub const ID: u16 = 7;
    pub const BAUD_RATE: u16 = 8;
    pub const RETURN_DELAY: u16 = 9;
    pub const OPERATING_MODE: u16 = 11;
    /// Limits (EEPROM): current (XM only, 2 bytes), velocity, the position range (4 bytes).
    pub const CURRENT_LIMIT: u16 = 38;
    pub const VELOCITY_LIMIT: u16 = 44;
    pub const MAX_POSITION_LIMIT: u16 = 48;
    pub const MIN_POSITION_LIMIT: u16 = 52;
    pub const TORQUE_ENABLE: u16 = 64;
    pub const HARDWARE_ERROR: u16 = 70;
    pub const GOAL_CURRENT: u16 = 102;
    pub const GOAL_VELOCITY: u16 = 104;
    pub const GOAL_POSITION: u16 = 116;
    /// Present current (XM) or load (XL), velocity and position, read as one block.
    pub const PRESENT_BLOCK: u16 = 126;
    pub const PRESENT_BLOCK_LEN: u16 = 10;
}

/// An operating mode (the value of `OPERATING_MODE`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Current = 0,
    Velocity = 1,
    Position = 3,
}

/// One servo model: its identity, what it can do and the units of its counts.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: &'static str,
    /// The value of its `MODEL_NUMBER` register (a ping's answer).
    pub number: u16,
    /// The operating modes it has (the XL430 has no current control).
    pub modes: &'static [Mode],
    /// A `PRESENT_BLOCK` current count in A (XM430: present current), or `None` where the first
    /// two bytes are a load in 0.1 % of the rated torque (XL430).
    pub amps_per_count: Option<f64>,
    /// Torque per ampere (N m/A), the line through the datasheet's stall point at 12 V: the
    /// servo's effort from its current. For a load model, the stall torque (N m) its 100 % means.
    pub torque_constant: f64,
    /// Stall torque at 12 V (N m): the largest effort a command may ask for.
    pub stall_torque: f64,
    /// No-load speed at 12 V (rad/s).
    pub no_load_speed: f64,
    /// Factory values of the limit registers: Velocity Limit (counts) and, where the model
    /// has one, Current Limit (counts).
    pub velocity_limit: i32,
    pub current_limit: Option<i16>,
}

/// ROBOTIS XM430-W350: 4.1 N m stall torque at 2.3 A (12 V): 1.78 N m/A; current 2.69 mA per
/// count; 46 rev/min without load.
pub const XM430_W350: Model = Model {
    name: "XM430-W350",
    number: 1020,
    modes: &[Mode::Current, Mode::Velocity, Mode::Position],
    amps_per_count: Some(0.00269),
    torque_constant: 4.1 / 2.3,
    stall_torque: 4.1,
    no_load_speed: 46.0 * 2.0 * PI / 60.0,
    velocity_limit: 200,
    current_limit: Some(1193),
};

/// ROBOTIS XL430-W250: 1.5 N m stall torque at 12 V; present load in 0.1 % steps; no current
/// control; 57 rev/min without load.
pub const XL430_W250: Model = Model {
    name: "XL430-W250",
    number: 1060,
    modes: &[Mode::Velocity, Mode::Position],
    amps_per_count: None,
    torque_constant: 1.5,
    stall_torque: 1.5,
    no_load_speed: 57.0 * 2.0 * PI / 60.0,
    velocity_limit: 265,
    current_limit: None,
};

/// Every model a manifest may name.
pub const MODELS: [&Model; 2] = [&XM430_W350, &XL430_W250];

/// The model a manifest names, or a message listing the known ones.
pub fn model(name: &str) -> Result<&'static Model, String> {
    MODELS
        .iter()
        .copied()
        .find(|m| m.name == name)
        .ok_or_else(|| {
            let known: Vec<&str> = MODELS.iter().map(|m| m.name).collect();
            format!(
                "no Dynamixel model `{name}`; the known ones are {}",
                known.join(", ")
            )
        })
}

/// Position: 4096 counts per turn, 2048 at the joint's zero.
pub const COUNTS_PER_TURN: f64 = 4096.0;
pub const CENTRE: i32 = 2048;
/// Velocity: 0.229 rev/min per count.
pub const RPM_PER_COUNT: f64 = 0.229;

pub fn position_rad(counts: i32) -> f64 {
    (f64::from(counts) - f64::from(CENTRE)) * 2.0 * PI / COUNTS_PER_TURN
}

/// The count of an angle, saturating at the register's range (a non-finite angle is 0 rad).
pub fn position_counts(rad: f64) -> i32 {
    let rad = if rad.is_finite() { rad } else { 0.0 };
    ((rad * COUNTS_PER_TURN / (2.0 * PI)).round() + f64::from(CENTRE)) as i32
}

pub fn velocity_rad_s(counts: i32) -> f64 {
    f64::from(counts) * RPM_PER_COUNT * 2.0 * PI / 60.0
}

pub fn velocity_counts(rad_s: f64) -> i32 {
    (rad_s * 60.0 / (2.0 * PI * RPM_PER_COUNT)).round() as i32
}

impl Model {
    /// The effort (N m) the first two bytes of `PRESENT_BLOCK` stand for.
    pub fn effort_nm(&self, counts: i16) -> f64 {
        match self.amps_per_count {
            Some(a) => f64::from(counts) * a * self.torque_constant,
            None => f64::from(counts) * 0.001 * self.torque_constant,
        }
    }

    /// The goal current count for an effort (N m); `None` for a model without current control.
    pub fn current_counts(&self, effort_nm: f64) -> Option<i16> {
        let a = self.amps_per_count?;
        let c = (effort_nm / self.torque_constant / a).round();
        Some(c.clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16)
    }

    pub fn has_mode(&self, mode: Mode) -> bool {
        self.modes.contains(&mode)
    }
}

/// The names of the bits set in a `HARDWARE_ERROR` value (X series: bit 0 input voltage, 2
/// overheating, 3 motor encoder, 4 electrical shock, 5 overload).
pub fn hardware_errors(bits: u8) -> Vec<&'static str> {
    const NAMES: [(u8, &str); 5] = [
        (0, "input voltage error"),
        (2, "overheating error"),
        (3, "motor encoder error"),
        (4, "electrical shock error"),
        (5, "overload error"),
    ];
    NAMES
        .iter()
        .filter(|(b, _)| bits & (1 << b) != 0)
        .map(|(_, n)| *n)
        .collect()
}

/// The baud rate a `BAUD_RATE` register value selects (bit/s).
pub fn baud(code: u8) -> Option<u32> {
    match code {
        0 => Some(9_600),
        1 => Some(57_600),
        2 => Some(115_200),
        3 => Some(1_000_000),
        4 => Some(2_000_000),
        5 => Some(3_000_000),
        6 => Some(4_000_000),
        7 => Some(4_500_000),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_round_trip_and_mean_what_the_datasheets_say() {
        assert_eq!(position_counts(0.0), 2048);
        // Readings and angles at the ends of the register do not overflow.
        assert!(position_rad(i32::MIN).is_finite() && position_rad(i32::MAX) > 0.0);
        assert_eq!(position_counts(1e30), i32::MAX);
        assert_eq!(position_counts(f64::NAN), 2048);
        assert!((position_rad(3072) - PI / 2.0).abs() < 1e-12);
        for c in [0, 1, 2047, 2048, 4095] {
            assert_eq!(position_counts(position_rad(c)), c);
        }
        // 0.229 rev/min: 100 counts = 22.9 rev/min = 2.398 rad/s.
        assert!((velocity_rad_s(100) - 2.398).abs() < 1e-3);
        assert_eq!(velocity_counts(velocity_rad_s(-37)), -37);
        // XM430: 1 A is 372 counts (2.69 mA each) and 1.78 N m.
        let m = &XM430_W350;
        assert!((m.effort_nm(372) - 1.7835).abs() < 2e-3);
        assert_eq!(m.current_counts(m.effort_nm(372)), Some(372));
        assert_eq!(XL430_W250.current_counts(1.0), None);
        // XL430: 1000 counts = 100 % of its 1.5 N m.
        assert!((XL430_W250.effort_nm(1000) - 1.5).abs() < 1e-12);
        assert!(!XL430_W250.has_mode(Mode::Current));
    }

    #[test]
    fn models_and_error_bits_by_name() {
        assert_eq!(model("XM430-W350").unwrap().number, 1020);
        let e = model("XM430").unwrap_err();
        assert!(e.contains("XM430-W350, XL430-W250"), "{e}");
        assert_eq!(
            hardware_errors(0b10_0001),
            ["input voltage error", "overload error"]
        );
        assert!(hardware_errors(0b10).is_empty(), "bit 1 is unused");
        assert_eq!(baud(3), Some(1_000_000));
        assert_eq!(baud(8), None);
    }
}
