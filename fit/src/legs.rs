//! Leg geometry, the intended foot path and the inverse kinematics (the file format is
//! documented in `robots/crab/legs.toml`).
//!
//! Each leg: a coxa joint (yaw about +z) at `mount`, a coxa link of length `coxa` along the
//! leg's local x (pointing away from the body: torso +x for `side = 1`, −x for `side = -1`), a
//! femur joint (positive lifts), a femur link, a tibia joint (positive bends down) and a tibia
//! link ending at the foot centre. All angles 0 = the leg straight out and horizontal.

use serde::Deserialize;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    pub coxa: f64,
    pub femur: f64,
    pub tibia: f64,
    /// Stride length along +x (m): the foot travels `stride` per cycle relative to the body.
    pub stride: f64,
    /// Foot lift at mid-swing (m).
    pub lift: f64,
    #[serde(rename = "leg")]
    pub legs: Vec<Leg>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Leg {
    pub name: String,
    /// +1: the leg's local x is torso +x; −1: torso −x.
    pub side: f64,
    /// The coxa joint, torso frame (m).
    pub mount: [f64; 3],
    /// The foot centre in the middle of its stride, torso frame (m).
    pub neutral: [f64; 3],
}

/// Why a geometry file cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub enum GeometryError {
    /// Not TOML, or fields missing or unknown.
    Syntax(String),
    /// A number out of its domain (a length <= 0, a side other than ±1, …).
    Invalid(String),
    /// A point of the path the leg cannot reach.
    Unreachable { leg: String, point: [f64; 3] },
}

impl std::fmt::Display for GeometryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GeometryError::Syntax(m) | GeometryError::Invalid(m) => f.write_str(m),
            GeometryError::Unreachable { leg, point } => write!(
                f,
                "{leg} cannot reach the path point ({:.4}, {:.4}, {:.4}) m (torso frame)",
                point[0], point[1], point[2]
            ),
        }
    }
}

