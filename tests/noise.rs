//! Seeded noise sources (docs/language.md, "Noise"): `noise(sigma)` and `ou(tau, sigma)`,
//! the same numbers on both backends, reproducible per `noise_seed`, with the statistics they
//! promise.

use crate::events::driven;
use crate::support::{cli, compile_src, scratch_dir};

/// An independent implementation of the generator `spinal_runtime::math::gauss` documents
/// (SplitMix64 over the bits of the stream and the counter, Box–Muller), written from its
/// description: the first samples must match to the bit.
fn reference_gauss(stream: f64, key: f64) -> f64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    let h1 = mix(stream.to_bits() ^ mix(key.to_bits()));
    let h2 = mix(h1 ^ 0xD1B5_4A32_D192_ED03);
    let u1 = ((h1 >> 11) as f64 + 1.0) / 9_007_199_254_740_992.0;
    let u2 = (h2 >> 11) as f64 / 9_007_199_254_740_992.0;
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2)
}

const SRC: &str = "circuit N {
    dt = 0.001
    let xi = noise(0.5)
    state seen = 0
    seen(t+1) = xi
    output o = xi
    output recorded = seen
    output w = ou(0.05, 2)
}";

fn mean_std(x: &[f64]) -> (f64, f64) {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / x.len() as f64;
    (m, v.sqrt())
}

#[test]
fn noise_is_the_documented_generator_on_both_backends() {
    let r = driven(SRC, 40_000, |_| vec![]);
    // Stream 0 is the first call, seed 0; the counter is the step.
    for (n, row) in r.iter().take(5).enumerate() {
        assert_eq!(
            row[0].to_bits(),
            (0.5 * reference_gauss(0.0, n as f64)).to_bits()
        );
    }
    // An update reading the same `let` sees the same sample in the same step.
    for row in &r {
        assert_eq!(row[0].to_bits(), row[1].to_bits());
    }
    // Statistics over 40,000 samples: the standard error of the mean is 0.5 / 200 = 0.0025
    // and of the standard deviation about 0.5 / 283 = 0.0018; bounds at 4 of them.
    let o: Vec<f64> = r.iter().map(|x| x[0]).collect();
    let (m, s) = mean_std(&o);
    assert!(m.abs() < 0.01, "mean {m}");
    assert!((s - 0.5).abs() < 0.0072, "std {s}");
    // OU: stationary standard deviation sigma = 2, correlation exp(-lag dt / tau) at a lag.
    // Its correlation time is 50 steps, so 38,000 samples are about 380 independent ones:
    // the standard deviation's standard error is about 2 / sqrt(2 * 380) = 0.07.
    let w: Vec<f64> = r[2000..].iter().map(|x| x[2]).collect();
    let (mw, sw) = mean_std(&w);
    assert!((sw - 2.0).abs() < 0.3, "ou std {sw}");
    let lag = 50;
    let c = w
        .windows(lag + 1)
        .map(|p| (p[0] - mw) * (p[lag] - mw))
        .sum::<f64>()
        / (w.len() - lag) as f64
        / (sw * sw);
    assert!(
        (c - (-1.0f64).exp()).abs() < 0.12,
        "ou correlation at 50 steps {c}"
    );
}

#[test]
fn a_seed_reproduces_a_trajectory_and_another_seed_changes_it() {
    let dir = scratch_dir("noise-seed");
    let f = dir.join("n.circuit");
    std::fs::write(&f, SRC).unwrap();
    let path = f.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["run", path, "--steps", "200"];
        args.extend_from_slice(extra);
        let (code, out, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
        out
    };
    let a = run(&[]);
    assert_eq!(a, run(&[]), "a rerun is identical");
    assert_eq!(a, run(&["--backend", "interp"]), "both backends");
    let b = run(&["--set", "noise_seed=7"]);
    assert_ne!(a, b);
    assert_eq!(b, run(&["--set", "noise_seed=7"]));
}

#[test]
fn every_instance_of_a_node_array_draws_its_own_stream() {
    let r = driven(
        "circuit Src { output y = noise(1) }
         circuit Pool {
             node s[i in 0..4] = Src()
             output y[i in 0..4] = s[i].y
         }",
        4000,
        |_| vec![],
    );
    for i in 0..4 {
        for j in i + 1..4 {
            let (a, b): (Vec<f64>, Vec<f64>) = r.iter().map(|x| (x[i], x[j])).unzip();
            let (ma, sa) = mean_std(&a);
            let (mb, sb) = mean_std(&b);
            let c = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - ma) * (y - mb))
                .sum::<f64>()
                / a.len() as f64
                / (sa * sb);
            // Independent streams: |c| below 4 standard errors (1 / sqrt(4000) = 0.016).
            assert!(c.abs() < 0.064, "instances {i} and {j}: correlation {c}");
        }
    }
}

#[test]
fn noise_mistakes_are_diagnostics() {
    for (src, code) in [
        ("circuit A { output o = noise() }", "E0204"),
        ("circuit A { output o = ou(1) }", "E0204"),
        ("circuit A { output o = noise(true) }", "E0301"),
        (
            "fn jitter(x) = x + noise(1)\ncircuit A { output o = jitter(1) }",
            "E0216",
        ),
    ] {
        let err = compile_src(src).unwrap_err();
        assert!(err.contains(code), "{src}\n{err}");
    }
}
