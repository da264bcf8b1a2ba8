//! CMA-ES (Hansen's covariance matrix adaptation evolution strategy, the `(μ/μ_w, λ)` form with
//! rank-one and rank-μ updates and cumulative step-size adaptation), maximising over the unit
//! box `[0, 1]^n`. `spinal tune` maps each tuned parameter's range onto one axis.
//!
//! Deterministic: the samples come from one seeded [`SplitMix64`] and the pinned math; a
//! sample outside the box is repaired to its nearest point, and the repaired point is what
//! the update learns from.

// The updates are written with indices, as in the equations they follow.
#![allow(clippy::needless_range_loop)]

use spinal_runtime::math;
use spinal_runtime::rng::SplitMix64;

/// The strategy's state between generations.
#[derive(Clone, Debug)]
pub struct Cmaes {
    n: usize,
    pub lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
    pub mean: Vec<f64>,
    pub sigma: f64,
    /// Covariance (row-major n x n), its eigenvectors (columns of `b`) and the square roots of
    /// its eigenvalues.
    c: Vec<f64>,
    b: Vec<f64>,
    d: Vec<f64>,
    pc: Vec<f64>,
    ps: Vec<f64>,
    generation: u64,
    rng: SplitMix64,
}

impl Cmaes {
    /// Starts at `mean` (in the unit box) with step `sigma`; `lambda` candidates a generation
    /// (`None`: `4 + floor(3 ln n)`).
    pub fn new(mean: Vec<f64>, sigma: f64, lambda: Option<usize>, seed: u64) -> Cmaes {
        let n = mean.len().max(1);
        let nf = n as f64;
        let lambda = lambda
            .unwrap_or(4 + (3.0 * math::log(nf)).floor() as usize)
            .max(2);
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| math::log(mu as f64 + 0.5) - math::log(i as f64))
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let cs = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let c1 = 2.0 / ((nf + 1.3) * (nf + 1.3) + mu_eff);
        let cmu = (1.0 - c1)
            .min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0) * (nf + 2.0) + mu_eff));
        let damps = 1.0 + 2.0 * (math::sqrt((mu_eff - 1.0) / (nf + 1.0)) - 1.0).max(0.0) + cs;
        let chi_n = math::sqrt(nf) * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let mut eye = vec![0.0; n * n];
        for i in 0..n {
            eye[i * n + i] = 1.0;
        }
        Cmaes {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
            mean,
            sigma,
            c: eye.clone(),
            b: eye,
            d: vec![1.0; n],
            pc: vec![0.0; n],
            ps: vec![0.0; n],
            generation: 0,
            rng: SplitMix64(seed),
        }
    }

    /// The next generation's candidates, each in the unit box.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        (0..self.lambda)
            .map(|_| {
                let z: Vec<f64> = (0..n).map(|_| self.rng.gauss()).collect();
                (0..n)
                    .map(|i| {
                        let y: f64 = (0..n).map(|j| self.b[i * n + j] * self.d[j] * z[j]).sum();
                        (self.mean[i] + self.sigma * y).clamp(0.0, 1.0)
                    })
                    .collect()
            })
            .collect()
    }

    /// Learns from the candidates of [`ask`](Self::ask) and their scores (higher is better; a
    /// NaN counts as the worst).
    pub fn tell(&mut self, xs: &[Vec<f64>], scores: &[f64]) {
        let n = self.n;
        let mut order: Vec<usize> = (0..xs.len()).collect();
        let key = |k: usize| {
            if scores[k].is_nan() {
                f64::NEG_INFINITY
            } else {
                scores[k]
            }
        };
        order.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
        let old = self.mean.clone();
        let sel: Vec<&Vec<f64>> = order.iter().take(self.mu).map(|&k| &xs[k]).collect();
        for i in 0..n {
            self.mean[i] = sel.iter().zip(&self.weights).map(|(x, w)| w * x[i]).sum();
        }
        let yw: Vec<f64> = (0..n)
            .map(|i| (self.mean[i] - old[i]) / self.sigma)
            .collect();
        // C^{-1/2} y_w = B D^{-1} B^T y_w.
        let bt_y: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| self.b[i * n + j] * yw[i]).sum::<f64>() / self.d[j])
            .collect();
        let inv_sqrt_y: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| self.b[i * n + j] * bt_y[j]).sum())
            .collect();
        let k_s = math::sqrt(self.cs * (2.0 - self.cs) * self.mu_eff);
        for i in 0..n {
            self.ps[i] = (1.0 - self.cs) * self.ps[i] + k_s * inv_sqrt_y[i];
        }
        let ps_norm = math::sqrt(self.ps.iter().map(|v| v * v).sum());
        self.generation += 1;
        let decay = 1.0 - math::pow(1.0 - self.cs, 2.0 * self.generation as f64);
        let hsig = ps_norm / math::sqrt(decay) / self.chi_n < 1.4 + 2.0 / (n as f64 + 1.0);
        let k_c = math::sqrt(self.cc * (2.0 - self.cc) * self.mu_eff);
        for i in 0..n {
            self.pc[i] = (1.0 - self.cc) * self.pc[i] + if hsig { k_c * yw[i] } else { 0.0 };
        }
        let ys: Vec<Vec<f64>> = sel
            .iter()
            .map(|x| (0..n).map(|i| (x[i] - old[i]) / self.sigma).collect())
            .collect();
        let delta = if hsig { 0.0 } else { self.cc * (2.0 - self.cc) };
        for i in 0..n {
            for j in 0..n {
                let rank_mu: f64 = ys
                    .iter()
                    .zip(&self.weights)
                    .map(|(y, w)| w * y[i] * y[j])
                    .sum();
                let k = i * n + j;
                self.c[k] = (1.0 - self.c1 - self.cmu) * self.c[k]
                    + self.c1 * (self.pc[i] * self.pc[j] + delta * self.c[k])
                    + self.cmu * rank_mu;
            }
        }
        self.sigma *= math::exp((self.cs / self.damps) * (ps_norm / self.chi_n - 1.0));
        // Keep the step within the box's scale.
        self.sigma = self.sigma.clamp(1e-12, 1.0);
        self.decompose();
    }

    /// B and D from C (cyclic Jacobi rotations; n is small).
    fn decompose(&mut self) {
        let n = self.n;
        let mut a = self.c.clone();
        // Symmetric by construction; make it exactly so.
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (a[i * n + j] + a[j * n + i]);
                a[i * n + j] = m;
                a[j * n + i] = m;
            }
        }
        let mut v = vec![0.0; n * n];
        for i in 0..n {
            v[i * n + i] = 1.0;
        }
        for _sweep in 0..64 {
            let off: f64 = (0..n)
                .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
                .map(|(i, j)| a[i * n + j] * a[i * n + j])
                .sum();
            if off < 1e-30 {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    let apq = a[p * n + q];
                    if apq.abs() < 1e-300 {
                        continue;
                    }
                    let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                    // The smaller root of t^2 + 2 theta t - 1 = 0.
                    let t = if theta >= 0.0 {
                        1.0 / (theta + math::sqrt(theta * theta + 1.0))
                    } else {
                        -1.0 / (-theta + math::sqrt(theta * theta + 1.0))
                    };
                    let c = 1.0 / math::sqrt(t * t + 1.0);
                    let s = t * c;
                    for k in 0..n {
                        let (akp, akq) = (a[k * n + p], a[k * n + q]);
                        a[k * n + p] = c * akp - s * akq;
                        a[k * n + q] = s * akp + c * akq;
                    }
                    for k in 0..n {
                        let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                        a[p * n + k] = c * apk - s * aqk;
                        a[q * n + k] = s * apk + c * aqk;
                    }
                    for k in 0..n {
                        let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                        v[k * n + p] = c * vkp - s * vkq;
                        v[k * n + q] = s * vkp + c * vkq;
                    }
                }
            }
        }
        self.b = v;
        self.d = (0..n)
            .map(|i| math::sqrt(a[i * n + i].max(1e-20)))
            .collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rotated, badly scaled quadratic with its top at (0.7, 0.2, 0.55): CMA-ES finds it.
    #[test]
    fn it_finds_the_top_of_a_tilted_quadratic() {
        let top = [0.7, 0.2, 0.55];
        let f = |x: &[f64]| {
            let (a, b, c) = (x[0] - top[0], x[1] - top[1], x[2] - top[2]);
            -(a + b) * (a + b) - 30.0 * (a - b) * (a - b) - 5.0 * c * c
        };
        let mut es = Cmaes::new(vec![0.5; 3], 0.3, None, 7);
        for _ in 0..120 {
            let xs = es.ask();
            let s: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            es.tell(&xs, &s);
        }
        for (m, t) in es.mean.iter().zip(top) {
            assert!((m - t).abs() < 1e-3, "{:?}", es.mean);
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_run_and_samples_stay_in_the_box() {
        let run = |seed| {
            let mut es = Cmaes::new(vec![0.9, 0.1], 0.5, Some(6), seed);
            let mut all = Vec::new();
            for _ in 0..5 {
                let xs = es.ask();
                assert!(xs.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
                let s: Vec<f64> = xs.iter().map(|x| -(x[0] - 0.3).powi(2) - x[1]).collect();
                es.tell(&xs, &s);
                all.extend(xs);
            }
            all
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
