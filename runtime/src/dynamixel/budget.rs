//! What one tick costs on a Dynamixel bus (the wire-time arithmetic behind the start-up
//! warnings), and a histogram of reply latencies for the run report.

use std::time::Duration;

/// Bytes of a packet with `params` parameter bytes: header 4, ID 1, length 2, instruction 1,
/// CRC 2 (stuffing aside).
pub fn instruction_bytes(params: usize) -> usize {
    10 + params
}

/// Bytes of a status packet carrying `data` bytes (one more for the error field).
pub fn status_bytes(data: usize) -> usize {
    11 + data
}

/// One tick's traffic: a sync read of `block` bytes from `n_read` servos and their answers,
/// then sync writes of `writes` (register size, servo count) pairs.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    pub bytes: usize,
    /// `bytes` at the baud rate, 10 bits a byte (start, 8 data, stop).
    pub wire: Duration,
    /// Sum of the answering servos' return delays.
    pub delays: Duration,
}

impl Tick {
    pub fn plan(
        baud: u32,
        block: usize,
        n_read: usize,
        writes: &[(usize, usize)],
        return_delays_us: &[u32],
    ) -> Tick {
        let mut bytes = instruction_bytes(4 + n_read) + n_read * status_bytes(block);
        for &(size, n) in writes {
            bytes += instruction_bytes(4 + n * (1 + size));
        }
        let wire = Duration::from_nanos((bytes as u64 * 10 * 1_000_000_000) / u64::from(baud));
        let delays = Duration::from_micros(return_delays_us.iter().map(|&d| u64::from(d)).sum());
        Tick {
            bytes,
            wire,
            delays,
        }
    }

    pub fn total(&self) -> Duration {
        self.wire + self.delays
    }

    /// The warning for a control period this traffic cannot fit, with the arithmetic.
    pub fn warning(&self, rate_hz: f64, baud: u32, n_servos: usize) -> Option<String> {
        let period_us = 1e6 / rate_hz;
        let total_us = self.total().as_secs_f64() * 1e6;
        (total_us > period_us).then(|| {
            format!(
                "the bus cannot keep {rate_hz} Hz: a tick has {period_us:.0} us, and one sync read \
                 and the sync writes of {n_servos} servos need {total_us:.0} us ({} bytes at \
                 {baud} bit/s, 10 bits a byte: {:.0} us; plus return delays of {:.0} us in all). \
                 Raise the baud rate, lower the servos' return delay (`return_delay_us = 0`) or \
                 the rate",
                self.bytes,
                self.wire.as_secs_f64() * 1e6,
                self.delays.as_secs_f64() * 1e6
            )
        })
    }
}

/// Reply latencies in 1 us bins up to 20 ms (the last bin holds everything longer): median and
/// p99 without storing samples or allocating per tick.
#[derive(Clone, Debug)]
pub struct Latency {
    bins: Vec<u32>,
    count: u64,
}

impl Default for Latency {
    fn default() -> Self {
        Latency {
            bins: vec![0; 20_001],
            count: 0,
        }
    }
}

impl Latency {
    pub fn record(&mut self, d: Duration) {
        let us = (d.as_micros() as usize).min(self.bins.len() - 1);
        self.bins[us] = self.bins[us].saturating_add(1);
        self.count += 1;
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    /// The `q` quantile (0..=1) in microseconds, `None` before any sample.
    pub fn quantile_us(&self, q: f64) -> Option<usize> {
        if self.count == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (us, &n) in self.bins.iter().enumerate() {
            seen += u64::from(n);
            if seen >= rank {
                return Some(us);
            }
        }
        Some(self.bins.len() - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_servos_at_one_megabit_do_not_fit_a_millisecond() {
        // Sync read of 10 bytes from 4 servos: 18 + 4 x 21 = 102 bytes; sync write of 4 goal
        // currents (2 bytes): 10 + 4 + 12 = 26 bytes; 128 bytes = 1280 us at 1 Mbit/s.
        let t = Tick::plan(1_000_000, 10, 4, &[(2, 4)], &[0; 4]);
        assert_eq!(t.bytes, 128);
        assert_eq!(t.wire, Duration::from_micros(1280));
        let w = t.warning(1000.0, 1_000_000, 4).unwrap();
        assert!(w.contains("1280 us") && w.contains("128 bytes"), "{w}");
        let fast = Tick::plan(4_000_000, 10, 4, &[(2, 4)], &[0; 4]);
        assert_eq!(fast.warning(1000.0, 4_000_000, 4), None);
        // The factory return delay (500 us each) alone breaks 500 Hz.
        let slow = Tick::plan(4_000_000, 10, 4, &[(2, 4)], &[500; 4]);
        assert!(slow.warning(500.0, 4_000_000, 4).is_some());
    }

    #[test]
    fn latency_quantiles() {
        let mut l = Latency::default();
        assert_eq!(l.quantile_us(0.5), None);
        for us in 1..=100u64 {
            l.record(Duration::from_micros(us));
        }
        assert_eq!(l.quantile_us(0.5), Some(50));
        assert_eq!(l.quantile_us(0.99), Some(99));
        l.record(Duration::from_secs(1));
        assert_eq!(l.quantile_us(1.0), Some(20_000));
    }
}
