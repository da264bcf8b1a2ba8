//! The papers' claims and the exact properties of `docs/models.md`, measured on the
//! library circuits (JIT backend, except where a test says it compares interpreter runs). Each
//! test names the section it checks; every expected number cites where it comes from there.

use spinal_compiler::codegen::JitOptions;
use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::measure;

use crate::support::compile;

/// A run of a library circuit: columns by output name.
struct Run {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Run {
    fn col(&self, name: &str) -> Vec<f64> {
        let k = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no output {name}"));
        self.rows.iter().map(|r| r[k]).collect()
    }
    fn tail(&self, name: &str, n: usize) -> Vec<f64> {
        let c = self.col(name);
        c[c.len().saturating_sub(n)..].to_vec()
    }
}

/// Runs `file` with parameter overrides for `steps` steps; `inputs(step, buf)` sets inputs
/// (buffers start at the defaults; `step` counts from 1).
fn run(
    file: &str,
    sets: &[(&str, f64)],
    steps: usize,
    mut inputs: impl FnMut(usize, &mut [f64]),
) -> Run {
    let c = compile(file);
    let mut circ = instantiate(
        &c.sources,
        &c.checked,
        &[],
        Backend::Jit(JitOptions::default()),
    )
    .expect("jit");
    for (name, v) in sets {
        let i = circ
            .params()
            .iter()
            .position(|p| p.name == *name)
            .unwrap_or_else(|| panic!("no param {name}"));
        circ.set_param(i, *v);
    }
    circ.reset();
    let names: Vec<String> = circ.outputs().iter().map(|o| o.name.clone()).collect();
    let mut inp: Vec<f64> = circ.inputs().iter().map(|i| i.default).collect();
    let defaults = inp.clone();
    let mut out = vec![0.0; names.len()];
    let mut rows = Vec::with_capacity(steps);
    for step in 1..=steps {
        inp.copy_from_slice(&defaults);
        inputs(step, &mut inp);
        circ.step(&inp, &mut out);
        rows.push(out.clone());
    }
    Run { names, rows }
}

fn no_inputs(_: usize, _: &mut [f64]) {}

// ------------------------------------------------------------------ Matsuoka (§1.6, §1.7)

const MATSUOKA: &str = "circuits/neurons/matsuoka.circuit";

fn matsuoka_diff(sets: &[(&str, f64)], seconds: f64) -> Vec<f64> {
    let steps = (seconds / 0.0005) as usize;
    let r = run(MATSUOKA, sets, steps, no_inputs);
    let (ye, yf) = (r.col("y_e"), r.col("y_f"));
    ye.iter().zip(&yf).map(|(a, b)| a - b).collect()
}

#[test]
fn matsuoka_reference_period_and_peak() {
    // §1.6 table, row 1: tau 0.04, tau' 0.6, beta 3, a 2 -> 0.914 s, peak of y_e - y_f 0.516.
    let d = matsuoka_diff(&[], 30.0);
    let tail = &d[d.len() / 2..];
    let period = measure::period(tail).unwrap() * 0.0005;
    let peak = tail.iter().copied().fold(f64::MIN, f64::max);
    assert!((period - 0.914).abs() < 0.005, "period {period}");
    assert!((peak - 0.516).abs() < 0.005, "peak {peak}");
}

#[test]
fn matsuoka_oscillation_window() {
    // §1.7: sustained oscillation iff 1 + tau/tau' < |w_fe| < 1 + beta (here 1.067 < a < 4).
    let osc = |a: f64, tau_a: f64| {
        let d = matsuoka_diff(&[("w_fe", -a), ("tau_a", tau_a)], 40.0);
        measure::amplitude(&d[d.len() * 3 / 4..])
    };
    for a in [1.1, 2.1, 3.9] {
        assert!(osc(a, 0.6) > 0.05, "a = {a} should oscillate");
    }
    // Below the lower bound (1 + 0.04/0.6 = 1.067; with tau' = 0.3, 1.133) the oscillation decays.
    assert!(osc(1.05, 0.6) < 1e-3, "a = 1.05 should decay");
    assert!(osc(1.1, 0.3) < 1e-3, "a = 1.1 with tau' = 0.3 should decay");
    // Above 1 + beta = 4 one neuron wins and stays.
    assert!(osc(4.5, 0.6) < 1e-3, "a = 4.5 should lock");
}

#[test]
fn matsuoka_time_scaling_is_exact() {
    // §1.7: multiplying tau and tau' by s multiplies the period by s (SIM 0.9136 -> 1.8269).
    let p1 = measure::period(&matsuoka_diff(&[], 30.0)[30_000..]).unwrap();
    let p2 =
        measure::period(&matsuoka_diff(&[("tau", 0.08), ("tau_a", 1.2)], 60.0)[60_000..]).unwrap();
    let ratio = p2 / p1;
    assert!((ratio - 2.0).abs() < 2e-3, "period ratio {ratio}");
    // With dt scaled too, the discrete map is the same: the trace is identical step for step
    // (checked on the interpreter, the reference semantics; the JIT matches it bit for bit).
    let c = compile(MATSUOKA);
    let mut a = instantiate(&c.sources, &c.checked, &[], Backend::Interp).unwrap();
    let mut b = instantiate(&c.sources, &c.checked, &[], Backend::Interp).unwrap();
    for (name, v) in [("tau", 0.08), ("tau_a", 1.2), ("dt", 0.001)] {
        let i = b.params().iter().position(|p| p.name == name).unwrap();
        b.set_param(i, v);
    }
    b.reset();
    let (mut oa, mut ob) = (vec![0.0; 3], vec![0.0; 3]);
    for _ in 0..5000 {
        a.step(&[0.0, 0.0], &mut oa);
        b.step(&[0.0, 0.0], &mut ob);
        assert_eq!(oa, ob);
    }
}

#[test]
fn matsuoka_amplitude_scaling_is_exact() {
    // §1.7: with zero feedback u, v, y scale linearly with u0. Doubling is exact in IEEE
    // arithmetic, so the doubled run is bit-for-bit twice the original.
    let base = run(MATSUOKA, &[], 20_000, no_inputs);
    let twice = run(MATSUOKA, &[("u0", 2.0), ("u_e0", 0.2)], 20_000, no_inputs);
    for (a, b) in base.rows.iter().zip(&twice.rows) {
        for (x, y) in a.iter().zip(b) {
            assert_eq!((2.0 * x).to_bits(), y.to_bits());
        }
    }
}

// ------------------------------------------------------------------ Hopf (§2.1, §2.6)

#[test]
fn hopf_period_and_duty_factor() {
    // T = T_sw / (1 - beta) with T_sw = pi / omega_sw = 0.5 s; duty factor (stance, y > 0) = beta.
    for (beta, want) in [(0.5, 1.0), (2.0 / 3.0, 1.5), (0.75, 2.0)] {
        let r = run(
            "circuits/neurons/hopf.circuit",
            &[("beta", beta)],
            12_000,
            no_inputs,
        );
        let y = r.tail("y", 8_000);
        let period = measure::period(&y).unwrap() * 0.001;
        let duty = measure::fraction_above(&y[..(want * 4000.0) as usize], 0.0);
        assert!(
            (period - want).abs() / want < 0.01,
            "beta {beta}: period {period}, want {want}"
        );
        assert!((duty - beta).abs() < 0.02, "beta {beta}: duty {duty}");
        // The swing half-cycle stays T_sw whatever beta is.
        let swing = (1.0 - duty) * period;
        assert!((swing - 0.5).abs() < 0.02, "beta {beta}: swing {swing}");
    }
}

// ------------------------------------------------------------------ crab hexapod CPG (§2.2, §2.6)

const CRAB: &str = "circuits/robots/crab_hexapod.circuit";

/// §2.2: phi(leg) = (3 - segment) (1 - beta) + 1/2 (left legs), mod 1; legs 1..6.
fn crab_phase_table(beta: f64) -> [f64; 6] {
    std::array::from_fn(|i| {
        let (segment, left) = ((i / 2 + 1) as f64, if i % 2 == 0 { 0.5 } else { 0.0 });
        ((3.0 - segment) * (1.0 - beta) + left).rem_euclid(1.0)
    })
}

/// Swing onsets (downward zero crossings of `osc_y[leg]`), in steps.
fn crab_swing_onsets(r: &Run) -> Vec<Vec<usize>> {
    (0..6)
        .map(|i| {
            let y = r.col(&format!("osc_y[{i}]"));
            (1..y.len())
                .filter(|&k| y[k - 1] >= 0.0 && y[k] < 0.0)
                .collect()
        })
        .collect()
}

/// Per cycle of leg 6 starting at or after `from`: (onset, period, the largest phase error of
/// any leg against the table, in cycles).
fn crab_phase_errors(r: &Run, beta: f64, from: usize) -> Vec<(usize, usize, f64)> {
    let on = crab_swing_onsets(r);
    let phi = crab_phase_table(beta);
    let six: Vec<usize> = on[5].iter().copied().filter(|&k| k >= from).collect();
    six.windows(2)
        .map(|w| {
            let (a, period) = (w[0], w[1] - w[0]);
            let err = (0..5)
                .map(|i| {
                    let k = on[i]
                        .iter()
                        .find(|&&k| 2 * k + period >= 2 * a)
                        .expect("onset");
                    let lag = (*k as f64 - a as f64) / period as f64;
                    ((lag - phi[i] + 0.5).rem_euclid(1.0) - 0.5).abs()
                })
                .fold(0.0, f64::max);
            (a, period, err)
        })
        .collect()
}

#[test]
fn crab_swing_time_is_fixed_and_stance_grows_with_beta() {
    // §2.6 claim 2 (§2.1: T_sw = pi / omega_sw = 0.5 s, T_st = T_sw beta / (1 - beta)); beta = 1/2
    // gives equal swing and stance. Measured per leg over the last four cycles of a locked run,
    // within 3 % (the switch's finite steepness and the coupling shift the SIM periods of §2.3 by
    // up to 1.6 %).
    let mut last_stance = 0.0;
    for beta in [0.5, 2.0 / 3.0, 0.75, 5.0 / 6.0] {
        let t_sw = 0.5;
        let t_st = t_sw * beta / (1.0 - beta);
        let steps = ((t_sw + t_st) * 1000.0 * 6.0) as usize;
        let r = run(CRAB, &[("beta", beta), ("reflexes", 0.0)], steps, no_inputs);
        for leg in 0..6 {
            // Complete swing and stance intervals of the last four cycles, from the edges of
            // swing_cmd (1 while y < 0).
            let s = r.tail(&format!("swing_cmd[{leg}]"), steps * 2 / 3);
            let edges: Vec<(usize, bool)> = (1..s.len())
                .filter(|&k| s[k] != s[k - 1])
                .map(|k| (k, s[k] > 0.5))
                .collect();
            let (mut swings, mut stances) = (Vec::new(), Vec::new());
            for w in edges.windows(2) {
                let d = (w[1].0 - w[0].0) as f64 * 0.001;
                if w[0].1 {
                    swings.push(d)
                } else {
                    stances.push(d)
                }
            }
            assert!(
                swings.len() >= 3 && stances.len() >= 3,
                "beta {beta}: {edges:?}"
            );
            let swing = measure::mean(&swings);
            let stance = measure::mean(&stances);
            assert!(
                (swing - t_sw).abs() / t_sw < 0.03,
                "beta {beta} leg {}: swing {swing} s",
                leg + 1
            );
            assert!(
                (stance - t_st).abs() / t_st < 0.03,
                "beta {beta} leg {}: stance {stance} s",
                leg + 1
            );
            assert!(
                stance > last_stance,
                "beta {beta}: stance {stance} s does not grow"
            );
        }
        last_stance = t_st * 0.97;
    }
}

#[test]
fn crab_beta_switch_converges_within_cycles() {
    // §2.6 claim 3 [SIM]: from the random start at beta = 1/2, beta -> 2/3 at t = 20 s (the
    // circuit's `beta_next` and `switch_at`); the
    // largest leg-phase error against the 2/3 table is 0.15 / 0.06 / 0.03 / 0.01 cycles in the
    // 2nd / 3rd / 4th / 5th cycle after the switch and < 0.002 from the 7th; the period goes
    // 1.62 -> 1.58 -> 1.53 -> 1.51 -> 1.50 s. Bounds: those errors with a third of headroom,
    // and the period falling monotonically to 1.496 s (the locked 2/3 period of §2.3).
    let switch = [
        ("locked_start", 0.0),
        ("reflexes", 0.0),
        ("beta", 0.5),
        ("beta_next", 2.0 / 3.0),
        ("switch_at", 20.0),
    ];
    let r = run(CRAB, &switch, 40_000, no_inputs);
    let after = crab_phase_errors(&r, 2.0 / 3.0, 20_001);
    let bounds = [(2, 0.20), (3, 0.09), (4, 0.045), (5, 0.02)];
    for (cycle, bound) in bounds {
        let (_, _, err) = after[cycle - 1];
        assert!(
            err < bound,
            "cycle {cycle} after the switch: phase error {err}"
        );
    }
    for (cycle, &(_, period, err)) in after.iter().enumerate().skip(6) {
        assert!(err < 0.003, "cycle {}: phase error {err}", cycle + 1);
        assert!(
            (period as f64 - 1496.0).abs() <= 2.0,
            "cycle {}: period {period}",
            cycle + 1
        );
    }
    for w in after[..5].windows(2) {
        assert!(
            w[1].1 <= w[0].1,
            "the period should fall after the switch: {after:?}"
        );
    }
    // Before the switch the tripod had locked (§2.2 row 1).
    let before = crab_phase_errors(&r, 0.5, 16_000);
    assert!(
        before.iter().take(3).all(|&(_, _, e)| e < 0.003),
        "{before:?}"
    );
}

// ------------------------------------------------------------------ AMOS gaits (§4.6, §4.10)

#[test]
fn amos_gaits_follow_from_p_through_the_delay_lines() {
    // §4.10 claims 3 and 4, across all 18 motor signals (FTi released with fti_walk = 1 so that
    // it oscillates too): for p = 4, 5, 6, 8, 9 every signal has the period p(2p + 1) of the
    // post-processed CPG, and leg i lags R2 by its delay over the period (§4.6: R1 tau, R0 2 tau,
    // L2 tau_l, L1 tau + tau_l, L0 2 tau + tau_l; tau = 18, tau_l = 54), to 0.02 of a cycle:
    // p = 4 the tripod {R0, R2, L1} / {R1, L0, L2}; p = 5 three pairs (tetrapod-like);
    // p = 6 the mixed (transition) gait, ipsilateral lag 18/78; p = 8 and 9 six distinct
    // phases, hind to front on each side (wave). For p = 6 amos.circuit restarts the CPG from
    // (0, 0): from the reference code's (1, 1) the scheme stabilises the period-2 divisor orbit
    // (§4.2) and the motor signals stand still.
    let (tau, tau_l) = (18.0, 54.0);
    let delay = [2.0 * tau, tau, 0.0, 2.0 * tau + tau_l, tau + tau_l, tau_l];
    for p in [4.0, 5.0, 6.0, 8.0, 9.0] {
        let period = p * (2.0 * p + 1.0);
        let sets = [("force_p", p), ("chaos_search", 0.0), ("fti_walk", 1.0)];
        let r = run("circuits/robots/amos.circuit", &sets, 4000, no_inputs);
        for joint in ["tc", "ctr", "fti"] {
            let sig: Vec<Vec<f64>> = (0..6)
                .map(|i| r.tail(&format!("{joint}[{i}]"), 2500))
                .collect();
            for (i, x) in sig.iter().enumerate() {
                let t = measure::period(x).unwrap_or_else(|e| panic!("p {p} {joint}[{i}]: {e:?}"));
                assert!(
                    (t - period).abs() < 0.1,
                    "p {p} {joint}[{i}]: period {t}, want {period}"
                );
                let lag = measure::phase_lag(&sig[2], x).unwrap();
                let want = (delay[i] / period).rem_euclid(1.0);
                let gap = (lag - want)
                    .rem_euclid(1.0)
                    .min((want - lag).rem_euclid(1.0));
                assert!(
                    gap < 0.02,
                    "p {p} {joint}[{i}]: lags R2 by {lag}, the delays say {want}"
                );
            }
        }
    }
}

// ------------------------------------------------------------------ SO(2) (§3.1)

#[test]
fn so2_frequency_is_phi_over_two_pi() {
    // alpha = 1.01: phi = 0.2513 -> 0.0400 cycles/step; phi = 0.3 -> 0.04774 (phi/2pi 0.04775).
    for phi in [0.2513, 0.3, 0.1 * std::f64::consts::PI] {
        let r = run(
            "circuits/neurons/so2.circuit",
            &[("phi", phi)],
            20_000,
            no_inputs,
        );
        let f = measure::frequency(&r.tail("o1", 10_000)).unwrap();
        let want = phi / std::f64::consts::TAU;
        assert!(
            (f - want).abs() / want < 0.005,
            "phi {phi}: f {f}, want {want}"
        );
    }
    // alpha = 1.5, phi = 0.25: the linear approximation no longer holds (SIM f = 0.0309).
    let r = run(
        "circuits/neurons/so2.circuit",
        &[("alpha", 1.5), ("phi", 0.25)],
        20_000,
        no_inputs,
    );
    let f = measure::frequency(&r.tail("o1", 10_000)).unwrap();
    assert!((f - 0.0309).abs() < 0.0005, "f {f}");
}

// ------------------------------------------------------------------ adaptive SO(2) (§3.2, §3.7)

#[test]
fn adaptive_so2_locks_to_the_input_and_keeps_it() {
    // DACBOT set: F = 0.2 sin(2 pi f t), removed at step 20000; frequency error < 3 % before
    // and after removal, across 0.01..0.08 cycles/step.
    for f in [0.01, 0.02, 0.03, 0.05, 0.08] {
        let r = run(
            "circuits/neurons/adaptive_so2.circuit",
            &[],
            30_000,
            |step, inp| {
                if step <= 20_000 {
                    inp[0] = 0.2 * (std::f64::consts::TAU * f * step as f64).sin();
                }
            },
        );
        let freq = r.col("freq");
        let adapted = freq[19_999];
        let kept = freq[29_999];
        assert!(
            (adapted - f).abs() / f < 0.03,
            "target {f}: adapted {adapted}"
        );
        assert!(
            (kept - f).abs() / f < 0.03,
            "target {f}: after removal {kept}"
        );
        // The oscillation itself runs at the read-out frequency after the input is gone.
        let measured = measure::frequency(&r.tail("o1", 5_000)).unwrap();
        assert!(
            (measured - f).abs() / f < 0.03,
            "target {f}: o1 oscillates at {measured}"
        );
    }
}

// ------------------------------------------------------------------ chaos control (§4.1–4.3, §4.10)

const CHAOS: &str = "circuits/neurons/chaos.circuit";

#[test]
fn uncontrolled_module_is_chaotic() {
    // §4.10 claim 1: positive largest Lyapunov exponent (SIM ~ +0.30 per step), measured from
    // the trace: the tangent map J = diag(x'(1 - x')) W applied along the orbit.
    let r = run(CHAOS, &[("lambda", 0.0)], 20_000, no_inputs);
    let (x1, x2) = (r.col("x1"), r.col("x2"));
    let (w11, w12, w21) = (-22.0, 5.9, -6.6);
    let (mut v1, mut v2, mut sum) = (1.0f64, 0.0f64, 0.0);
    for t in 1000..x1.len() {
        let (d1, d2) = (x1[t] * (1.0 - x1[t]), x2[t] * (1.0 - x2[t]));
        let n1 = d1 * (w11 * v1 + w12 * v2);
        let n2 = d2 * (w21 * v1);
        let norm = (n1 * n1 + n2 * n2).sqrt();
        sum += norm.ln();
        v1 = n1 / norm;
        v2 = n2 / norm;
    }
    let lyap = sum / (x1.len() - 1000) as f64;
    assert!((0.2..0.4).contains(&lyap), "Lyapunov exponent {lyap}");
    assert!(
        measure::exact_period(&x1, 40, 500, 1e-6).is_none(),
        "uncontrolled orbit is periodic"
    );
}

#[test]
fn chaos_control_stabilises_period_p() {
    // §4.2: from the code's start (1, 1), p = 1, 2, 4, 5, 9 reach period-p orbits.
    for p in [1usize, 2, 4, 5, 9] {
        let r = run(CHAOS, &[("p", p as f64)], 20_000, no_inputs);
        let x1 = r.col("x1");
        assert_eq!(
            measure::exact_period(&x1, 40, 500, 1e-9),
            Some(p),
            "p = {p}"
        );
    }
    // §4.2: the p = 4 orbit of x1 is (0.000, 0.233, 0.059, 0.653) up to a cyclic shift.
    let r = run(CHAOS, &[("p", 4.0)], 20_000, no_inputs);
    let mut orbit: Vec<f64> = r
        .tail("x1", 4)
        .iter()
        .map(|v| (v * 1000.0).round() / 1000.0)
        .collect();
    orbit.sort_by(f64::total_cmp);
    assert_eq!(orbit, vec![0.0, 0.059, 0.233, 0.653]);
}

#[test]
fn post_processed_outputs_have_period_p_times_2p_plus_1() {
    // §4.3 / §4.10 claim 4: periods 36, 55, 171 for p = 4, 5, 9; the rise lasts one window
    // (2p+1 steps, 1/p of the cycle).
    for p in [4usize, 5, 9] {
        let r = run(CHAOS, &[("p", p as f64)], 30_000, no_inputs);
        let m1 = r.col("m1");
        let want = p * (2 * p + 1);
        assert_eq!(
            measure::exact_period(&m1, 200, 2 * want, 1e-9),
            Some(want),
            "p = {p}"
        );
        // One full period of transitions.
        let tail = &m1[m1.len() - want - 1..];
        let rising = tail.windows(2).filter(|w| w[1] > w[0]).count();
        assert_eq!(rising, 2 * p + 1, "p = {p}: rising steps per cycle");
    }
    // p = 1 is resting: constant outputs.
    let r = run(CHAOS, &[("p", 1.0)], 5_000, no_inputs);
    let m1 = r.tail("m1", 1000);
    assert!(m1.iter().all(|v| *v == m1[0]), "p = 1 should rest");
}

// ------------------------------------------------------------------ VRN (§4.5)

fn vrn(x: f64, y: f64) -> f64 {
    run("circuits/modules/vrn.circuit", &[], 1, |_, inp| {
        inp[0] = x;
        inp[1] = y;
    })
    .col("out")[0]
}

#[test]
fn vrn_approximates_the_product_and_is_odd_in_y() {
    // SIM: out(1,1) = 0.696, out(0.5,1) = 0.472, out(0.5,0.5) = 0.165, out(x,0) = 0.
    assert!((vrn(1.0, 1.0) - 0.696).abs() < 5e-4);
    assert!((vrn(0.5, 1.0) - 0.472).abs() < 5e-4);
    assert!((vrn(0.5, 0.5) - 0.165).abs() < 5e-4);
    for x in [-1.0, -0.3, 0.0, 0.6, 1.0] {
        assert!(vrn(x, 0.0).abs() < 1e-12, "out({x}, 0)");
        for y in [0.2, 0.7, 1.0] {
            assert!(
                (vrn(x, -y) + vrn(x, y)).abs() < 1e-12,
                "odd in y at ({x}, {y})"
            );
            assert!(
                (vrn(-x, -y) - vrn(x, y)).abs() < 1e-12,
                "even under (x, y) -> (-x, -y)"
            );
        }
    }
    // Least-squares fit out ~ c * x * y on [-1, 1]^2: c ~ 0.827, max error ~ 0.13
    // (docs/models.md §4.5, [simulated] from S3 Fig. 2's constants).
    let grid: Vec<f64> = (0..=20).map(|i| -1.0 + 0.1 * i as f64).collect();
    let (mut sxy, mut sxx) = (0.0, 0.0);
    let mut samples = Vec::new();
    for &x in &grid {
        for &y in &grid {
            let o = vrn(x, y);
            sxy += o * x * y;
            sxx += (x * y) * (x * y);
            samples.push((x * y, o));
        }
    }
    let c = sxy / sxx;
    let max_err = samples
        .iter()
        .map(|(p, o)| (o - c * p).abs())
        .fold(0.0, f64::max);
    assert!((c - 0.827).abs() < 0.01, "fit {c}");
    assert!((max_err - 0.13).abs() < 0.02, "max error {max_err}");
}

// ------------------------------------------------------------------ PSN (§4.4)

#[test]
fn psn_swaps_its_outputs_when_i3_switches() {
    // P0 = sin, P1 = cos (period 50): I3 = 0 -> n10 follows P1 and n11 follows P0 (three-step
    // lag); I3 = 1 -> swapped. Output range about [-0.51, 0.48] (docs/models.md §4.4,
    // [simulated]).
    let w = std::f64::consts::TAU / 50.0;
    let follow = |i3: f64| {
        let r = run("circuits/modules/psn.circuit", &[], 600, |step, inp| {
            inp[0] = i3;
            inp[1] = (w * step as f64).sin();
            inp[2] = (w * step as f64).cos();
        });
        let (fti, ctr) = (r.col("fti"), r.col("ctr"));
        let p0: Vec<f64> = (1..=600).map(|s| (w * s as f64).sin()).collect();
        let p1: Vec<f64> = (1..=600).map(|s| (w * s as f64).cos()).collect();
        // Compare the outputs with the inputs three steps earlier.
        let lagged =
            |sig: &[f64], src: &[f64]| measure::correlation(&sig[103..], &src[100..597]).unwrap();
        (
            lagged(&fti, &p1),
            lagged(&ctr, &p0),
            lagged(&fti, &p0),
            lagged(&ctr, &p1),
            fti,
            ctr,
        )
    };
    let (f1, c0, _, _, fti, ctr) = follow(0.0);
    // docs/models.md §4.4: "corr 0.99 after 3-step lag" (measured here: 0.990 and 0.990).
    assert!(f1 > 0.985 && c0 > 0.985, "i3 = 0: fti~p1 {f1}, ctr~p0 {c0}");
    let settled = || fti[100..].iter().chain(&ctr[100..]).copied();
    let lo = settled().fold(f64::MAX, f64::min);
    let hi = settled().fold(f64::MIN, f64::max);
    assert!(
        (lo + 0.51).abs() < 0.02 && (hi - 0.48).abs() < 0.02,
        "range {lo}..{hi}"
    );
    let (_, _, f0, c1, _, _) = follow(1.0);
    assert!(f0 > 0.985 && c1 > 0.985, "i3 = 1: fti~p0 {f0}, ctr~p1 {c1}");
}

// ------------------------------------------------------------------ hysteresis (§4.8)

#[test]
fn hysteresis_is_bistable_with_the_predicted_thresholds() {
    // w_s = 2: bistable for |w_in s + theta| < I* = w_s sqrt(1 - 1/w_s) - artanh(sqrt(1 - 1/w_s))
    // = 0.533 (docs/models.md §4.8, [derived]), so with w_in = 5 the switching points are
    // s = +-0.1066. The thresholds measured below are compared with this formula.
    let w_s: f64 = 2.0;
    let q = (1.0 - 1.0 / w_s).sqrt();
    let i_star = w_s * q - q.atanh();
    // Bistable: s = 0 keeps either sign.
    for start in [-1.0, 1.0] {
        let r = run(
            "circuits/neurons/hysteresis.circuit",
            &[("o_init", start)],
            200,
            no_inputs,
        );
        assert_eq!(r.col("o")[199].signum(), start, "start {start}");
    }
    // A slow ramp up and down: switching points at +-I*/w_in.
    let n = 40_000;
    let ramp = |step: usize| {
        let u = step as f64 / n as f64; // 0..1 up, 1..2 down
        if u <= 1.0 { -0.5 + u } else { 0.5 - (u - 1.0) }
    };
    let r = run(
        "circuits/neurons/hysteresis.circuit",
        &[],
        2 * n,
        |step, inp| inp[0] = ramp(step),
    );
    let o = r.col("o");
    let up = (1..n)
        .find(|&i| o[i - 1] < 0.0 && o[i] >= 0.0)
        .map(ramp)
        .unwrap();
    let down = (n..2 * n)
        .find(|&i| o[i - 1] > 0.0 && o[i] <= 0.0)
        .map(ramp)
        .unwrap();
    let want = i_star / 5.0;
    assert!((up - want).abs() < 2e-3, "up threshold {up}, want {want}");
    assert!(
        (down + want).abs() < 2e-3,
        "down threshold {down}, want {}",
        -want
    );
}

// ------------------------------------------------------------------ MRC (§4.8)

#[test]
fn mrc_responds_to_the_side_of_the_obstacle() {
    // o1 follows the right sensor and o2 the left, each inhibiting the other; with nothing near
    // (IR = -1) both settle low.
    let side = |ir_l: f64, ir_r: f64| {
        let r = run("circuits/modules/mrc.circuit", &[], 50, |_, inp| {
            inp[0] = ir_l;
            inp[1] = ir_r;
        });
        (r.col("o1")[49], r.col("o2")[49])
    };
    let (o1, o2) = side(-1.0, 1.0);
    assert!(o1 > 0.9 && o2 < -0.9, "obstacle right: o1 {o1}, o2 {o2}");
    let (o1, o2) = side(1.0, -1.0);
    assert!(o2 > 0.9 && o1 < -0.9, "obstacle left: o1 {o1}, o2 {o2}");
    let (o1, o2) = side(-1.0, -1.0);
    assert!(o1 < -0.9 && o2 < -0.9, "nothing near: o1 {o1}, o2 {o2}");
}

/// The RunBot reflex network (docs/models.md §3.6) written wire by wire, one equation per
/// neuron: what `circuits/modules/runbot_reflex.circuit` said before its weight tables. Both
/// forms give the same voltages, bit for bit, in a run that switches the ground contact.
const RUNBOT_WIRED: &str = "
    state ei_hl = 0  state fi_hl = 0  state ei_kl = 0  state fi_kl = 0
    state ei_hr = 0  state fi_hr = 0  state ei_kr = 0  state fi_kr = 0
    state em_hl = 0  state fm_hl = 0  state em_kl = 0  state fm_kl = 0
    state em_hr = 0  state fm_hr = 0  state em_kr = 0  state fm_kr = 0
    let s = 1 - decay
    let u_ei_hl = 1 / (1 + exp(5 - ei_hl))  let u_fi_hl = 1 / (1 + exp(5 - fi_hl))
    let u_ei_kl = 1 / (1 + exp(5 - ei_kl))  let u_fi_kl = 1 / (1 + exp(5 - fi_kl))
    let u_ei_hr = 1 / (1 + exp(5 - ei_hr))  let u_fi_hr = 1 / (1 + exp(5 - fi_hr))
    let u_ei_kr = 1 / (1 + exp(5 - ei_kr))  let u_fi_kr = 1 / (1 + exp(5 - fi_kr))
    ei_hl(t+1) = decay * ei_hl + s * (10 * g_r)
    fi_hl(t+1) = decay * fi_hl + s * (10 * g_l)
    ei_kl(t+1) = decay * ei_kl + s * (10 * g_l + 10 * al)
    fi_kl(t+1) = decay * fi_kl + s * (10 * g_r + -20 * al)
    ei_hr(t+1) = decay * ei_hr + s * (10 * g_l)
    fi_hr(t+1) = decay * fi_hr + s * (10 * g_r)
    ei_kr(t+1) = decay * ei_kr + s * (10 * g_r + 10 * ar)
    fi_kr(t+1) = decay * fi_kr + s * (10 * g_l + -20 * ar)
    then {
        em_hl(t+1) = decay * em_hl + s * (10 * es[0] + 0.1 * u_ei_hl + -10 * u_fi_hl)
        fm_hl(t+1) = decay * fm_hl + s * (10 * fs[0] + -10 * u_ei_hl + 0.1 * u_fi_hl)
        em_kl(t+1) = decay * em_kl + s * (10 * es[1] + 0.1 * u_ei_kl + -10 * u_fi_kl)
        fm_kl(t+1) = decay * fm_kl + s * (10 * fs[1] + -10 * u_ei_kl + 0.1 * u_fi_kl)
        em_hr(t+1) = decay * em_hr + s * (10 * es[2] + 0.1 * u_ei_hr + -10 * u_fi_hr)
        fm_hr(t+1) = decay * fm_hr + s * (10 * fs[2] + -10 * u_ei_hr + 0.1 * u_fi_hr)
        em_kr(t+1) = decay * em_kr + s * (10 * es[3] + 0.1 * u_ei_kr + -10 * u_fi_kr)
        fm_kr(t+1) = decay * fm_kr + s * (10 * fs[3] + -10 * u_ei_kr + 0.1 * u_fi_kr)
    }
";

#[test]
fn runbot_reflex_tables_equal_the_network_written_wire_by_wire() {
    let path = crate::support::root().join("circuits/modules/runbot_reflex.circuit");
    let src = std::fs::read_to_string(path).unwrap();
    let (a, b) = (
        src.find("    /// the two layers").unwrap(),
        src.find("    then {\n        // ground contact").unwrap(),
    );
    let outputs = "
    output v_hl = g_hip * (1 / (1 + exp(5 - em_hl)) - 1 / (1 + exp(5 - fm_hl)))
    output v_kl = g_knee * (1 / (1 + exp(5 - em_kl)) - 1 / (1 + exp(5 - fm_kl)))
    output v_hr = g_hip * (1 / (1 + exp(5 - em_hr)) - 1 / (1 + exp(5 - fm_hr)))
    output v_kr = g_knee * (1 / (1 + exp(5 - em_kr)) - 1 / (1 + exp(5 - fm_kr)))
}";
    let end = src[b..].find("    output v_hl").unwrap() + b;
    let wired = format!(
        "{}    const decay = exp(-1)\n{RUNBOT_WIRED}{}{outputs}",
        &src[..a],
        &src[b..end]
    );
    let wired = wired.replace("load(\"weights/runbot_inter.csv\")", "0");
    // A walk: hips and knees swing, feet touch down and lift off, so GL/GR switch.
    let drive = |k: usize, x: &mut [f64]| {
        let ph = k as f64 * 0.05;
        x[0] = 89.0 + 11.0 * ph.sin();
        x[1] = 89.0 - 11.0 * ph.sin();
        x[2] = 145.0 + 30.0 * ph.cos();
        x[3] = 145.0 - 30.0 * ph.cos();
        x[4] = if ph.cos() > 0.0 { 2048.0 } else { 3500.0 };
        x[5] = if ph.cos() < 0.0 { 2048.0 } else { 3500.0 };
    };
    let mut rows = Vec::new();
    for (name, text) in [("tables", src.clone()), ("wired", wired)] {
        let c = match spinal_compiler::pipeline::compile_str(
            "circuits/modules/runbot_reflex.circuit",
            &text,
            &Default::default(),
        ) {
            Ok(c) => c,
            Err(_) if name == "tables" => compile("circuits/modules/runbot_reflex.circuit"),
            Err(f) => panic!(
                "{}",
                spinal_compiler::render::render_all(&f.diags, &f.sources)
            ),
        };
        let mut i = crate::support::interp(c, &[]);
        let mut x = vec![0.0; 6];
        let n = spinal_runtime::Circuit::outputs(&i).len();
        let mut out = vec![0.0; n];
        let mut r = Vec::new();
        for k in 0..2000 {
            drive(k, &mut x);
            spinal_runtime::Circuit::step(&mut i, &x, &mut out);
            r.push(out[..4].iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        }
        rows.push(r);
    }
    assert_eq!(rows[0], rows[1]);
    let switches = rows[0].windows(2).filter(|w| w[0][0] != w[1][0]).count();
    assert!(switches > 100, "the walk moves the voltages");
}
