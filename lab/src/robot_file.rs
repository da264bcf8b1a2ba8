//! The robot file of `spinal sim`: the binding manifest (`[[bind]]`, as in `spinal drive`) plus
//! the MJCF model, the physics and control rates, the feet, the fall height, the terrains and the
//! circuit parameters its mappings assume.
//!
//! ```toml
//! mjcf = "quadruped.xml"          # relative to this file
//! physics_hz = 2000               # replaces the MJCF timestep
//! control_hz = 1000               # must equal 1/dt of the circuit; a multiple of it is not
//! torso = "torso"                 # the body the report follows
//! feet = ["LF", "RF", "LH", "RH"] # foot geoms: contact_<foot>, duty, swing order
//! fall_height = 0.07              # m: the torso below this is a fall
//! fall_tilt_rad = 1.2             # rad: pitch or roll past this is a fall too (optional)
//! rhythm_joint = "LF_hip"         # the stepping rate from this joint's oscillation (optional)
//! start = "home"                  # start from this MJCF keyframe, not qpos0 (optional)
//! contact_debounce_s = 0.02       # s: shorter contact changes are chatter (optional)
//! terrain = "flat"                # the default of --terrain
//! [fixed]                         # commands no port drives, held for the whole run
//! "belt/velocity" = 0.15
//! [params]                        # circuit parameters the mappings assume; --set overrides
//! reach = 1
//! [terrains]
//! flat = "terrain/flat.xml"
//! [values.knee_kp]                # a model value: --model, --vary and `spinal tune --param`
//! set = ["actuator/LF_knee/kp", "actuator/RF_knee/kp"]   # the MJCF numbers it sets
//! default = 5.0                   # what the MJCF has
//! range = [2.0, 20.0]             # where the model means what it says
//! source = "a hobby servo's stiffness"
//! [[bind]]
//! port = "hip"
//! resource = ["LF_hip/position", "RF_hip/position", "RH_hip/position", "LH_hip/position"]
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::bind_lines::BindLine;

/// One `[sensors.PORT]` table: a sensor's imperfections, with where the values come from.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorLine {
    #[serde(default)]
    pub noise: f64,
    #[serde(default)]
    pub bias: f64,
    #[serde(default)]
    pub delay_s: f64,
    #[serde(default)]
    pub quantize: f64,
    #[serde(default)]
    pub rate_hz: f64,
    #[serde(default)]
    pub dropout: f64,
    /// Where the values come from (a datasheet, an encoder's counts per turn); documentation.
    #[serde(default)]
    pub source: String,
}

/// One `[values.NAME]` table: a model value (a servo gain, a spring) that `--model NAME=V`,
/// `--vary` and `spinal tune --param` set, and every MJCF number it sets
/// ([`spinal_sim::model_values`]).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValueLine {
    /// `KIND/NAME/ATTRIBUTE` targets, all set to the value.
    pub set: Vec<String>,
    /// The value of the MJCF as written (every run sets it, so it must agree with the file).
    pub default: f64,
    /// Where the model means what it says: values outside are errors.
    pub range: [f64; 2],
    /// Where the value and the range come from; documentation.
    #[serde(default)]
    pub source: String,
}

