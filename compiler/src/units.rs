//! Units of measure: parsing unit strings (`"N*m"`, `"rad/s"`, `"m/s^2"`, `"deg"`) into
//! dimensions with a scale, and their algebra. Used by `check::units` to check expressions at
//! compile time (`docs/language.md`, "Units").
//!
//! Dimensions are the SI base units (m, kg, s, A, K, mol, cd), the angle (rad, which compares
//! equal to a pure number, as in SI) and any other symbol the user writes (`"count"`), which
//! becomes a dimension of its own. The scale relates a unit to its SI form: `deg` is rad with
//! scale π/180, `ms` is s with scale 1e-3, `kgf` is N with scale 9.80665.

use std::collections::BTreeMap;

/// A unit: a product of dimensions with integer exponents, and a scale to SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub dims: BTreeMap<String, i32>,
    pub scale: f64,
}

const ANGLE: &str = "rad";

/// Largest exponent a unit string may write.
pub const MAX_EXPONENT: i32 = 64;

/// A named unit: symbol, scale to SI, and its dimensions with their exponents.
type Named = (&'static str, f64, &'static [(&'static str, i32)]);

const NAMED: &[Named] = &[
    ("m", 1.0, &[("m", 1)]),
    ("mm", 1e-3, &[("m", 1)]),
    ("cm", 1e-2, &[("m", 1)]),
    ("kg", 1.0, &[("kg", 1)]),
    ("g", 1e-3, &[("kg", 1)]),
    ("s", 1.0, &[("s", 1)]),
    ("ms", 1e-3, &[("s", 1)]),
    ("A", 1.0, &[("A", 1)]),
    ("K", 1.0, &[("K", 1)]),
    ("mol", 1.0, &[("mol", 1)]),
    ("cd", 1.0, &[("cd", 1)]),
    ("rad", 1.0, &[(ANGLE, 1)]),
    ("deg", std::f64::consts::PI / 180.0, &[(ANGLE, 1)]),
    ("Hz", 1.0, &[("s", -1)]),
    ("N", 1.0, &[("kg", 1), ("m", 1), ("s", -2)]),
    ("kgf", 9.80665, &[("kg", 1), ("m", 1), ("s", -2)]),
    ("J", 1.0, &[("kg", 1), ("m", 2), ("s", -2)]),
    ("W", 1.0, &[("kg", 1), ("m", 2), ("s", -3)]),
    ("Pa", 1.0, &[("kg", 1), ("m", -1), ("s", -2)]),
    ("V", 1.0, &[("kg", 1), ("m", 2), ("s", -3), ("A", -1)]),
    ("mV", 1e-3, &[("kg", 1), ("m", 2), ("s", -3), ("A", -1)]),
];

impl Unit {
    /// The pure number 1.
    pub fn one() -> Unit {
        Unit {
            dims: BTreeMap::new(),
            scale: 1.0,
        }
    }

    pub fn seconds() -> Unit {
        Unit::parse("s").unwrap_or_else(|_| Unit::one())
    }

    /// Parses `"N*m"`, `"rad/s"`, `"m/s^2"`, `"1/s"`, `"kg m"`; an empty string or `"1"` is a
    /// pure number.
    pub fn parse(text: &str) -> Result<Unit, String> {
        let mut u = Unit::one();
        let mut sign = 1;
        let mut token = String::new();
        let flush = |token: &mut String, sign: i32, u: &mut Unit| -> Result<bool, String> {
            let t = std::mem::take(token);
            let t = t.trim();
            if t.is_empty() {
                return Ok(false);
            }
            if t == "1" {
                return Ok(true);
            }
            let (sym, exp) = match t.split_once('^') {
                Some((s, e)) => (
                    s.trim(),
                    e.trim()
                        .parse::<i32>()
                        .ok()
                        .filter(|n| n.abs() <= MAX_EXPONENT)
                        .ok_or_else(|| {
                            format!("`{e}` is not an integer exponent from -{MAX_EXPONENT} to {MAX_EXPONENT}")
                        })?,
                ),
                None => (t, 1),
            };
            if !sym.chars().all(|c| c.is_alphanumeric() || c == '_') || sym.is_empty() {
                return Err(format!("`{sym}` is not a unit symbol"));
            }
            u.mul_assign(&Unit::symbol(sym), sign * exp);
            Ok(true)
        };
        // 0: start, 1: after a unit, 2: after an operator.
        let mut state = 0;
        for c in text.chars() {
            match c {
                ' ' => {
                    if flush(&mut token, sign, &mut u)? {
                        state = 1;
                    }
                }
                '*' | '·' | '/' => {
                    if flush(&mut token, sign, &mut u)? {
                        state = 1;
                    }
                    if state != 1 && !(c == '/' && state == 0) {
                        return Err(format!("`{c}` needs a unit on its left"));
                    }
                    state = 2;
                    if c == '/' {
                        sign = -1;
                    }
                }
                _ => token.push(c),
            }
        }
        if flush(&mut token, sign, &mut u)? {
            state = 1;
        }
        if state == 2 {
            return Err("a unit is missing after the last operator".into());
        }
        Ok(u)
    }

    fn symbol(sym: &str) -> Unit {
        match NAMED.iter().find(|(s, ..)| *s == sym) {
            Some((_, scale, dims)) => Unit {
                dims: dims.iter().map(|(d, e)| (d.to_string(), *e)).collect(),
                scale: *scale,
            },
            None => Unit {
                dims: [(sym.to_string(), 1)].into_iter().collect(),
                scale: 1.0,
            },
        }
    }

    fn mul_assign(&mut self, other: &Unit, exp: i32) {
        for (d, e) in &other.dims {
            let v = self.dims.entry(d.clone()).or_insert(0);
            // Saturating: a runaway power is absurd but must not overflow.
            *v = v.saturating_add(e.saturating_mul(exp));
            if *v == 0 {
                self.dims.remove(d);
            }
        }
        self.scale *= other.scale.powi(exp);
    }

    pub fn mul(&self, other: &Unit) -> Unit {
        let mut u = self.clone();
        u.mul_assign(other, 1);
        u
    }

    pub fn div(&self, other: &Unit) -> Unit {
        let mut u = self.clone();
        u.mul_assign(other, -1);
        u
    }

    pub fn powi(&self, n: i32) -> Unit {
        let mut u = Unit::one();
        u.mul_assign(self, n);
        u
    }

    /// The square root, if every exponent is even.
    pub fn sqrt(&self) -> Option<Unit> {
        if self.dims.values().any(|e| e % 2 != 0) {
            return None;
        }
        Some(Unit {
            dims: self.dims.iter().map(|(d, e)| (d.clone(), e / 2)).collect(),
            scale: self.scale.sqrt(),
        })
    }

    /// The dimensions without the angle (rad compares equal to 1, as in SI).
    fn physical(&self) -> impl Iterator<Item = (&String, &i32)> {
        self.dims.iter().filter(|(d, _)| d.as_str() != ANGLE)
    }

    /// Same dimensions (the angle aside), whatever the scale.
    pub fn same_dimension(&self, other: &Unit) -> bool {
        self.physical().eq(other.physical())
    }

    /// Interchangeable in a sum: same dimensions and the same scale (equal scales match even
    /// where their ratio is not a number, e.g. one that underflowed to 0).
    pub fn same(&self, other: &Unit) -> bool {
        self.same_dimension(other)
            && (self.scale.to_bits() == other.scale.to_bits()
                || (self.scale / other.scale - 1.0).abs() < 1e-12)
    }

    /// A pure number (an angle in radians counts as one).
    pub fn is_number(&self) -> bool {
        self.physical().next().is_none() && (self.scale - 1.0).abs() < 1e-12
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Named only where the name is unambiguous (a torque N*m is not shown as J).
        const SHOWN: &[&str] = &[
            "N", "N*m", "N*m/rad", "N/m", "V", "kgf", "deg", "rad", "rad/s", "rad/s^2", "s", "1/s",
            "m", "m/s", "m/s^2", "kg", "A",
        ];
        if let Some(name) = SHOWN
            .iter()
            .find(|n| Unit::parse(n).is_ok_and(|u| u.dims == self.dims && u.scale == self.scale))
        {
            return f.write_str(name);
        }
        let part = |pos: bool| -> Vec<String> {
            self.dims
                .iter()
                .filter(|(_, e)| (**e > 0) == pos)
                .map(|(d, e)| match e.unsigned_abs() {
                    1 => d.clone(),
                    n => format!("{d}^{n}"),
                })
                .collect()
        };
        let (num, den) = (part(true), part(false));
        let mut s = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        if !den.is_empty() {
            s.push('/');
            s.push_str(&den.join("/"));
        }
        if (self.scale - 1.0).abs() > 1e-12 {
            s = format!("{s} (scale {})", self.scale);
        }
        f.write_str(&s)
    }
}
