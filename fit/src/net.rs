//! The 2–8–3 leg network and its Levenberg–Marquardt fit.
//!
//! ```text
//! h = tanh(W1 [x, y] + b1)        q = W2 h + b2
//! ```
//!
//! (W1: 8×2, b1: 8, W2: 3×8, b2: 3; 51 parameters, in that order in the parameter vector.)

use nalgebra::{DMatrix, DVector};

pub const HIDDEN: usize = 8;
pub const OUTPUTS: usize = 3;
/// One training or test point: the oscillator's (x, y) and the three joint angles wanted there.
pub type Sample = ([f64; 2], [f64; OUTPUTS]);

const N_PARAMS: usize = HIDDEN * 2 + HIDDEN + OUTPUTS * HIDDEN + OUTPUTS;

#[derive(Clone, Debug, PartialEq)]
pub struct Net {
    pub w1: [[f64; 2]; HIDDEN],
    pub b1: [f64; HIDDEN],
    pub w2: [[f64; HIDDEN]; OUTPUTS],
    pub b2: [f64; OUTPUTS],
}

/// How far the network is from its targets (radians).
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    pub rms_rad: f64,
    pub max_rad: f64,
    /// Per joint (coxa, femur, tibia), the largest error.
    pub max_per_joint_rad: [f64; OUTPUTS],
}

impl Net {
    pub fn eval(&self, inp: [f64; 2]) -> [f64; OUTPUTS] {
        let h = self.hidden(inp);
        std::array::from_fn(|k| {
            let mut s = self.b2[k];
            for (n, hn) in h.iter().enumerate() {
                s += self.w2[k][n] * hn;
            }
            s
        })
    }

    fn hidden(&self, inp: [f64; 2]) -> [f64; HIDDEN] {
        std::array::from_fn(|n| {
            libm::tanh(self.w1[n][0] * inp[0] + self.w1[n][1] * inp[1] + self.b1[n])
        })
    }

    fn to_vec(&self) -> DVector<f64> {
        let mut v = Vec::with_capacity(N_PARAMS);
        self.w1.iter().for_each(|r| v.extend_from_slice(r));
        v.extend_from_slice(&self.b1);
        self.w2.iter().for_each(|r| v.extend_from_slice(r));
        v.extend_from_slice(&self.b2);
        DVector::from_vec(v)
    }

    fn from_vec(v: &DVector<f64>) -> Net {
        let mut it = v.iter().copied();
        let mut next = || it.next().expect("51 parameters");
        Net {
            w1: std::array::from_fn(|_| [next(), next()]),
            b1: std::array::from_fn(|_| next()),
            w2: std::array::from_fn(|_| std::array::from_fn(|_| next())),
            b2: std::array::from_fn(|_| next()),
        }
    }

    /// Errors against `(input, target)` samples.
    pub fn report(&self, samples: &[Sample]) -> FitReport {
        let (mut sq, mut max, mut per) = (0.0, 0.0f64, [0.0f64; OUTPUTS]);
        for (inp, q) in samples {
            let out = self.eval(*inp);
            for k in 0..OUTPUTS {
                let e = (out[k] - q[k]).abs();
                sq += e * e;
                max = max.max(e);
                per[k] = per[k].max(e);
            }
        }
        FitReport {
            rms_rad: (sq / (samples.len() * OUTPUTS) as f64).sqrt(),
            max_rad: max,
            max_per_joint_rad: per,
        }
    }

    /// Residuals (output − target, sample-major) and their Jacobian.
    fn residuals(&self, samples: &[Sample]) -> (DVector<f64>, DMatrix<f64>) {
        let rows = samples.len() * OUTPUTS;
        let mut r = DVector::zeros(rows);
        let mut j = DMatrix::zeros(rows, N_PARAMS);
        let (b1_at, w2_at) = (2 * HIDDEN, 3 * HIDDEN);
        let b2_at = w2_at + OUTPUTS * HIDDEN;
        for (s, (inp, q)) in samples.iter().enumerate() {
            let h = self.hidden(*inp);
            let out = self.eval(*inp);
            for k in 0..OUTPUTS {
                let row = s * OUTPUTS + k;
                r[row] = out[k] - q[k];
                for n in 0..HIDDEN {
                    let dh = self.w2[k][n] * (1.0 - h[n] * h[n]);
                    j[(row, 2 * n)] = dh * inp[0];
                    j[(row, 2 * n + 1)] = dh * inp[1];
                    j[(row, b1_at + n)] = dh;
                    j[(row, w2_at + k * HIDDEN + n)] = h[n];
                }
                j[(row, b2_at + k)] = 1.0;
            }
        }
        (r, j)
    }
}

/// SplitMix64: a small, fixed generator so that a fit is the same on every machine.
struct Rng(u64);

impl Rng {
    fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [−a, a].
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next_unit() - 1.0)
    }
}

fn initial(seed: u64, samples: &[Sample]) -> Net {
    let mut rng = Rng(seed);
    let mut mean = [0.0; OUTPUTS];
    for (_, q) in samples {
        for k in 0..OUTPUTS {
            mean[k] += q[k] / samples.len() as f64;
        }
    }
    Net {
        w1: std::array::from_fn(|_| [rng.sym(1.5), rng.sym(1.5)]),
        b1: std::array::from_fn(|_| rng.sym(1.0)),
        w2: std::array::from_fn(|_| std::array::from_fn(|_| rng.sym(0.5))),
        b2: mean,
    }
}

/// Fits a network to `samples` by Levenberg–Marquardt (Marquardt's diagonal scaling), from
/// `starts` seeded initial networks; returns the one with the smallest squared error.
pub fn fit(samples: &[Sample], starts: u64, iterations: usize) -> Net {
    let mut best: Option<(f64, Net)> = None;
    for seed in 1..=starts.max(1) {
        let net = descend(initial(seed, samples), samples, iterations);
        let cost = net.residuals(samples).0.norm_squared();
        if best.as_ref().is_none_or(|(c, _)| cost < *c) {
            best = Some((cost, net));
        }
    }
    best.expect("at least one start").1
}

fn descend(mut net: Net, samples: &[Sample], iterations: usize) -> Net {
    let mut lambda = 1e-3;
    let (mut r, mut j) = net.residuals(samples);
    let mut cost = r.norm_squared();
    for _ in 0..iterations {
        let jtj = j.tr_mul(&j);
        let g = j.tr_mul(&r);
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj.clone();
            for i in 0..N_PARAMS {
                a[(i, i)] += lambda * (jtj[(i, i)] + 1e-12);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 4.0;
                continue;
            };
            let step = chol.solve(&g);
            let cand = Net::from_vec(&(net.to_vec() - step));
            let (cr, cj) = cand.residuals(samples);
            let c = cr.norm_squared();
            if c < cost {
                (net, r, j, cost) = (cand, cr, cj, c);
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    net
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_a_smooth_map_of_the_circle() {
        let samples: Vec<_> = (0..60)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / 60.0;
                let (y, x) = th.sin_cos();
                ([x, y], [0.3 * x, 0.5 * y * y - 0.2, (x + y).tanh()])
            })
            .collect();
        let net = fit(&samples, 2, 150);
        let rep = net.report(&samples);
        assert!(rep.max_rad < 1e-3, "{rep:?}");
        // The same inputs give the same network (fixed seeds, fixed order).
        assert_eq!(net, fit(&samples, 2, 150));
    }
}
