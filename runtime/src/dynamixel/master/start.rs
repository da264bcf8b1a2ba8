//! Activation of the Dynamixel bus: who is there, what it can do, and a start that moves
//! nothing. Every step is a single-servo instruction that the servo confirms; the first refusal
//! or silence ends the start with a message, and no servo has its torque on by then (torque
//! goes on with the first command, after its goals).

use std::time::Duration;

use super::super::packet::{Packet, inst};
use super::super::table::{self, Mode, Model, addr};
use super::DynamixelBus;
use crate::hal::HwError;

/// A servo's limit registers, in counts: goals are clamped to them (a goal beyond one is a
/// range error the servo answers to nobody in a sync write, and the servo keeps its old goal).
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    pub velocity: i32,
    pub current: Option<i16>,
    pub min_position: i32,
    pub max_position: i32,
}

impl Limits {
    /// The factory values of a model.
    pub fn of(model: &Model) -> Limits {
        Limits {
            velocity: model.velocity_limit,
            current: model.current_limit,
            min_position: 0,
            max_position: 4095,
        }
    }
}

fn i32_of(d: &[u8]) -> i32 {
    i32::from_le_bytes([d[0], d[1], d[2], d[3]])
}

impl DynamixelBus {
    pub(super) fn start(&mut self) -> Result<(), HwError> {
        let device = self.opts.device.clone();
        for k in 0..self.joints.len() {
            let id = self.joints[k].id;
            let ping = Packet::new(id, inst::PING, vec![]);
            let mut answer = Err(String::new());
            for _ in 0..3 {
                answer = self.ask(k, &ping, Duration::from_millis(100));
                if answer.is_ok() {
                    break;
                }
            }
            let (_, d) = answer.map_err(|e| {
                HwError(format!(
                    "{} does not answer a ping on `{device}` at {} bit/s ({e}); no command was sent",
                    self.label(k),
                    self.opts.baud
                ))
            })?;
            let number = u16::from_le_bytes([
                d.first().copied().unwrap_or(0),
                d.get(1).copied().unwrap_or(0),
            ]);
            let want = self.joints[k].model;
            if number != want.number {
                let is = table::MODELS
                    .iter()
                    .find(|m| m.number == number)
                    .map_or(format!("model number {number}"), |m| {
                        format!("an {} (model number {number})", m.name)
                    });
                return Err(HwError(format!(
                    "{} is {is}, but the manifest says {} ({}); no command was sent",
                    self.label(k),
                    want.name,
                    want.number
                )));
            }
            let (_, e) = self.read_reg(k, addr::HARDWARE_ERROR, 1).map_err(HwError)?;
            if e[0] != 0 {
                return Err(HwError(format!(
                    "{} reports a hardware error before the start: {} (Hardware Error Status {:#04x}); reboot it and check the cause; no command was sent",
                    self.label(k),
                    table::hardware_errors(e[0]).join(", "),
                    e[0]
                )));
            }
            self.limits[k] = self
                .read_limits(k)
                .map_err(|e| HwError(format!("{}: its limit registers: {e}", self.label(k))))?;
        }
        let mut commanded = self.commands.clone();
        commanded.sort_unstable();
        commanded.dedup();
        for k in 0..self.joints.len() {
            if let Some(us) = self.opts.return_delay_us {
                self.write_reg(k, addr::TORQUE_ENABLE, &[0])?;
                self.write_reg(k, addr::RETURN_DELAY, &[(us / 2).min(254) as u8])?;
            }
            let (_, d) = self.read_reg(k, addr::RETURN_DELAY, 1).map_err(HwError)?;
            self.return_delays_us[k] = u32::from(d[0]) * 2;
        }
        for &k in &commanded {
            self.write_reg(k, addr::TORQUE_ENABLE, &[0])?;
            self.write_reg(k, addr::OPERATING_MODE, &[self.joints[k].mode as u8])?;
            let (_, d) = self
                .read_reg(k, addr::PRESENT_BLOCK + 6, 4)
                .map_err(HwError)?;
            let lim = &self.limits[k];
            let here = i32_of(&d).clamp(lim.min_position, lim.max_position);
            match self.joints[k].mode {
                Mode::Position => self.write_reg(k, addr::GOAL_POSITION, &here.to_le_bytes())?,
                Mode::Velocity => self.write_reg(k, addr::GOAL_VELOCITY, &0i32.to_le_bytes())?,
                Mode::Current => self.write_reg(k, addr::GOAL_CURRENT, &0i16.to_le_bytes())?,
            }
        }
        self.torque_pending = !commanded.is_empty();
        Ok(())
    }

    fn read_limits(&mut self, k: usize) -> Result<Limits, String> {
        let model = self.joints[k].model;
        let (_, v) = self.read_reg(k, addr::VELOCITY_LIMIT, 4)?;
        let (_, hi) = self.read_reg(k, addr::MAX_POSITION_LIMIT, 4)?;
        let (_, lo) = self.read_reg(k, addr::MIN_POSITION_LIMIT, 4)?;
        let current = match model.current_limit {
            Some(_) => {
                let (_, c) = self.read_reg(k, addr::CURRENT_LIMIT, 2)?;
                Some(i16::from_le_bytes([c[0], c[1]]).max(0))
            }
            None => None,
        };
        let (min_position, max_position) = (i32_of(&lo), i32_of(&hi));
        if min_position > max_position {
            return Err(format!(
                "Min Position Limit {min_position} is above Max Position Limit {max_position}"
            ));
        }
        Ok(Limits {
            velocity: i32_of(&v).max(0),
            current,
            min_position,
            max_position,
        })
    }

    /// Where a servo's own limit registers are tighter than the model's ratings that bound the
    /// command ports, the commands are clamped to the registers: say so.
    pub(super) fn limit_warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for &k in &self.commands {
            let (j, lim) = (&self.joints[k], &self.limits[k]);
            let said = match j.mode {
                Mode::Velocity => {
                    let rad_s = table::velocity_rad_s(lim.velocity);
                    (rad_s < j.model.no_load_speed).then(|| {
                        format!(
                            "its Velocity Limit register is {} counts ({rad_s:.2} rad/s)",
                            lim.velocity
                        )
                    })
                }
                Mode::Current => lim.current.and_then(|c| {
                    let nm = j.model.effort_nm(c);
                    (nm < j.model.stall_torque)
                        .then(|| format!("its Current Limit register is {c} counts ({nm:.2} N m)"))
                }),
                Mode::Position => (lim.min_position > 0 || lim.max_position < 4095).then(|| {
                    format!(
                        "its position limit registers are {}..{} counts ({:.3}..{:.3} rad)",
                        lim.min_position,
                        lim.max_position,
                        table::position_rad(lim.min_position),
                        table::position_rad(lim.max_position)
                    )
                }),
            };
            if let Some(s) = said {
                out.push(format!(
                    "{}: {s}; commands beyond it are clamped there",
                    self.label(k)
                ));
            }
        }
        out
    }
}
