//! The `[dynamixel]` table of a binding manifest (`backend = "dynamixel"`, docs/hardware.md):
//! the serial device, its speed, the reply deadline, and one `[[dynamixel.servo]]` per joint
//! (ID, name, model, operating mode, command limit).

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;
use spinal_runtime::dynamixel::master::{DynamixelBus, Joint, Options};
use spinal_runtime::dynamixel::table::{self, Mode};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamixelOptions {
    /// The serial device (`/dev/ttyUSB0`); a relative path is relative to the manifest.
    pub device: String,
    #[serde(default = "one_megabit")]
    pub baud: u32,
    /// How long a tick waits for the sync read's status packets.
    #[serde(default = "timeout_us")]
    pub timeout_us: u64,
    /// Sync reads in a row without a valid status packet from a servo before it is a fault.
    #[serde(default = "three")]
    pub max_missed: u32,
    /// Written to every servo's Return Delay Time at start (0..=508 us, 2 us steps).
    pub return_delay_us: Option<u32>,
    #[serde(default)]
    pub servo: Vec<ServoLine>,
    /// Set by `read_manifest`: the folder of the manifest.
    #[serde(skip)]
    pub base: PathBuf,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoLine {
    pub id: u8,
    /// The joint's resources are `NAME/position`, `NAME/velocity`, `NAME/effort` and
    /// `NAME/goal_<mode>`.
    pub name: String,
    /// `XM430-W350` or `XL430-W250`.
    pub model: String,
    /// `effort` (current control), `velocity` or `position`.
    pub mode: String,
    pub limit: Option<[f64; 2]>,
}

fn one_megabit() -> u32 {
    1_000_000
}
fn timeout_us() -> u64 {
    800
}
fn three() -> u32 {
    3
}

impl DynamixelOptions {
    /// The device path as the process opens it.
    pub fn device_path(&self) -> PathBuf {
        let p = Path::new(&self.device);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base.join(p)
        }
    }

    pub fn joints(&self) -> Result<Vec<Joint>, String> {
        let joints = self
            .servo
            .iter()
            .map(|s| {
                let model =
                    table::model(&s.model).map_err(|e| format!("servo `{}`: {e}", s.name))?;
                let mode = match s.mode.as_str() {
                    "effort" | "current" => Mode::Current,
                    "velocity" => Mode::Velocity,
                    "position" => Mode::Position,
                    m => {
                        return Err(format!(
                            "servo `{}`: unknown mode `{m}` (effort, velocity, position)",
                            s.name
                        ));
                    }
                };
                Ok(Joint {
                    id: s.id,
                    name: s.name.clone(),
                    model,
                    mode,
                    limit: s.limit.map(|[a, b]| (a, b)),
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        spinal_runtime::dynamixel::master::check(&joints)
            .map_err(|e| format!("[dynamixel]: {e}"))?;
        Ok(joints)
    }

    pub fn options(&self) -> Result<Options, String> {
        if !spinal_runtime::dynamixel::serial::supported_bauds().contains(&self.baud) {
            return Err(format!(
                "[dynamixel]: `baud` {} is not a Dynamixel rate this system sets ({:?})",
                self.baud,
                spinal_runtime::dynamixel::serial::supported_bauds()
            ));
        }
        if !(1..=1_000_000).contains(&self.timeout_us) {
            return Err("[dynamixel]: `timeout_us` must be between 1 and 1000000".into());
        }
        if self.max_missed == 0 {
            return Err("[dynamixel]: `max_missed` must be at least 1".into());
        }
        if self.return_delay_us.is_some_and(|us| us > 508) {
            return Err("[dynamixel]: `return_delay_us` must be between 0 and 508".into());
        }
        Ok(Options {
            device: self.device_path().to_string_lossy().into_owned(),
            baud: self.baud,
            timeout: Duration::from_micros(self.timeout_us),
            max_missed: self.max_missed,
            return_delay_us: self.return_delay_us,
        })
    }

    pub fn open(&self) -> Result<DynamixelBus, String> {
        let joints = self.joints()?;
        DynamixelBus::open(self.options()?, joints).map_err(|e| e.0)
    }
}
