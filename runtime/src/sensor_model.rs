//! Sensors as real sensors: what a reading goes through between the physical quantity and the
//! circuit's input port, in port units, before the input guard (so a noisy reading outside a
//! port's plausible range is a fault, as on a robot). Per tick, in this order:
//!
//! 1. `rate_hz`: sample and hold below the control rate (a new sample every `1 / rate_hz` s);
//! 2. `dropout`: with this probability per sample, the value is not updated (the last one stays);
//! 3. `delay_s`: transport delay, whole ticks (the reading of that many ticks ago);
//! 4. `bias`: a constant drawn once per run, uniform in `±bias`;
//! 5. `noise`: Gaussian with standard deviation `noise`, drawn anew every sample;
//! 6. `quantize`: rounded to a multiple of this step (an encoder's resolution, an ADC's LSB).
//!
//! Randomness comes only from the run's seed (SplitMix64 per port; Gaussian by Box–Muller
//! through the pinned math), so a rerun with the same seed reads the same values. A channel
//! allocates its delay buffer when it is made, never while it runs.

use crate::math;

/// One sensor's imperfections (all off: an ideal sensor).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorModel {
    /// Gaussian standard deviation, port units.
    pub noise: f64,
    /// A constant offset drawn once per run, uniformly in ±`bias` (port units).
    pub bias: f64,
    /// Transport delay in seconds, rounded to whole ticks.
    pub delay_s: f64,
    /// Quantisation step, port units (0: none).
    pub quantize: f64,
    /// Sampling rate (Hz) below the control rate: sample and hold (0: every tick).
    pub rate_hz: f64,
    /// Probability per sample that the value is not updated.
    pub dropout: f64,
}

impl SensorModel {
    /// Why the model cannot be used, if it cannot.
    pub fn check(&self) -> Result<(), String> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        for (name, v) in [
            ("noise", self.noise),
            ("bias", self.bias),
            ("delay_s", self.delay_s),
            ("quantize", self.quantize),
            ("rate_hz", self.rate_hz),
        ] {
            if !ok(v) {
                return Err(format!("`{name}` must be a finite number >= 0, not {v}"));
            }
        }
        if !(0.0..=1.0).contains(&self.dropout) {
            return Err(format!(
                "`dropout` is a probability (0 to 1), not {}",
                self.dropout
            ));
        }
        Ok(())
    }

    /// The same sensor with its noise, bias and dropout scaled by `f` (`--model
    /// sensor_noise=F`); `f = 0` is the ideal sensor (every imperfection off).
    pub fn scaled(&self, f: f64) -> SensorModel {
        if f == 0.0 {
            return SensorModel::default();
        }
        SensorModel {
            noise: self.noise * f,
            bias: self.bias * f,
            dropout: (self.dropout * f).min(1.0),
            ..*self
        }
    }
}

use crate::rng::SplitMix64 as Rng;

/// One input's sensor while a run goes: its model, state and random stream.
#[derive(Clone, Debug)]
pub struct SensorChannel {
    model: SensorModel,
    bias: f64,
    /// The last `delay` sampled values, oldest first at `head`.
    ring: Vec<f64>,
    head: usize,
    /// The value being held between samples, before delay, bias and noise.
    held: f64,
    noisy: f64,
    next_sample_t: f64,
    primed: bool,
    rng: Rng,
}

impl SensorChannel {
    /// A channel for input `port` of a run seeded `seed`, at `rate_hz` ticks per second.
    pub fn new(model: SensorModel, seed: u64, port: usize, rate_hz: f64) -> SensorChannel {
        let mut rng = Rng(seed ^ (port as u64 + 1).wrapping_mul(0xA076_1D64_78BD_642F));
        let bias = if model.bias > 0.0 {
            model.bias * (2.0 * rng.unit() - 1.0)
        } else {
            0.0
        };
        let delay = (model.delay_s * rate_hz).round().max(0.0) as usize;
        SensorChannel {
            model,
            bias,
            ring: vec![f64::NAN; delay],
            head: 0,
            held: f64::NAN,
            noisy: f64::NAN,
            next_sample_t: 0.0,
            primed: false,
            rng,
        }
    }

