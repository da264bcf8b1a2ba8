//! Named numbers of a compiled model that a robot file exposes as *model values*
//! (`[values.NAME]` with `set = ["actuator/LF_knee/kp", ...]`): a servo's gains, a spring's
//! stiffness, a foot's friction. A run sets them in memory before its data exists, before the
//! `--model` factors (so `strength` scales a tuned gain too); the files never change.
//!
//! A target is `KIND/NAME/ATTRIBUTE`:
//!
//! | target | sets |
//! |---|---|
//! | `actuator/N/kp` | a position servo's stiffness (gain and bias together, N m/rad) |
//! | `actuator/N/kv` | a position servo's damping, or a DC motor's back-EMF braking (the velocity term of an affine bias) |
//! | `actuator/N/gain` | a fixed-gain actuator's gain alone (a DC motor's torque per volt) |
//! | `actuator/N/forcelimit` | a force-limited actuator's range, symmetric: `-v..v` |
//! | `actuator/N/gear` | the transmission's gear |
//! | `joint/N/stiffness`, `joint/N/springref` | a joint's spring and its rest angle |
//! | `joint/N/damping`, `joint/N/armature` | the joint's damping and rotor inertia |
//! | `geom/N/friction` | the sliding friction |
//! | `body/N/mass` | the body's mass, its inertia scaled with it |

use mujoco_rs::mujoco_c::{_mjtObjBase as MjtObj, mjtBias, mjtGain};
use mujoco_rs::prelude::MjModel;

/// What a target sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Attribute {
    Kp,
    Kv,
    Gain,
    ForceLimit,
    Gear,
    Stiffness,
    Springref,
    Damping,
    Armature,
    Friction,
    Mass,
}

/// Each attribute: its element kind, its name in a target, and the value's domain.
const ATTRIBUTES: &[(&str, &str, Attribute, Domain)] = &[
    ("actuator", "kp", Attribute::Kp, Domain::Positive),
    ("actuator", "kv", Attribute::Kv, Domain::NonNegative),
    ("actuator", "gain", Attribute::Gain, Domain::Positive),
    (
        "actuator",
        "forcelimit",
        Attribute::ForceLimit,
        Domain::Positive,
    ),
    ("actuator", "gear", Attribute::Gear, Domain::Any),
    (
        "joint",
        "stiffness",
        Attribute::Stiffness,
        Domain::NonNegative,
    ),
    ("joint", "springref", Attribute::Springref, Domain::Any),
    ("joint", "damping", Attribute::Damping, Domain::NonNegative),
    (
        "joint",
        "armature",
        Attribute::Armature,
        Domain::NonNegative,
    ),
    ("geom", "friction", Attribute::Friction, Domain::Positive),
    ("body", "mass", Attribute::Mass, Domain::Positive),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Domain {
    Any,
    Positive,
    NonNegative,
}

/// One number of the model: an attribute of a named element.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    pub kind: &'static str,
    pub name: String,
    pub attribute: Attribute,
    domain: Domain,
}

