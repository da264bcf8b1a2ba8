//! What an `expect` line checks once its measure is taken (docs/language.md, "Test
//! scenarios"): a range, or an equality with another measure or a value within a tolerance;
//! periods and frequencies in seconds or hertz; phase lags on the circle.

use spinal_grammar::{Code, Diagnostic, ast};

/// A unit written on an expectation's numbers (`0.9s`, `700ms`, `0.7Hz`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasureUnit {
    Seconds,
    Millis,
    Hertz,
}

impl MeasureUnit {
    pub fn name(self) -> &'static str {
        match self {
            MeasureUnit::Seconds => "s",
            MeasureUnit::Millis => "ms",
            MeasureUnit::Hertz => "Hz",
        }
    }

    /// The unit `u` written after a number of measure `measure`; an error says which units the
    /// measure takes.
    pub fn parse(measure: &str, u: &ast::Ident) -> Result<MeasureUnit, Diagnostic> {
        let unit = match u.name.as_str() {
            "s" => MeasureUnit::Seconds,
            "ms" => MeasureUnit::Millis,
            _ => MeasureUnit::Hertz,
        };
        let fits = match measure {
            "period" => unit != MeasureUnit::Hertz,
            "frequency" => unit == MeasureUnit::Hertz,
            _ => false,
        };
        if fits {
            return Ok(unit);
        }
        let takes = match measure {
            "period" => "a period takes `s` or `ms` (without one it is in steps)",
            "frequency" => "a frequency takes `Hz` (without one it is in cycles per step)",
            _ => "only `period` (s, ms) and `frequency` (Hz) take units",
        };
        Err(Diagnostic::error(
            Code::UnitMismatch,
            format!("`{measure}` cannot be measured in `{}`", u.name),
            u.span,
        )
        .with_label_text("not a unit of this measure")
        .with_hint(takes))
    }

    /// A measure in steps (a period) or cycles per step (a frequency), in this unit.
    pub fn from_steps(self, v: f64, dt: f64) -> f64 {
        match self {
            MeasureUnit::Seconds => v * dt,
            MeasureUnit::Millis => v * dt * 1000.0,
            MeasureUnit::Hertz => v / dt,
        }
    }
}

/// What a measured value is checked against.
#[derive(Clone, Debug, PartialEq)]
pub enum Check {
    /// `in lo..hi`
    Range { lo: f64, hi: f64 },
    /// `== other within tol`, `other` a second measurement (of the same measure) or `value`
    Equals {
        other: Option<Vec<String>>,
        value: f64,
        tol: f64,
        percent: bool,
    },
}

/// Whether a measure lives on the circle (a phase lag, a fraction of a cycle): its ranges and
/// equalities then hold modulo 1.
pub fn is_circular(measure: &str) -> bool {
    measure == "lag"
}

/// The signed distance from `b` to `a` on the unit circle, in (−0.5, 0.5].
pub fn circular_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    if d > 0.5 { d - 1.0 } else { d }
}

/// Whether `measured` passes `check` (`rhs`: the other measurement of an `Equals` with one).
pub fn passes(check: &Check, measure: &str, measured: f64, rhs: Option<f64>) -> bool {
    let circular = is_circular(measure);
    match check {
        Check::Range { lo, hi } => {
            if circular {
                [-1.0, 0.0, 1.0]
                    .iter()
                    .any(|k| (lo..=hi).contains(&&(measured + k)))
            } else {
                (lo..=hi).contains(&&measured)
            }
        }
        Check::Equals {
            value,
            tol,
            percent,
            ..
        } => {
            let target = rhs.unwrap_or(*value);
            let diff = if circular {
                circular_difference(measured, target).abs()
            } else {
                (measured - target).abs()
            };
            let allowed = if *percent {
                tol / 100.0 * target.abs()
            } else {
                *tol
            };
            diff <= allowed
        }
    }
}

/// A measured number as people read it: 17 significant digits at most, and an exponent for
/// the very small and the very large (`3.757e-43`, not forty zeros).
pub fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() < 1e-4 || v.abs() >= 1e15) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
