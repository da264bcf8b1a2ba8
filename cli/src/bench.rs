//! `spinal bench`: times stepping only (no I/O) for the JIT and the interpreter, and for the
//! benchmark circuits of `shared/spec/bench.md` also a hand-written Rust version of the same
//! circuit, all in one process run. Figures are medians of several runs; the report gives ratios.

use std::hint::black_box;
use std::time::Instant;

use spinal_runtime::{Circuit, math};

/// Hand-written Rust reference implementations, in the reference operation order.
pub mod native {
    use super::math;

    // The benchmark circuits' values (shared with `crate::bench_host`).
    pub(crate) const TAU: f64 = 0.04;
    pub(crate) const TAU_A: f64 = 0.6;
    pub(crate) const BETA: f64 = 2.5;
    pub(crate) const W_FE: f64 = -2.0;
    pub(crate) const U0: f64 = 1.0;
    pub(crate) const W_C: f64 = -2.0;
    pub(crate) const DT: f64 = 0.001;
    /// The SO(2) weights alpha cos(phi), alpha sin(phi) of `so2.circuit`.
    pub(crate) const W11: f64 = 0.9605670814581051;
    pub(crate) const W12: f64 = 0.3121071643186969;
    /// Initial extensor states of quad4, and of ring oscillator `i`.
    pub(crate) const QUAD4_UE0: [f64; 4] = [0.01, 0.02, 0.03, 0.04];
    pub(crate) fn ring_ue0(i: usize) -> f64 {
        0.01 * ((i % 7) + 1) as f64
    }

    /// quad4: four Matsuoka oscillators, forward Euler.
    pub struct Quad4 {
        ue: [f64; 4],
        uf: [f64; 4],
        ve: [f64; 4],
        vf: [f64; 4],
        k1: f64,
        k2: f64,
    }

    impl Quad4 {
        pub fn new() -> Quad4 {
            Quad4 {
                ue: QUAD4_UE0,
                uf: [0.0; 4],
                ve: [0.0; 4],
                vf: [0.0; 4],
                k1: DT / TAU,
                k2: DT / TAU_A,
            }
        }

        #[inline(never)]
        #[allow(clippy::needless_range_loop)] // written as a Rust user would, one leg per index
        pub fn step(&mut self, out: &mut [f64; 4]) {
            let mut ye = [0.0; 4];
            let mut yf = [0.0; 4];
            for i in 0..4 {
                ye[i] = math::max(0.0, self.ue[i]);
                yf[i] = math::max(0.0, self.uf[i]);
            }
            for i in 0..4 {
                let se = W_C * ye[(i + 3) & 3] + W_C * ye[(i + 1) & 3];
                let due = (((-self.ue[i] + W_FE * yf[i]) - BETA * self.ve[i]) + U0) + se;
                let duf = ((-self.uf[i] + W_FE * ye[i]) - BETA * self.vf[i]) + U0;
                self.ue[i] += self.k1 * due;
                self.uf[i] += self.k1 * duf;
                self.ve[i] += self.k2 * (-self.ve[i] + ye[i]);
                self.vf[i] += self.k2 * (-self.vf[i] + yf[i]);
            }
            for i in 0..4 {
                out[i] = -self.ue[i] + self.uf[i];
            }
        }
    }

    impl Default for Quad4 {
        fn default() -> Self {
            Self::new()
        }
    }

    /// ring1000: 1,000 Matsuoka oscillators in a ring.
    pub struct Ring {
        ue: Vec<f64>,
        uf: Vec<f64>,
        ve: Vec<f64>,
        vf: Vec<f64>,
        ye: Vec<f64>,
        yf: Vec<f64>,
        k1: f64,
        k2: f64,
    }

    impl Ring {
        pub fn new(n: usize) -> Ring {
            Ring {
                ue: (0..n).map(ring_ue0).collect(),
                uf: vec![0.0; n],
                ve: vec![0.0; n],
                vf: vec![0.0; n],
                ye: vec![0.0; n],
                yf: vec![0.0; n],
                k1: DT / TAU,
                k2: DT / TAU_A,
            }
        }

        #[inline(never)]
        pub fn step(&mut self) -> f64 {
            let n = self.ue.len();
            for i in 0..n {
                self.ye[i] = math::max(0.0, self.ue[i]);
                self.yf[i] = math::max(0.0, self.uf[i]);
            }
            for i in 0..n {
                // Neighbours without integer division (what a careful hand-written loop does).
                let l = if i == 0 { n - 1 } else { i - 1 };
                let r = if i + 1 == n { 0 } else { i + 1 };
                let se = W_C * self.ye[l] + W_C * self.ye[r];
                let due = (((-self.ue[i] + W_FE * self.yf[i]) - BETA * self.ve[i]) + U0) + se;
                let duf = ((-self.uf[i] + W_FE * self.ye[i]) - BETA * self.vf[i]) + U0;
                self.ue[i] += self.k1 * due;
                self.uf[i] += self.k1 * duf;
                self.ve[i] += self.k2 * (-self.ve[i] + self.ye[i]);
                self.vf[i] += self.k2 * (-self.vf[i] + self.yf[i]);
            }
            -self.ue[0] + self.uf[0]
        }
    }

    /// so2: the discrete SO(2) map, with the same pinned `tanh`.
    pub struct So2 {
        o1: f64,
        o2: f64,
    }

    impl So2 {
        pub fn new() -> So2 {
            So2 { o1: 0.1, o2: 0.0 }
        }

