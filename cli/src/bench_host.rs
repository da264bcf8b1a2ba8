//! The benchmark baselines as a performance-minded Rust user writes them for this machine: the
//! rates folded into constants, the ring's wrap-around peeled so the interior loop has no
//! branch and vectorises, the state in disjoint slices, and compiled for the host CPU's AVX2 —
//! multiversioned, picked at run time when the CPU has it (the portable x86-64 build otherwise).
//! Same operations in the same order as [`crate::bench::native`], so the same results; printed
//! beside those generic baselines by `spinal bench`.

use std::hint::black_box;
use std::time::Instant;

use spinal_runtime::math;

use crate::bench::native::{BETA, DT, QUAD4_UE0, TAU, TAU_A, U0, W_C, W_FE, W11, W12, ring_ue0};
use crate::bench::{Baseline, QUAD4_LANES};

const K1: f64 = DT / TAU;
const K2: f64 = DT / TAU_A;

struct Quad4 {
    ue: [f64; 4],
    uf: [f64; 4],
    ve: [f64; 4],
    vf: [f64; 4],
}

fn quad4() -> Quad4 {
    Quad4 {
        ue: QUAD4_UE0,
        uf: [0.0; 4],
        ve: [0.0; 4],
        vf: [0.0; 4],
    }
}

#[inline(always)]
fn quad4_step(s: &mut Quad4, out: &mut [f64; 4]) {
    let ye = s.ue.map(|u| math::max(0.0, u));
    let yf = s.uf.map(|u| math::max(0.0, u));
    for i in 0..4 {
        let se = W_C * ye[(i + 3) & 3] + W_C * ye[(i + 1) & 3];
        let due = (((-s.ue[i] + W_FE * yf[i]) - BETA * s.ve[i]) + U0) + se;
        let duf = ((-s.uf[i] + W_FE * ye[i]) - BETA * s.vf[i]) + U0;
        s.ue[i] += K1 * due;
        s.uf[i] += K1 * duf;
        s.ve[i] += K2 * (-s.ve[i] + ye[i]);
        s.vf[i] += K2 * (-s.vf[i] + yf[i]);
        out[i] = -s.ue[i] + s.uf[i];
    }
}

/// quad4 in `QUAD4_LANES` lanes, structure of arrays: the loop over lanes vectorises.
struct Quad4Lanes {
    ue: [[f64; QUAD4_LANES]; 4],
    uf: [[f64; QUAD4_LANES]; 4],
    ve: [[f64; QUAD4_LANES]; 4],
    vf: [[f64; QUAD4_LANES]; 4],
}

fn quad4_lanes() -> Quad4Lanes {
    Quad4Lanes {
        ue: QUAD4_UE0.map(|u| [u; QUAD4_LANES]),
        uf: [[0.0; QUAD4_LANES]; 4],
        ve: [[0.0; QUAD4_LANES]; 4],
        vf: [[0.0; QUAD4_LANES]; 4],
    }
}

#[inline(always)]
#[allow(clippy::needless_range_loop)] // written as a Rust user would, one lane per index
fn quad4_lanes_step(s: &mut Quad4Lanes, out: &mut [f64; QUAD4_LANES]) {
    let mut ye = [[0.0; QUAD4_LANES]; 4];
    let mut yf = [[0.0; QUAD4_LANES]; 4];
    for i in 0..4 {
        for k in 0..QUAD4_LANES {
            ye[i][k] = math::max(0.0, s.ue[i][k]);
            yf[i][k] = math::max(0.0, s.uf[i][k]);
        }
    }
    for i in 0..4 {
        let (l, r) = ((i + 3) & 3, (i + 1) & 3);
        let (ue, uf, ve, vf) = (&mut s.ue[i], &mut s.uf[i], &mut s.ve[i], &mut s.vf[i]);
        for k in 0..QUAD4_LANES {
            let se = W_C * ye[l][k] + W_C * ye[r][k];
            let due = (((-ue[k] + W_FE * yf[i][k]) - BETA * ve[k]) + U0) + se;
            let duf = ((-uf[k] + W_FE * ye[i][k]) - BETA * vf[k]) + U0;
            ue[k] += K1 * due;
            uf[k] += K1 * duf;
            ve[k] += K2 * (-ve[k] + ye[i][k]);
            vf[k] += K2 * (-vf[k] + yf[i][k]);
        }
    }
    for k in 0..QUAD4_LANES {
        out[k] = -s.ue[0][k] + s.uf[0][k];
    }
}

struct Ring {
    ue: Vec<f64>,
    uf: Vec<f64>,
    ve: Vec<f64>,
    vf: Vec<f64>,
    ye: Vec<f64>,
    yf: Vec<f64>,
}

/// One oscillator of the ring, its neighbours' outputs already computed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn ring_cell(
    ue: &mut f64,
    uf: &mut f64,
    ve: &mut f64,
    vf: &mut f64,
    ye: f64,
    yf: f64,
    l: f64,
    r: f64,
) {
    let se = W_C * l + W_C * r;
    let due = (((-*ue + W_FE * yf) - BETA * *ve) + U0) + se;
    let duf = ((-*uf + W_FE * ye) - BETA * *vf) + U0;
    *ue += K1 * due;
    *uf += K1 * duf;
    *ve += K2 * (-*ve + ye);
    *vf += K2 * (-*vf + yf);
}

