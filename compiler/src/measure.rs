//! Measurements on recorded signals, shared by the claim tests and `spinal test` assertions.
//! Times are in samples (steps); multiply by `dt` for seconds.

/// Upward crossings of `level`, at fractional sample positions (linear interpolation).
pub fn upward_crossings(x: &[f64], level: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..x.len() {
        let (a, b) = (x[i - 1] - level, x[i] - level);
        if a < 0.0 && b >= 0.0 {
            out.push((i - 1) as f64 + a / (a - b));
        }
    }
    out
}

pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Mean period from upward crossings of the signal's mean; `None` with fewer than 3 crossings.
pub fn period(x: &[f64]) -> Option<f64> {
    let c = upward_crossings(x, mean(x));
    if c.len() < 3 {
        return None;
    }
    Some((c[c.len() - 1] - c[0]) / (c.len() - 1) as f64)
}

/// Cycles per sample.
pub fn frequency(x: &[f64]) -> Option<f64> {
    period(x).map(|p| 1.0 / p)
}

/// Half the peak-to-peak range.
pub fn amplitude(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    if x.is_empty() { 0.0 } else { (hi - lo) / 2.0 }
}

/// How far `b` lags `a`, as a fraction of a cycle in [0, 1): the mean over `a`'s upward
/// crossings of the delay to `b`'s next upward crossing, divided by the period of `a`.
pub fn phase_lag(a: &[f64], b: &[f64]) -> Option<f64> {
    let t = period(a)?;
    let ca = upward_crossings(a, mean(a));
    let cb = upward_crossings(b, mean(b));
    let mut lags = Vec::new();
    for &x in &ca {
        if let Some(&y) = cb.iter().find(|&&y| y >= x) {
            lags.push(((y - x) / t).rem_euclid(1.0));
        }
    }
    if lags.is_empty() {
        return None;
    }
    // Average on the circle, so lags near 0 and near 1 do not cancel.
    let (s, c) = lags.iter().fold((0.0, 0.0), |(s, c), l| {
        let a = l * std::f64::consts::TAU;
        (s + a.sin(), c + a.cos())
    });
    Some((s.atan2(c) / std::f64::consts::TAU).rem_euclid(1.0))
}

/// First sample after which `x` stays within `tol` of `target`.
pub fn settling_step(x: &[f64], target: f64, tol: f64) -> Option<usize> {
    let last_out = x.iter().rposition(|v| (v - target).abs() > tol);
    match last_out {
        None => Some(0),
        Some(i) if i + 1 < x.len() => Some(i + 1),
        Some(_) => None,
    }
}

/// Smallest `q <= max_q` such that the last `window` samples repeat with period `q` (within
/// `tol`): the exact period of a discrete map's orbit.
pub fn exact_period(x: &[f64], max_q: usize, window: usize, tol: f64) -> Option<usize> {
    let n = x.len();
    (1..=max_q)
        .find(|&q| n >= window + q && (n - window..n).all(|i| (x[i] - x[i - q]).abs() <= tol))
}

/// Fraction of samples above `level`.
pub fn fraction_above(x: &[f64], level: f64) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().filter(|&&v| v > level).count() as f64 / x.len() as f64
    }
}

/// Pearson correlation of two equally long signals.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}