        #[inline(never)]
        pub fn step(&mut self) -> f64 {
            let a = math::tanh(W11 * self.o1 + W12 * self.o2);
            let b = math::tanh(-W12 * self.o1 + W11 * self.o2);
            self.o1 = a;
            self.o2 = b;
            a
        }
    }

    impl Default for So2 {
        fn default() -> Self {
            Self::new()
        }
    }
}

/// Which hand-written baseline matches a circuit, by circuit name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Baseline {
    Quad4,
    /// The Matsuoka ring of `ring1000.circuit`, with this many oscillators (a copy of the file
    /// with another `N` keeps the circuit name and gets a baseline of its size).
    Ring(usize),
    So2,
    /// `quad4x16.circuit`: 16 copies of quad4 stepped together (the kernel of a batched sweep).
    Quad4Lanes,
}

/// Lanes of the batched quad4 benchmark (`circuits/bench/quad4x16.circuit`).
pub const QUAD4_LANES: usize = 16;

impl Baseline {
    /// The baseline of a benchmark circuit, by name; `n_states` sizes the ring (4 per
    /// oscillator).
    pub fn for_circuit(name: &str, n_states: usize) -> Option<Baseline> {
        match name {
            "Quad4" => Some(Baseline::Quad4),
            "Ring1000" if n_states >= 12 && n_states.is_multiple_of(4) => {
                Some(Baseline::Ring(n_states / 4))
            }
            "So2Bench" => Some(Baseline::So2),
            "Quad4x16" => Some(Baseline::Quad4Lanes),
            _ => None,
        }
    }

    /// Default number of steps per timed run (about 10–50 ms each).
    pub fn default_steps(self) -> u64 {
        match self {
            Baseline::Quad4 => 2_000_000,
            Baseline::Ring(n) => (20_000_000 / n as u64).clamp(1_000, 5_000_000),
            Baseline::So2 => 1_000_000,
            Baseline::Quad4Lanes => 200_000,
        }
    }

    /// Times `steps` steps; returns ns/step.
    pub fn time(self, steps: u64) -> f64 {
        let t = Instant::now();
        match self {
            Baseline::Quad4 => {
                let mut q = native::Quad4::new();
                let mut out = [0.0; 4];
                let step: fn(&mut native::Quad4, &mut [f64; 4]) = black_box(native::Quad4::step);
                for _ in 0..steps {
                    step(&mut q, &mut out);
                }
                black_box(out);
            }
            Baseline::Ring(n) => {
                let mut r = native::Ring::new(n);
                let step: fn(&mut native::Ring) -> f64 = black_box(native::Ring::step);
                let mut acc = 0.0;
                for _ in 0..steps {
                    acc += step(&mut r);
                }
                black_box(acc);
            }
            Baseline::So2 => {
                let mut s = native::So2::new();
                let step: fn(&mut native::So2) -> f64 = black_box(native::So2::step);
                let mut acc = 0.0;
                for _ in 0..steps {
                    acc += step(&mut s);
                }
                black_box(acc);
            }
            Baseline::Quad4Lanes => {
                // The portable way: one quad4 after the other.
                let mut qs: Vec<native::Quad4> =
                    (0..QUAD4_LANES).map(|_| native::Quad4::new()).collect();
                let mut out = [0.0; 4];
                let step: fn(&mut native::Quad4, &mut [f64; 4]) = black_box(native::Quad4::step);
                for _ in 0..steps {
                    for q in &mut qs {
                        step(q, &mut out);
                    }
                }
                black_box(out);
            }
        }
        t.elapsed().as_nanos() as f64 / steps as f64
    }
}

/// Times `steps` steps of `c`; returns ns/step.
pub fn time_circuit(c: &mut dyn Circuit, steps: u64) -> f64 {
    c.reset();
    let inputs: Vec<f64> = c.inputs().iter().map(|i| i.default).collect();
    let mut out = vec![0.0; c.outputs().len()];
    let t = Instant::now();
    for _ in 0..steps {
        c.step(black_box(&inputs), &mut out);
    }
    black_box(&out);
    t.elapsed().as_nanos() as f64 / steps as f64
}

/// Times `steps` in-place steps of a JIT instance (no buffer copies, no dynamic dispatch).
pub fn time_jit_in_place(c: &mut spinal_compiler::codegen::JitCircuit, steps: u64) -> f64 {
    c.reset();
    let t = Instant::now();
    for _ in 0..steps {
        black_box(&mut *c).step_in_place();
    }
    black_box(c.outputs_buf());
    t.elapsed().as_nanos() as f64 / steps as f64
}

/// Times `steps` steps of `c` through [`Circuit::run`], a block of up to 4,096 steps per call
/// into one reused trace buffer (every step's outputs recorded, every step checked).
pub fn time_run(c: &mut dyn Circuit, steps: u64) -> f64 {
    c.reset();
    let inputs: Vec<f64> = c.inputs().iter().map(|i| i.default).collect();
    let block = 4096usize;
    let mut trace = vec![0.0; block * c.outputs().len()];
    let t = Instant::now();
    let mut left = steps as usize;
    while left > 0 {
        let n = left.min(block);
        let r = c.run(spinal_runtime::Steps {
            steps: n,
            inputs: black_box(&inputs),
            in_stride: 0,
            trace: &mut trace,
        });
        if r.is_err() {
            // A circuit that stops is no benchmark: no figure rather than a flattering one.
            return f64::NAN;
        }
        left -= n;
    }
    black_box(&trace);
    t.elapsed().as_nanos() as f64 / steps as f64
}

/// The median (the mean of the middle two for an even count).
pub fn median_of(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}
