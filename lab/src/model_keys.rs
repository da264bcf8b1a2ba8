//! `--model KEY=VALUE` and a robot file's `[model]` table: perturbations of the simulated robot
//! (`spinal_sim::Perturbation`), applied to the compiled model before a run, never to its files.

use spinal_sim::{Perturbation, Push};

/// Everything `--model` sets: the physics, and the sensors' noise and seed.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSettings {
    pub physics: Perturbation,
    /// Factor on every sensor's noise, bias and dropout (0: ideal sensors, every imperfection
    /// of the robot file's `[sensors]` off).
    pub sensor_noise: f64,
    /// The seed of the sensors' noise (and of procedural terrain).
    pub seed: u64,
    /// The robot file's model values set by `[model]` or `--model`, by name, in the order set
    /// (`physics.values` has every value's targets).
    pub values: Vec<(String, f64)>,
}

impl Default for ModelSettings {
    fn default() -> Self {
        ModelSettings {
            physics: Perturbation::default(),
            sensor_noise: 1.0,
            seed: 0,
            values: Vec::new(),
        }
    }
}

/// Every key, with what it changes.
pub const KEYS: &[(&str, &str)] = &[
    (
        "mass",
        "factor on every mass and inertia of the robot's bodies",
    ),
    (
        "friction",
        "factor on the sliding friction of every contact of the robot's feet",
    ),
    (
        "strength",
        "factor on every actuator's gain and force range",
    ),
    ("damping", "factor on every joint's damping"),
    ("pitch0", "initial torso pitch (rad, added)"),
    (
        "roll0",
        "initial torso roll (rad, added; not for planar robots)",
    ),
    ("height0", "initial torso height (m, added)"),
    (
        "push",
        "N@T[:DURATION]: a horizontal force on the torso along +x (default 0.1 s)",
    ),
    (
        "sensor_noise",
        "factor on every sensor's noise, bias and dropout (0: ideal sensors)",
    ),
    ("seed", "the seed of the sensors' noise"),
];

/// The valid keys, for messages.
pub fn key_list() -> String {
    KEYS.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ")
}

/// Sets `key` of `m` from its text `value`.
pub fn set(m: &mut ModelSettings, key: &str, value: &str) -> Result<(), String> {
    let p = &mut m.physics;
    let num = || -> Result<f64, String> {
        value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{value}` is not a finite number"))
    };
    let factor = || -> Result<f64, String> {
        let v = num()?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(format!(
                "a factor must be positive (a factor of 0 leaves no {key})"
            ))
        }
    };
    match key.trim() {
        "mass" => p.mass = factor()?,
        "friction" => p.friction = factor()?,
        "strength" => p.strength = factor()?,
        "damping" => p.damping = factor()?,
        "pitch0" => p.pitch0 = num()?,
        "roll0" => p.roll0 = num()?,
        "height0" => p.height0 = num()?,
        "push" => p.push = Some(push(value)?),
        "sensor_noise" => {
            let v = num()?;
            if v < 0.0 {
                return Err("a factor must be >= 0 (0: ideal sensors)".into());
            }
            m.sensor_noise = v;
        }
        "seed" => {
            m.seed = value
                .trim()
                .parse::<u64>()
                .map_err(|_| format!("`{value}` is not a seed (a whole number >= 0)"))?;
        }
        other => {
            let names: Vec<String> = KEYS.iter().map(|(k, _)| k.to_string()).collect();
            let hint = spinal_compiler::suggest::hint(other, "keys", &names)
                .unwrap_or_else(|| format!("valid keys: {}", key_list()));
            return Err(format!("no model key `{other}`; {hint}"));
        }
    }
    Ok(())
}

/// `N@T[:DURATION]`.
fn push(s: &str) -> Result<Push, String> {
    let bad = || format!("`push={s}`: expected N@T[:DURATION], e.g. `push=-20@8:0.1`");
    let (force, rest) = s.split_once('@').ok_or_else(bad)?;
    let (at, dur) = match rest.split_once(':') {
        Some((a, d)) => (a, Some(d)),
        None => (rest, None),
    };
    let f = |x: &str| x.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let force_n = f(force).ok_or_else(bad)?;
    let at_s = f(at).filter(|&v| v >= 0.0).ok_or_else(bad)?;
    let duration_s = match dur {
        Some(d) => f(d).filter(|&v| v > 0.0).ok_or_else(bad)?,
        None => 0.1,
    };
    Ok(Push {
        force_n,
        at_s,
        duration_s,
    })
}

/// `KEY=VALUE` → (key, value).
pub fn split(s: &str) -> Result<(String, String), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`--model {s}`: expected KEY=VALUE; keys: {}", key_list()))?;
    Ok((k.trim().to_string(), v.trim().to_string()))
}

/// The `--model` arguments that give `m` (only what differs from the model as compiled),
/// written so that they parse back to the same bits.
pub fn args_of(m: &ModelSettings) -> Vec<String> {
    let p = &m.physics;
    let d = Perturbation::default();
    let mut out = Vec::new();
    for (k, v, dv) in [
        ("mass", p.mass, d.mass),
        ("friction", p.friction, d.friction),
        ("strength", p.strength, d.strength),
        ("damping", p.damping, d.damping),
        ("pitch0", p.pitch0, d.pitch0),
        ("roll0", p.roll0, d.roll0),
        ("height0", p.height0, d.height0),
    ] {
        if v.to_bits() != dv.to_bits() {
            out.push(format!("{k}={v:?}"));
        }
    }
    if let Some(q) = p.push {
        out.push(format!(
            "push={:?}@{:?}:{:?}",
            q.force_n, q.at_s, q.duration_s
        ));
    }
    if m.sensor_noise.to_bits() != 1.0f64.to_bits() {
        out.push(format!("sensor_noise={:?}", m.sensor_noise));
    }
    if m.seed != 0 {
        out.push(format!("seed={}", m.seed));
    }
    for (k, v) in &m.values {
        out.push(format!("{k}={v:?}"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_and_print_back_to_the_same_bits() {
        let mut p = ModelSettings::default();
        for (k, v) in [
            ("mass", "1.1"),
            ("pitch0", "-0.05"),
            ("push", "-20@8:0.1"),
            ("sensor_noise", "0"),
            ("seed", "12"),
        ] {
            set(&mut p, k, v).unwrap();
        }
        let mut q = ModelSettings::default();
        for a in args_of(&p) {
            let (k, v) = split(&a).unwrap();
            set(&mut q, &k, &v).unwrap();
        }
        assert_eq!(p, q);
        assert!(
            set(&mut p, "mass", "0")
                .unwrap_err()
                .contains("must be positive")
        );
        assert!(
            set(&mut p, "mas", "1")
                .unwrap_err()
                .contains("did you mean `mass`")
        );
        assert!(set(&mut p, "push", "20").unwrap_err().contains("N@T"));
    }
}