impl Geometry {
    /// Parses and validates a geometry file's text.
    pub fn parse(text: &str) -> Result<Geometry, GeometryError> {
        let g: Geometry = toml::from_str(text).map_err(|e| GeometryError::Syntax(e.to_string()))?;
        let positive = [
            ("coxa", g.coxa),
            ("femur", g.femur),
            ("tibia", g.tibia),
            ("stride", g.stride),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(GeometryError::Invalid(format!(
                    "`{name}` must be a length > 0, found {v:e}"
                )));
            }
        }
        if !(g.lift.is_finite() && g.lift >= 0.0) {
            return Err(GeometryError::Invalid(format!(
                "`lift` must be a height >= 0, found {:e}",
                g.lift
            )));
        }
        if g.legs.is_empty() {
            return Err(GeometryError::Invalid("no `[[leg]]` tables".into()));
        }
        for (k, leg) in g.legs.iter().enumerate() {
            if leg.name.is_empty()
                || leg
                    .name
                    .chars()
                    .any(|c| c.is_control() || c == ',' || c == '#')
            {
                return Err(GeometryError::Invalid(format!(
                    "leg {}: a name must be non-empty, without control characters, commas or `#`",
                    k + 1
                )));
            }
            if g.legs[..k].iter().any(|o| o.name == leg.name) {
                return Err(GeometryError::Invalid(format!(
                    "two legs are named `{}`",
                    leg.name
                )));
            }
            if leg.side != 1.0 && leg.side != -1.0 {
                return Err(GeometryError::Invalid(format!(
                    "{}: `side` must be 1 or -1, found {}",
                    leg.name, leg.side
                )));
            }
            if leg.mount.iter().chain(&leg.neutral).any(|v| !v.is_finite()) {
                return Err(GeometryError::Invalid(format!(
                    "{}: `mount` and `neutral` must be finite",
                    leg.name
                )));
            }
        }
        Ok(g)
    }

    /// The foot's intended position (torso frame) with the oscillator at `(x, y)` on its unit
    /// limit cycle: `neutral + (stride/2 · x, 0, lift · max(0, −y)²)`.
    pub fn foot_target(&self, leg: &Leg, x: f64, y: f64) -> [f64; 3] {
        let up = (-y).max(0.0);
        [
            leg.neutral[0] + 0.5 * self.stride * x,
            leg.neutral[1],
            leg.neutral[2] + self.lift * up * up,
        ]
    }

    /// Joint angles (coxa, femur, tibia) putting the foot at `p` (torso frame), knee up.
    pub fn inverse(&self, leg: &Leg, p: [f64; 3]) -> Result<[f64; 3], GeometryError> {
        let u = leg.side * (p[0] - leg.mount[0]);
        let v = leg.side * (p[1] - leg.mount[1]);
        let w = p[2] - leg.mount[2];
        let q0 = libm::atan2(v, u);
        let r = libm::hypot(u, v) - self.coxa;
        let (l2, l3) = (self.femur, self.tibia);
        let d = (r * r + w * w - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
        if !(-1.0..=1.0).contains(&d) || r <= 0.0 {
            return Err(GeometryError::Unreachable {
                leg: leg.name.clone(),
                point: p,
            });
        }
        let q2 = libm::acos(d);
        let q1 = libm::atan2(w, r) + libm::atan2(l3 * libm::sin(q2), l2 + l3 * libm::cos(q2));
        Ok([q0, q1, q2])
    }

    /// The foot centre (torso frame) for joint angles `q` — the inverse of [`Self::inverse`].
    pub fn forward(&self, leg: &Leg, q: [f64; 3]) -> [f64; 3] {
        let (l2, l3) = (self.femur, self.tibia);
        let r = self.coxa + l2 * libm::cos(q[1]) + l3 * libm::cos(q[1] - q[2]);
        let w = l2 * libm::sin(q[1]) + l3 * libm::sin(q[1] - q[2]);
        let (u, v) = (r * libm::cos(q[0]), r * libm::sin(q[0]));
        [
            leg.mount[0] + leg.side * u,
            leg.mount[1] + leg.side * v,
            leg.mount[2] + w,
        ]
    }

    /// The joint targets along the path at oscillator state `(x, y)`.
    pub fn joint_targets(&self, leg: &Leg, x: f64, y: f64) -> Result<[f64; 3], GeometryError> {
        self.inverse(leg, self.foot_target(leg, x, y))
    }

    /// d(joint angles)/d(foot height) at the neutral point (rad/m), by central differences.
    pub fn height_jacobian(&self, leg: &Leg) -> Result<[f64; 3], GeometryError> {
        let e = 1e-4;
        let at = |dz: f64| {
            let mut p = leg.neutral;
            p[2] += dz;
            self.inverse(leg, p)
        };
        let (hi, lo) = (at(e)?, at(-e)?);
        Ok(std::array::from_fn(|k| (hi[k] - lo[k]) / (2.0 * e)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CRAB: &str = include_str!("../../robots/crab/legs.toml");

    #[test]
    fn forward_inverts_inverse_along_every_path() {
        let g = Geometry::parse(CRAB).unwrap();
        for leg in &g.legs {
            for k in 0..360 {
                let th = (k as f64).to_radians();
                let p = g.foot_target(leg, libm::cos(th), libm::sin(th));
                let q = g.inverse(leg, p).unwrap();
                let back = g.forward(leg, q);
                for i in 0..3 {
                    assert!((back[i] - p[i]).abs() < 1e-12, "{} at {k} deg", leg.name);
                }
                assert!(q[2] > 0.0, "knee up");
            }
        }
    }

    #[test]
    fn unreachable_points_and_bad_files_are_errors() {
        let g = Geometry::parse(CRAB).unwrap();
        let err = g.inverse(&g.legs[0], [2.0, 0.0, 0.0]).unwrap_err();
        assert!(err.to_string().contains("leg1 cannot reach"), "{err}");
        let bad = CRAB.replace("femur = 0.08", "femur = -0.08");
        assert!(matches!(
            Geometry::parse(&bad),
            Err(GeometryError::Invalid(_))
        ));
        let typo = CRAB.replace("stride", "stryde");
        assert!(matches!(
            Geometry::parse(&typo),
            Err(GeometryError::Syntax(_))
        ));
    }
}