#[inline(always)]
fn ring_step(s: &mut Ring) -> f64 {
    let n = s.ue.len();
    let (ue, uf, ve, vf) = (&mut s.ue[..], &mut s.uf[..], &mut s.ve[..], &mut s.vf[..]);
    let (ye, yf) = (&mut s.ye[..], &mut s.yf[..]);
    for i in 0..n {
        ye[i] = math::max(0.0, ue[i]);
        yf[i] = math::max(0.0, uf[i]);
    }
    ring_cell(
        &mut ue[0],
        &mut uf[0],
        &mut ve[0],
        &mut vf[0],
        ye[0],
        yf[0],
        ye[n - 1],
        ye[1],
    );
    for i in 1..n - 1 {
        ring_cell(
            &mut ue[i],
            &mut uf[i],
            &mut ve[i],
            &mut vf[i],
            ye[i],
            yf[i],
            ye[i - 1],
            ye[i + 1],
        );
    }
    let k = n - 1;
    ring_cell(
        &mut ue[k],
        &mut uf[k],
        &mut ve[k],
        &mut vf[k],
        ye[k],
        yf[k],
        ye[k - 1],
        ye[0],
    );
    -ue[0] + uf[0]
}

struct So2 {
    o1: f64,
    o2: f64,
}

#[inline(always)]
fn so2_step(s: &mut So2) -> f64 {
    let a = math::tanh(W11 * s.o1 + W12 * s.o2);
    let b = math::tanh(-W12 * s.o1 + W11 * s.o2);
    s.o1 = a;
    s.o2 = b;
    a
}

/// The first output after `steps` steps (portable build), to check these baselines against the
/// generic ones.
pub fn final_output(b: Baseline, steps: u64) -> f64 {
    match b {
        Baseline::Quad4 => {
            let mut q = quad4();
            let mut out = [0.0; 4];
            (0..steps).for_each(|_| quad4_step(&mut q, &mut out));
            out[0]
        }
        Baseline::Ring(n) => {
            let mut r = ring(n);
            (0..steps).map(|_| ring_step(&mut r)).last().unwrap_or(0.0)
        }
        Baseline::So2 => {
            let mut s = So2 { o1: 0.1, o2: 0.0 };
            (0..steps).map(|_| so2_step(&mut s)).last().unwrap_or(0.0)
        }
        Baseline::Quad4Lanes => {
            let mut q = quad4_lanes();
            let mut out = [0.0; QUAD4_LANES];
            (0..steps).for_each(|_| quad4_lanes_step(&mut q, &mut out));
            out[QUAD4_LANES - 1]
        }
    }
}

fn ring(n: usize) -> Ring {
    Ring {
        ue: (0..n).map(ring_ue0).collect(),
        uf: vec![0.0; n],
        ve: vec![0.0; n],
        vf: vec![0.0; n],
        ye: vec![0.0; n],
        yf: vec![0.0; n],
    }
}

/// The timed loops, one set per instruction set: the step is a real call per tick, as in a
/// controller (state in memory between ticks, like the JIT's buffers), compiled with the
/// features of its entry point.
macro_rules! timing {
    ($name:ident, $quad4:ident, $ring:ident, $so2:ident, $lanes:ident $(, $feature:literal)?) => {
        $(#[target_feature(enable = $feature)])?
        #[inline(never)]
        fn $lanes(s: &mut Quad4Lanes, out: &mut [f64; QUAD4_LANES]) {
            quad4_lanes_step(s, out)
        }
        $(#[target_feature(enable = $feature)])?
        #[inline(never)]
        fn $quad4(s: &mut Quad4, out: &mut [f64; 4]) {
            quad4_step(s, out)
        }
        $(#[target_feature(enable = $feature)])?
        #[inline(never)]
        fn $ring(s: &mut Ring) -> f64 {
            ring_step(s)
        }
        $(#[target_feature(enable = $feature)])?
        #[inline(never)]
        fn $so2(s: &mut So2) -> f64 {
            so2_step(s)
        }
        $(#[target_feature(enable = $feature)])?
        fn $name(b: Baseline, steps: u64) -> f64 {
            let t = Instant::now();
            match b {
                Baseline::Quad4 => {
                    let mut q = quad4();
                    let mut out = [0.0; 4];
                    for _ in 0..steps {
                        $quad4(black_box(&mut q), &mut out);
                    }
                    black_box(out);
                }
                Baseline::Ring(n) => {
                    let mut r = ring(n);
                    let mut acc = 0.0;
                    for _ in 0..steps {
                        acc += $ring(black_box(&mut r));
                    }
                    black_box(acc);
                }
                Baseline::So2 => {
                    let mut s = So2 { o1: 0.1, o2: 0.0 };
                    let mut acc = 0.0;
                    for _ in 0..steps {
                        acc += $so2(black_box(&mut s));
                    }
                    black_box(acc);
                }
                Baseline::Quad4Lanes => {
                    let mut q = quad4_lanes();
                    let mut out = [0.0; QUAD4_LANES];
                    for _ in 0..steps {
                        $lanes(black_box(&mut q), &mut out);
                    }
                    black_box(out);
                }
            }
            t.elapsed().as_nanos() as f64 / steps as f64
        }
    };
}

timing!(
    timed,
    quad4_portable,
    ring_portable,
    so2_portable,
    lanes_portable
);
#[cfg(target_arch = "x86_64")]
timing!(
    timed_avx2, quad4_avx2, ring_avx2, so2_avx2, lanes_avx2, "avx2"
);

/// Times the same baseline compiled for the portable x86-64 instruction set (SSE2: 128-bit
/// vectors, the width Cranelift emits).
pub fn time_sse2(b: Baseline, steps: u64) -> f64 {
    timed(b, steps)
}

/// Times the host-CPU baseline: ns/step and the instruction set it ran with.
pub fn time(b: Baseline, steps: u64) -> (f64, &'static str) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: `timed_avx2` and the steps it calls only need AVX2, which the CPU was just
        // found to support.
        return (unsafe { timed_avx2(b, steps) }, "avx2");
    }
    (timed(b, steps), "x86-64 baseline")
}
