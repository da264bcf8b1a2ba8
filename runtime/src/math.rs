//! The pinned math library. The interpreter, the constant folder and the JIT (as registered
//! symbols) all call exactly these functions, so traces are bit-identical across backends and
//! machines: transcendental functions come from the pure-Rust `libm` crate, never the system libm.
//!
//! Every function is `extern "C"` so that generated code can call it directly.

/// `tanh(x)`
pub extern "C" fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}
/// `exp(x)`
pub extern "C" fn exp(x: f64) -> f64 {
    libm::exp(x)
}
/// Natural logarithm.
pub extern "C" fn log(x: f64) -> f64 {
    libm::log(x)
}
/// `sqrt(x)` (IEEE correctly rounded).
pub extern "C" fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}
pub extern "C" fn sin(x: f64) -> f64 {
    libm::sin(x)
}
pub extern "C" fn cos(x: f64) -> f64 {
    libm::cos(x)
}
pub extern "C" fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}
pub extern "C" fn floor(x: f64) -> f64 {
    libm::floor(x)
}
pub extern "C" fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}
/// Rounds half away from zero.
pub extern "C" fn round(x: f64) -> f64 {
    libm::round(x)
}
/// `a % b`: the IEEE remainder with the sign of `a` (C `fmod`), exact.
pub extern "C" fn fmod(a: f64, b: f64) -> f64 {
    libm::fmod(a, b)
}
/// Hyperbolic sine.
pub extern "C" fn sinh(x: f64) -> f64 {
    libm::sinh(x)
}
/// Hyperbolic cosine.
pub extern "C" fn cosh(x: f64) -> f64 {
    libm::cosh(x)
}
/// The angle of the point `(x, y)` in (-pi, pi] (`atan2(0, 0) = 0`).
pub extern "C" fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
/// SplitMix64's finaliser: a bijection of 64-bit words that mixes every input bit into every
/// output bit (Steele, Lea and Flood, 2014).
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A standard normal sample, a pure function of `stream` (the noise source: the run's seed
/// and the call's number) and `key` (its step counter): counter-based, so every backend and
/// every artefact draws the same sequence and nothing is stored but the counter. The bits of
/// both arguments are hashed with [`splitmix64`]; two 53-bit uniforms `u1` in (0, 1] and `u2`
/// in [0, 1) give `sqrt(-2 ln u1) * cos(2 pi u2)` (Box–Muller), with the pinned `log` and `cos`.
pub extern "C" fn gauss(stream: f64, key: f64) -> f64 {
    let h1 = splitmix64(stream.to_bits() ^ splitmix64(key.to_bits()));
    let h2 = splitmix64(h1 ^ 0xD1B5_4A32_D192_ED03);
    let scale = 1.0 / 9_007_199_254_740_992.0; // 2^-53
    let u1 = ((h1 >> 11) as f64 + 1.0) * scale;
    let u2 = (h2 >> 11) as f64 * scale;
    sqrt(-2.0 * log(u1)) * cos(std::f64::consts::TAU * u2)
}
/// `1` for a positive number, `-1` for a negative one; a zero (of either sign) and NaN are
/// returned as they are.
pub extern "C" fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}
/// Logistic sigmoid `1 / (1 + exp(-x))`, evaluated in exactly that order.
pub extern "C" fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + libm::exp(-x))
}

/// `max(a, b) = if a > b then a else b` (one `maxsd`-shaped select; NaN in `a` yields `b`).
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}
/// `min(a, b) = if a < b then a else b`.
#[inline]
pub fn min(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}
/// `clamp(x, lo, hi) = min(max(x, lo), hi)`.
#[inline]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    min(max(x, lo), hi)
}
/// Absolute value (clears the sign bit).
#[inline]
pub fn abs(x: f64) -> f64 {
    x.abs()
}

/// Truth of a boolean stored as f64 (`0.0` is false, anything else true).
#[inline]
pub fn truth(x: f64) -> bool {
    x != 0.0
}
/// Boolean to its f64 encoding (`1.0` / `0.0`).
#[inline]
pub fn from_bool(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Run-time delay-line read position: `floor(k)` clamped to `0..=len`, NaN reads position 0.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(k >= 1.0)` is true for NaN on purpose
pub fn delay_position(k: f64, len: usize) -> usize {
    if !(k >= 1.0) {
        0
    } else if k >= len as f64 {
        len
    } else {
        k as usize
    }
}
