//! The one random generator of Spinal's runs: SplitMix64 (Steele, Lea and Flood 2014), whose
//! whole state is one `u64`, so every stream is a function of its seed alone; uniform numbers
//! from its top 53 bits and normal ones by Box–Muller through the pinned math
//! ([`crate::math`]), so a seeded run draws the same numbers on every machine. Sensor noise,
//! procedural terrain and the draws of trials all use it.

use crate::math;

#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in (0, 1] (never 0: safe under a logarithm).
    pub fn unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal: Box–Muller, one value per call.
    pub fn gauss(&mut self) -> f64 {
        let (u1, u2) = (self.unit(), self.unit());
        math::sqrt(-2.0 * math::log(u1)) * math::cos(std::f64::consts::TAU * u2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_splitmix64() {
        // The reference values of SplitMix64 seeded with 1234567.
        let mut g = SplitMix64(1234567);
        assert_eq!(g.next_u64(), 6457827717110365317);
        assert_eq!(g.next_u64(), 3203168211198807973);
        let mut h = SplitMix64(9);
        let xs: Vec<f64> = (0..1000).map(|_| h.next_f64()).collect();
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
    }
}