/// The valid targets, for messages.
pub fn target_forms() -> String {
    ATTRIBUTES
        .iter()
        .map(|(k, a, _, _)| format!("{k}/NAME/{a}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `KIND/NAME/ATTRIBUTE`.
pub fn parse_target(s: &str) -> Result<Target, String> {
    let mut parts = s.split('/');
    let (Some(kind), Some(name), Some(attr), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(format!(
            "`{s}`: expected KIND/NAME/ATTRIBUTE, one of {}",
            target_forms()
        ));
    };
    let found = ATTRIBUTES
        .iter()
        .find(|(k, a, _, _)| *k == kind && *a == attr)
        .ok_or_else(|| format!("`{s}`: no such model value; targets: {}", target_forms()))?;
    if name.is_empty() {
        return Err(format!("`{s}`: the element's name is empty"));
    }
    Ok(Target {
        kind: found.0,
        name: name.to_string(),
        attribute: found.2,
        domain: found.3,
    })
}

impl Target {
    /// Why `v` cannot be this target's value, if it cannot.
    pub fn check(&self, v: f64) -> Result<(), String> {
        let ok = v.is_finite()
            && match self.domain {
                Domain::Any => true,
                Domain::Positive => v > 0.0,
                Domain::NonNegative => v >= 0.0,
            };
        if ok {
            return Ok(());
        }
        let need = match self.domain {
            Domain::Any => "a finite number",
            Domain::Positive => "a positive finite number",
            Domain::NonNegative => "a finite number >= 0",
        };
        Err(format!(
            "`{}/{}/{:?}` = {v}: must be {need}",
            self.kind, self.name, self.attribute
        ))
    }
}

fn id(m: &MjModel, t: &Target) -> Result<usize, String> {
    let obj = match t.kind {
        "actuator" => MjtObj::mjOBJ_ACTUATOR,
        "joint" => MjtObj::mjOBJ_JOINT,
        "geom" => MjtObj::mjOBJ_GEOM,
        _ => MjtObj::mjOBJ_BODY,
    };
    m.name_to_id(obj, &t.name)
        .ok_or_else(|| format!("the model has no {} `{}`", t.kind, t.name))
}

/// Sets every `(target, value)` into the model, in order.
pub(crate) fn apply(m: &mut MjModel, values: &[(Target, f64)]) -> Result<(), String> {
    for (t, v) in values {
        t.check(*v)?;
        let k = id(m, t)?;
        let v = *v;
        match t.attribute {
            Attribute::Kp | Attribute::Kv => {
                let servo = m.actuator_gaintype()[k] == mjtGain::mjGAIN_FIXED
                    && m.actuator_biastype()[k] == mjtBias::mjBIAS_AFFINE;
                if !servo {
                    return Err(format!(
                        "actuator `{}` has no fixed gain and affine bias (a position servo, a DC \
                         motor with back-EMF): it has no kp or kv",
                        t.name
                    ));
                }
                if t.attribute == Attribute::Kp {
                    crate::unsafe_model::set_gain(m, k, v);
                    m.actuator_biasprm_mut()[k][1] = -v;
                } else {
                    m.actuator_biasprm_mut()[k][2] = -v;
                }
            }
            Attribute::Gain => {
                if m.actuator_gaintype()[k] != mjtGain::mjGAIN_FIXED {
                    return Err(format!(
                        "actuator `{}` has no fixed gain to set (its gain type is not `fixed`)",
                        t.name
                    ));
                }
                crate::unsafe_model::set_gain(m, k, v);
            }
            Attribute::ForceLimit => {
                if !m.actuator_forcelimited()[k] {
                    return Err(format!(
                        "actuator `{}` is not force-limited (forcelimited=\"true\" in the MJCF)",
                        t.name
                    ));
                }
                m.actuator_forcerange_mut()[k] = [-v, v];
            }
            Attribute::Gear => m.actuator_gear_mut()[k][0] = v,
            Attribute::Stiffness => m.jnt_stiffness_mut()[k] = v,
            Attribute::Springref => {
                let a = m.jnt_qposadr()[k] as usize;
                m.qpos_spring_mut()[a] = v;
            }
            Attribute::Damping | Attribute::Armature => {
                let d = m.jnt_dofadr()[k] as usize;
                if t.attribute == Attribute::Damping {
                    m.dof_damping_mut()[d] = v;
                } else {
                    m.dof_armature_mut()[d] = v;
                }
            }
            Attribute::Friction => m.geom_friction_mut()[k][0] = v,
            Attribute::Mass => {
                let old = m.body_mass()[k];
                if old <= 0.0 {
                    return Err(format!("body `{}` has no mass to set", t.name));
                }
                m.body_mass_mut()[k] = v;
                for i in 0..3 {
                    m.body_inertia_mut()[k][i] *= v / old;
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_parse_and_bad_ones_say_what_is_valid() {
        let t = parse_target("actuator/LF_knee/kp").unwrap();
        assert_eq!(
            (t.kind, t.name.as_str(), t.attribute),
            ("actuator", "LF_knee", Attribute::Kp)
        );
        assert!(
            parse_target("actuator/LF_knee")
                .unwrap_err()
                .contains("KIND/NAME/ATTRIBUTE")
        );
        assert!(
            parse_target("joint/LF_knee/kp")
                .unwrap_err()
                .contains("joint/NAME/stiffness")
        );
        assert!(parse_target("actuator//kp").unwrap_err().contains("empty"));
        assert!(t.check(0.0).unwrap_err().contains("positive"));
        assert!(t.check(f64::NAN).is_err());
        assert!(
            parse_target("joint/x/springref")
                .unwrap()
                .check(-0.3)
                .is_ok()
        );
    }
}