    /// The reading at time `t` of a true value `v`.
    pub fn read(&mut self, t: f64, v: f64) -> f64 {
        let m = self.model;
        let sample = m.rate_hz <= 0.0 || t + 1e-12 >= self.next_sample_t || !self.primed;
        if sample {
            if m.rate_hz > 0.0 {
                let period = 1.0 / m.rate_hz;
                self.next_sample_t = if self.primed {
                    self.next_sample_t + period
                } else {
                    t + period
                };
            }
            let dropped = self.primed && m.dropout > 0.0 && self.rng.unit() <= m.dropout;
            if !dropped {
                self.held = v;
            }
        }
        // Delay: the ring holds the last `len` held values; before it is full, the first one.
        let mut x = self.held;
        if !self.ring.is_empty() {
            if !self.primed {
                self.ring.iter_mut().for_each(|r| *r = self.held);
            }
            let out = self.ring[self.head];
            self.ring[self.head] = self.held;
            self.head = (self.head + 1) % self.ring.len();
            x = out;
        }
        self.primed = true;
        if !x.is_finite() {
            return x;
        }
        if sample || m.rate_hz <= 0.0 {
            let noise = if m.noise > 0.0 {
                m.noise * self.rng.gauss()
            } else {
                0.0
            };
            self.noisy = x + self.bias + noise;
        } else {
            // Between samples the converter holds its last output (noise included); the delay
            // line still moves.
            self.noisy = if self.ring.is_empty() {
                self.noisy
            } else {
                x + self.bias
            };
        }
        let mut y = self.noisy;
        if m.quantize > 0.0 {
            y = math::round(y / m.quantize) * m.quantize;
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(m: SensorModel, seed: u64, xs: impl Iterator<Item = f64>) -> Vec<f64> {
        let mut c = SensorChannel::new(m, seed, 0, 1000.0);
        xs.enumerate()
            .map(|(k, v)| c.read(k as f64 / 1000.0, v))
            .collect()
    }

    #[test]
    fn an_ideal_sensor_reads_the_truth() {
        let xs: Vec<f64> = (0..50).map(|k| (k as f64 * 0.1).sin()).collect();
        assert_eq!(run(SensorModel::default(), 3, xs.iter().copied()), xs);
    }

    #[test]
    fn noise_has_its_standard_deviation_and_repeats_with_its_seed() {
        let m = SensorModel {
            noise: 0.5,
            ..Default::default()
        };
        let a = run(m, 7, std::iter::repeat_n(1.0, 20_000));
        assert_eq!(a, run(m, 7, std::iter::repeat_n(1.0, 20_000)));
        assert_ne!(a, run(m, 8, std::iter::repeat_n(1.0, 20_000)));
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        assert!(
            (mean - 1.0).abs() < 0.02 && (sd - 0.5).abs() < 0.02,
            "{mean} {sd}"
        );
    }

    #[test]
    fn delay_quantize_rate_bias_and_dropout() {
        let ramp = || (0..10).map(|k| k as f64);
        let delayed = run(
            SensorModel {
                delay_s: 0.003,
                ..Default::default()
            },
            0,
            ramp(),
        );
        assert_eq!(delayed, [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let q = run(
            SensorModel {
                quantize: 0.25,
                ..Default::default()
            },
            0,
            [0.1, 0.13, 0.37, -0.2].into_iter(),
        );
        assert_eq!(q, [0.0, 0.25, 0.25, -0.25]);
        let slow = run(
            SensorModel {
                rate_hz: 250.0,
                ..Default::default()
            },
            0,
            ramp(),
        );
        assert_eq!(slow, [0.0, 0.0, 0.0, 0.0, 4.0, 4.0, 4.0, 4.0, 8.0, 8.0]);
        let biased = run(
            SensorModel {
                bias: 0.1,
                ..Default::default()
            },
            5,
            std::iter::repeat_n(0.0, 5),
        );
        assert!(
            biased
                .iter()
                .all(|&b| b == biased[0] && b.abs() <= 0.1 && b != 0.0)
        );
        let dropped = run(
            SensorModel {
                dropout: 1.0,
                ..Default::default()
            },
            0,
            ramp(),
        );
        assert_eq!(
            dropped,
            vec![0.0; 10],
            "every update dropped after the first"
        );
        let m = SensorModel {
            noise: 1.0,
            bias: 1.0,
            dropout: 0.5,
            delay_s: 0.01,
            ..Default::default()
        };
        assert_eq!(m.scaled(0.0), SensorModel::default());
        assert_eq!(m.scaled(0.5).noise, 0.5);
        assert!(
            SensorModel {
                dropout: 2.0,
                ..Default::default()
            }
            .check()
            .is_err()
        );
    }
}
