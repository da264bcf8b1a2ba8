//! The three benchmark circuits against `bench_checkpoints.json` (a copy of
//! `shared/spec/bench_checkpoints.json`), tolerance 1e-9; quad4 and ring1000 must also match
//! bit for bit, since they follow the reference operation order exactly.

use crate::support::{compile, interp, run_rows};

fn checkpoints() -> serde_json::Value {
    let text =
        std::fs::read_to_string(crate::support::root().join("tests/data/bench_checkpoints.json"))
            .expect("checkpoints");
    serde_json::from_str(&text).expect("json")
}

fn check(name: &str, file: &str, steps: usize, bit_exact: bool) {
    let ck = checkpoints();
    let mut c = interp(compile(file), &[]);
    let rows = run_rows(&mut c, steps);
    let mut n = 0;
    for (step, vals) in ck[name].as_object().expect("object") {
        let step: usize = step.parse().expect("step");
        for (k, v) in vals.as_array().expect("array").iter().enumerate() {
            let want: f64 = v.as_str().expect("string").parse().expect("number");
            let got = rows[step - 1][k];
            assert!(
                (got - want).abs() <= 1e-9,
                "{name} step {step} col {k}: got {got:?}, want {want:?}"
            );
            if bit_exact {
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{name} step {step} col {k}: not bit-identical"
                );
            }
            n += 1;
        }
    }
    assert!(n >= 10);
    let stats = &ck[format!("{name}_stats")];
    let all: Vec<f64> = rows.iter().flatten().copied().collect();
    let min = all.iter().copied().fold(f64::INFINITY, f64::min);
    let max = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let sum: f64 = all.iter().sum();
    let want = |k: &str| -> f64 { stats[k].as_str().expect("stat").parse().expect("number") };
    assert!(
        (min - want("min")).abs() <= 1e-9 && (max - want("max")).abs() <= 1e-9,
        "{name} min/max"
    );
    assert!(
        (sum - want("sum")).abs() <= 1e-9 * want("sum").abs().max(1.0),
        "{name} sum {sum} vs {}",
        want("sum")
    );
}

#[test]
fn quad4() {
    check("quad4", "circuits/bench/quad4.circuit", 10_000, true);
}

#[test]
fn ring1000() {
    check("ring1000", "circuits/bench/ring1000.circuit", 10_000, true);
}

#[test]
fn so2() {
    // libm's tanh differs from the reference's in the last bits, so only the tolerance applies.
    check("so2", "circuits/bench/so2.circuit", 1_000_000, false);
}

#[test]
fn quad4_settles_into_a_trot() {
    // LF with RH in phase, RF with LH in phase, the pairs half a period apart (bench.md).
    let mut c = interp(compile("circuits/bench/quad4.circuit"), &[]);
    let rows = run_rows(&mut c, 10_000);
    let tail = &rows[5000..];
    let corr = |a: usize, b: usize| {
        let (ma, mb) = (mean(tail, a), mean(tail, b));
        let cov: f64 = tail.iter().map(|r| (r[a] - ma) * (r[b] - mb)).sum();
        let va: f64 = tail.iter().map(|r| (r[a] - ma).powi(2)).sum();
        let vb: f64 = tail.iter().map(|r| (r[b] - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    };
    assert!(corr(0, 2) > 0.99, "LF-RH {}", corr(0, 2));
    assert!(corr(1, 3) > 0.99, "RF-LH {}", corr(1, 3));
    assert!(corr(0, 1) < -0.5, "LF-RF {}", corr(0, 1));
    // Period from upward zero crossings of the LF torque about its mean: 1.325 s.
    let m = mean(tail, 0);
    let ups: Vec<usize> = (1..tail.len())
        .filter(|&i| tail[i - 1][0] < m && tail[i][0] >= m)
        .collect();
    let period = (ups[ups.len() - 1] - ups[0]) as f64 / (ups.len() - 1) as f64 * 0.001;
    assert!((period - 1.325).abs() < 0.01, "period {period}");
}

fn mean(rows: &[Vec<f64>], k: usize) -> f64 {
    rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64
}
