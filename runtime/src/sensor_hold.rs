//! A dead sensor: an input held at a value from a time on (`--sensor-fault`).

/// `--sensor-fault PORT=VALUE@T`: from time `from_s` on, input `port` reads `value` (port
/// units, after the binding's transform and before the input guard), whatever the sensor says.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorHold {
    pub port: String,
    pub value: f64,
    pub from_s: f64,
}

impl SensorHold {
    /// `PORT=VALUE@T` (`piezo_l=4095@10`), the command line's spelling.
    pub fn parse(s: &str) -> Result<SensorHold, String> {
        let bad = || format!("`--sensor-fault {s}`: expected PORT=VALUE@T, e.g. `piezo_l=0@5`");
        let (port, rest) = s.split_once('=').ok_or_else(bad)?;
        let (value, at) = rest.split_once('@').ok_or_else(bad)?;
        let value: f64 = value.trim().parse().map_err(|_| bad())?;
        let from_s: f64 = at.trim().parse().map_err(|_| bad())?;
        if !(value.is_finite() && from_s.is_finite() && from_s >= 0.0) {
            return Err(format!(
                "`--sensor-fault {s}`: the value must be finite and the time a number of seconds \
                 >= 0"
            ));
        }
        Ok(SensorHold {
            port: port.trim().to_string(),
            value,
            from_s,
        })
    }

    /// The command line's spelling, which [`SensorHold::parse`] reads back exactly.
    pub fn arg(&self) -> String {
        format!("{}={:?}@{:?}", self.port, self.value, self.from_s)
    }
}