impl SensorLine {
    pub fn model(&self) -> spinal_runtime::sensor_model::SensorModel {
        spinal_runtime::sensor_model::SensorModel {
            noise: self.noise,
            bias: self.bias,
            delay_s: self.delay_s,
            quantize: self.quantize,
            rate_hz: self.rate_hz,
            dropout: self.dropout,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub mjcf: String,
    pub physics_hz: f64,
    pub control_hz: f64,
    pub torso: String,
    pub feet: Vec<String>,
    pub fall_height: f64,
    /// A joint whose oscillation gives the stepping rate (`joint_period_s`; optional).
    #[serde(default)]
    pub rhythm_joint: Option<String>,
    /// The MJCF keyframe the robot starts from (optional; default: qpos0).
    #[serde(default)]
    pub start: Option<String>,
    /// A pitch or roll past this (rad) is a fall too (optional).
    #[serde(default)]
    pub fall_tilt_rad: Option<f64>,
    /// The default terrain.
    pub terrain: String,
    pub terrains: BTreeMap<String, String>,
    /// A foot contact change counts for the gait numbers once it has lasted this long (s).
    #[serde(default = "debounce")]
    pub contact_debounce_s: f64,
    /// Commands ramp up over this many seconds.
    #[serde(default)]
    pub soft_start: f64,
    /// Commands held at a value for the whole run, e.g. a treadmill's belt speed
    /// (`[fixed]` with `"belt/velocity" = 0.15`; `--fixed` on the command line overrides).
    #[serde(default)]
    pub fixed: BTreeMap<String, f64>,
    /// Circuit parameters the binding's mappings assume (robots/amos/trap.toml: `reach = 1`),
    /// set before the user's `--set`, which overrides them.
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// Perturbations of the model for every run of this file (`[model]` with `mass = 1.1`,
    /// `push = "-20@8:0.1"`; keys as `--model`, which overrides them).
    #[serde(default)]
    pub model: BTreeMap<String, toml::Value>,
    /// Sensor models by input port (`[sensors.pitch]` with `noise = 0.002`, `bias`, `delay_s`,
    /// `quantize`, `rate_hz`, `dropout`; a whole array port's name covers its elements).
    #[serde(default)]
    pub sensors: BTreeMap<String, SensorLine>,
    /// Model values by name (`[values.knee_kp]`).
    #[serde(default)]
    pub values: BTreeMap<String, ValueLine>,
    #[serde(default)]
    pub bind: Vec<BindLine>,
    /// The folder of the file (set by [`read`]).
    #[serde(skip)]
    pub base: PathBuf,
}

impl RobotFile {
    /// The robot file's `[model]`, then `--model KEY=VALUE` arguments over it. A key that
    /// names one of the file's `[values]` sets that model value; every other value keeps its
    /// `default`.
    pub fn perturbation(
        &self,
        args: &[String],
    ) -> Result<crate::model_keys::ModelSettings, String> {
        let mut p = crate::model_keys::ModelSettings::default();
        let set = |p: &mut crate::model_keys::ModelSettings, k: &str, v: &str| match self
            .values
            .get(k.trim())
        {
            Some(line) => {
                let x = model_value(k.trim(), line, v)?;
                p.values.retain(|(n, _)| n != k.trim());
                p.values.push((k.trim().to_string(), x));
                Ok(())
            }
            None => crate::model_keys::set(p, k, v).map_err(|e| {
                if self.values.is_empty() || !e.starts_with("no model key") {
                    return e;
                }
                let names: Vec<String> = crate::model_keys::KEYS
                    .iter()
                    .map(|(n, _)| n.to_string())
                    .chain(self.values.keys().cloned())
                    .collect();
                let hint =
                    spinal_compiler::suggest::hint(k.trim(), "keys", &names).unwrap_or_else(|| {
                        format!(
                            "valid keys: {}; this robot's model values: {}",
                            crate::model_keys::key_list(),
                            self.values.keys().cloned().collect::<Vec<_>>().join(", ")
                        )
                    });
                format!("no model key or model value `{}`; {hint}", k.trim())
            }),
        };
        for (k, v) in &self.model {
            let text = match v {
                toml::Value::String(s) => s.clone(),
                toml::Value::Float(x) => format!("{x:?}"),
                toml::Value::Integer(i) => i.to_string(),
                other => other.to_string(),
            };
            set(&mut p, k, &text).map_err(|e| format!("`[model]`: {e}"))?;
        }
        for a in args {
            let (k, v) = crate::model_keys::split(a)?;
            set(&mut p, &k, &v).map_err(|e| format!("`--model {a}`: {e}"))?;
        }
        for (name, line) in &self.values {
            let x = p
                .values
                .iter()
                .find(|(n, _)| n == name)
                .map_or(line.default, |(_, x)| *x);
            for target in &line.set {
                let t = spinal_sim::model_values::parse_target(target)
                    .map_err(|e| format!("`[values.{name}]`: {e}"))?;
                p.physics.values.push((t, x));
            }
        }
        Ok(p)
    }

    /// The value model value `name` has in a run with these `--model` arguments, if the file
    /// has such a value.
    pub fn model_value(&self, name: &str, args: &[String]) -> Option<Result<f64, String>> {
        self.values.get(name)?;
        Some(self.perturbation(args).map(|p| {
            p.values
                .iter()
                .find(|(n, _)| n == name)
                .map_or(self.values[name].default, |(_, x)| *x)
        }))
    }

    /// Physics steps per controller tick, if the rates are usable.
    pub fn steps_per_tick(&self) -> Result<u32, String> {
        let (p, c) = (self.physics_hz, self.control_hz);
        if !(c.is_finite() && (0.1..=100_000.0).contains(&c)) {
            return Err(format!(
                "`control_hz` must be between 0.1 and 100000 Hz, not {c}"
            ));
        }
        if !(p.is_finite() && (0.1..=10_000_000.0).contains(&p)) {
            return Err(format!(
                "`physics_hz` must be between 0.1 and 10000000 Hz, not {p}"
            ));
        }
        let k = p / c;
        if k < 1.0 || (k - k.round()).abs() > 1e-9 * k {
            return Err(format!(
                "`physics_hz` ({p}) must be a whole multiple of `control_hz` ({c})"
            ));
        }
        Ok(k.round() as u32)
    }

    /// The scene for `terrain`: the robot MJCF with the terrain pasted in.
    /// The scene of `terrain`: one of the file's terrains, or a procedural one
    /// (`rough:...`, `steps:...`, `slope:...`; [`spinal_sim::terrain_gen`]) seeded by `seed`
    /// unless it names its own.
    pub fn scene(&self, terrain: &str, seed: u64) -> Result<String, String> {
        if let Some(p) = spinal_sim::terrain_gen::parse(terrain, seed) {
            let robot = read_text(&self.base.join(&self.mjcf))?;
            return spinal_sim::scene::compose(&robot, &spinal_sim::terrain_gen::xml(&p?))
                .map_err(|e| format!("terrain `{terrain}` on `{}`: {e}", self.mjcf));
        }
        let Some(t) = self.terrains.get(terrain) else {
            let names: Vec<&str> = self.terrains.keys().map(String::as_str).collect();
            return Err(format!(
                "unknown terrain `{terrain}`; this robot has: {}; any robot can use \
                 `rough:rms=0.01,corr=0.15`, `steps:height=0.03,spacing=1.2` or `slope:deg=12`",
                names.join(", ")
            ));
        };
        let robot = read_text(&self.base.join(&self.mjcf))?;
        let ground = read_text(&self.base.join(t))?;
        spinal_sim::scene::compose(&robot, &ground)
            .map_err(|e| format!("terrain `{terrain}` on `{}`: {e}", self.mjcf))
    }
}

/// A model value's text, checked against its line's range.
fn model_value(name: &str, line: &ValueLine, text: &str) -> Result<f64, String> {
    let x = text
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("`{text}` is not a finite number"))?;
    let [lo, hi] = line.range;
    if !(lo..=hi).contains(&x) {
        return Err(format!(
            "`{name}` = {x} is outside the robot file's range {lo}..{hi} for it ({})",
            if line.source.is_empty() {
                "`[values]`"
            } else {
                &line.source
            }
        ));
    }
    Ok(x)
}

fn debounce() -> f64 {
    spinal_sim::gait::DEBOUNCE_S
}

fn read_text(p: &Path) -> Result<String, String> {
    std::fs::read_to_string(p).map_err(|e| format!("cannot read `{}`: {e}", p.display()))
}

/// Reads and checks a robot file.
pub fn read(path: &Path) -> Result<RobotFile, String> {
    let text = read_text(path)?;
    let mut r: RobotFile =
        toml::from_str(&text).map_err(|e| format!("`{}`: {e}", path.display()))?;
    r.base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let bad = |m: String| format!("`{}`: {m}", path.display());
    r.steps_per_tick().map_err(bad)?;
    if !r.fall_height.is_finite() {
        return Err(bad("`fall_height` must be a finite number of metres".into()));
    }
    if !(r.contact_debounce_s.is_finite() && r.contact_debounce_s >= 0.0) {
        return Err(bad(
            "`contact_debounce_s` must be a finite number of seconds >= 0".into(),
        ));
    }
    if !(r.soft_start.is_finite() && r.soft_start >= 0.0) {
        return Err(bad(
            "`soft_start` must be a finite number of seconds >= 0".into()
        ));
    }
    if let Some((name, v)) = r.params.iter().find(|(_, v)| !v.is_finite()) {
        return Err(bad(format!(
            "`[params]`: `{name}` = {v} is not a finite number"
        )));
    }
    for (name, line) in &r.values {
        let [lo, hi] = line.range;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi && (lo..=hi).contains(&line.default)) {
            return Err(bad(format!(
                "`[values.{name}]`: `range` must be finite, low to high, and hold `default`"
            )));
        }
        if line.set.is_empty() {
            return Err(bad(format!("`[values.{name}]`: `set` names no target")));
        }
        if crate::model_keys::KEYS.iter().any(|(k, _)| k == name) {
            return Err(bad(format!(
                "`[values.{name}]`: `{name}` is a `--model` key; give the value another name"
            )));
        }
        for t in &line.set {
            let target = spinal_sim::model_values::parse_target(t)
                .map_err(|e| bad(format!("`[values.{name}]`: {e}")))?;
            target
                .check(line.default)
                .map_err(|e| bad(format!("`[values.{name}]`: `default`: {e}")))?;
        }
    }
    if !r.terrains.contains_key(&r.terrain) {
        return Err(bad(format!(
            "the default `terrain = \"{}\"` is not in `[terrains]`",
            r.terrain
        )));
    }
    Ok(r)
}
