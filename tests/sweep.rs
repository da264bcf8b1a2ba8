//! `spinal sweep`: parameter sets as instances of one compiled circuit on every core.

use crate::support::cli;
use spinal_cli::sweep;

#[test]
fn value_lists_and_their_product() {
    let a = sweep::axis("w=-1:-3:5").unwrap();
    assert_eq!(a.values, vec![-1.0, -1.5, -2.0, -2.5, -3.0]);
    assert_eq!(sweep::axis("k=0.5").unwrap().values, vec![0.5]);
    assert_eq!(sweep::axis("k=1,2, 4").unwrap().values, vec![1.0, 2.0, 4.0]);
    let axes = vec![
        sweep::axis("a=1,2").unwrap(),
        sweep::axis("b=10,20,30").unwrap(),
    ];
    assert_eq!(sweep::count(&axes), 6);
    // The first axis varies slowest.
    let all: Vec<Vec<f64>> = (0..6).map(|k| sweep::point(&axes, k)).collect();
    assert_eq!(all[0], vec![1.0, 10.0]);
    assert_eq!(all[1], vec![1.0, 20.0]);
    assert_eq!(all[3], vec![2.0, 10.0]);
    for bad in ["w", "w=1:2", "w=1:2:0", "w=a:2:3", "w=nan", "w=1,,2"] {
        assert!(sweep::axis(bad).is_err(), "{bad}");
    }
    let m = sweep::metric("correlation(a, b) from 10 to 20").unwrap();
    assert_eq!((m.signals.len(), m.from, m.to), (2, Some(10), Some(20)));
    for bad in [
        "period",
        "period()",
        "periodd(x)",
        "period(x) from",
        "correlation(a)",
        "max(x) after 3",
    ] {
        assert!(sweep::metric(bad).is_err(), "{bad}");
    }
}

const ARGS: [&str; 12] = [
    "sweep",
    "circuits/neurons/matsuoka.circuit",
    "--circuit",
    "Matsuoka",
    "--set",
    "w_fe=-0.5:-5:46",
    "--steps",
    "40000",
    "--metric",
    "amplitude(torque) from 20000",
    "--metric",
    "period(torque) from 20000",
];

/// docs/models.md §1.7: two mutually inhibiting neurons with adaptation oscillate iff
/// 1 + tau/tau' < |w_fe| < 1 + beta (1.0667 < |w_fe| < 4 with the library's tau = 0.04,
/// tau' = 0.6, beta = 3). Swept over |w_fe| = 0.5 ... 5 in steps of 0.1.
#[test]
fn a_sweep_of_w_fe_finds_the_matsuoka_oscillation_window() {
    let (code, out, err) = cli(&ARGS);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Vec<String>> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 46);
    for r in &rows {
        let w: f64 = r[1].parse().unwrap();
        let amp: f64 = r[2].parse().unwrap();
        let inside = w.abs() > 1.0 + 0.04 / 0.6 && w.abs() < 4.0;
        assert_eq!(amp > 0.1, inside, "w_fe = {w}: amplitude {amp}");
        // A period where it oscillates (towards the upper bound the period outgrows the 20,000
        // measured steps: 6,947 steps at -3.8); an empty field (with a note) where the
        // oscillator is dead or locked, well outside the window (just below the lower bound a
        // slowly decaying oscillation still has a period).
        if inside && w.abs() <= 3.8 {
            assert!(!r[3].is_empty(), "w_fe = {w}: no period");
        }
        if w.abs() < 0.95 || w.abs() > 4.05 {
            assert!(r[3].is_empty(), "w_fe = {w}: period `{}`", r[3]);
        }
    }
    // At w_fe = -2 the free-running period is 1828 steps of 0.5 ms (docs/models.md §1.6).
    let at2 = rows.iter().find(|r| r[1] == "-2.0").unwrap();
    let p: f64 = at2[3].parse().unwrap();
    assert!((1818.0..=1838.0).contains(&p), "period {p}");
    assert!(
        err.contains("could not be measured in 17 of 46 instances"),
        "{err}"
    );
}

/// The rows do not depend on the thread count or the backend: the same CSV on 1 and 2 threads,
/// on the JIT and the interpreter.
#[test]
fn a_sweep_is_the_same_on_any_number_of_threads_and_either_backend() {
    let run = |extra: &[&str]| {
        let mut args = ARGS.to_vec();
        args[7] = "6000";
        args[9] = "amplitude(torque) from 3000";
        args[11] = "final(y_e)";
        args.extend_from_slice(extra);
        let (code, out, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
        out
    };
    let one = run(&["--threads", "1"]);
    assert_eq!(one, run(&["--threads", "2"]));
    assert_eq!(one, run(&["--threads", "2", "--backend", "interp"]));
}

#[test]
fn sweep_mistakes_are_usage_errors_that_name_the_fix() {
    let base = [
        "sweep",
        "circuits/neurons/matsuoka.circuit",
        "--circuit",
        "Matsuoka",
        "--steps",
        "10",
    ];
    let run = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        cli(&a)
    };
    let (code, _, err) = run(&["--set", "w_fx=1:2:3", "--metric", "max(torque)"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no parameter `w_fx`") && err.contains("w_fe"),
        "{err}"
    );
    let (code, _, err) = run(&["--set", "w_fe=-2", "--metric", "max(torqe)"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no output or path `torqe`") && err.contains("torque"),
        "{err}"
    );
    let (code, _, err) = run(&["--set", "w_fe=-2"]);
    assert_eq!(code, 2);
    assert!(err.contains("give at least one `--metric`"), "{err}");
    let (code, _, err) = run(&["--set", "dt=0:1:3", "--metric", "max(torque)"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("`dt` must be a positive number of seconds"),
        "{err}"
    );
}

/// Derived parameters follow the swept ones (`param k = 2 * tau`), a non-finite output stops an
/// instance instead of becoming a measurement, and a two-signal metric keeps the CSV rectangular.
#[test]
fn derived_parameters_follow_and_bad_outputs_are_not_measured() {
    let dir = crate::support::scratch_dir("sweep");
    let f = dir.join("d.circuit");
    std::fs::write(
        &f,
        "circuit D {\n param tau = 1\n param k = 2 * tau\n param a = 1\n state x = 0\n x(t+1) = x + 1\n output kk = k + 0 * x\n output y = sqrt(a) + 0 * x\n}\n",
    )
    .unwrap();
    let file = f.display().to_string();
    let (code, out, err) = cli(&[
        "sweep",
        &file,
        "--set",
        "tau=1,2,3",
        "--set",
        "a=1,-1",
        "--steps",
        "5",
        "--metric",
        "final(kk)",
        "--metric",
        "max(y)",
        "--metric",
        "correlation(kk, y)",
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "instance,tau,a,final(kk),max(y),correlation(kk; y)"
    );
    assert!(lines.iter().all(|l| l.split(',').count() == 6), "{out}");
    let kk: Vec<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(3).unwrap())
        .collect();
    assert_eq!(kk, ["2.0", "", "4.0", "", "6.0", ""], "{out}");
    assert!(
        lines[2].ends_with(",,,"),
        "a = -1 must not be measured: {out}"
    );
    assert!(err.contains("`y` was NaN at step 1"), "{err}");
}

/// Lanes of one kernel give exactly the rows of one instance per kernel — bit for bit, with
/// partial last chunks, derived parameters, events and delay lines, and lanes that stop on a
/// non-finite value while the others run on (same message as a lone instance).
#[test]
fn lanes_of_one_kernel_give_the_rows_of_single_instances() {
    let dir = crate::support::scratch_dir("lanes");
    let f = dir.join("e.circuit");
    std::fs::write(
        &f,
        "circuit E {\n dt = 0.01\n param a = 1\n param k = 3 * a\n input u = 0.25\n state x = 0.1\n delay h[4] = x init 0\n\
         x(t+1) = tanh(k * x + u) + (if rising(x > 0.5) then 0.1 else 0) + h[3] * 0.01\n\
         output y = x + sqrt(a - 0.2) + 0 * x\n output z = h[2]\n}\n",
    )
    .unwrap();
    let file = f.display().to_string();
    // Lanes that overflow at different steps, inside and at the ends of the 1,024-step blocks
    // `Circuit::run` takes (g = 2: 2^1024 is the first infinity, at step 1024).
    let g = dir.join("g.circuit");
    std::fs::write(
        &g,
        "circuit G {\n param g = 1\n state x = 1\n x(t+1) = x * g\n output y = x\n}\n",
    )
    .unwrap();
    let grow = g.display().to_string();
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "sweep",
            &file,
            "--set",
            "a=-0.5:2:23",
            "--steps",
            "300",
            "--metric",
            "max(y)",
            "--metric",
            "correlation(y, z) from 10",
            "--metric",
            "final(x)",
        ],
        vec![
            "sweep",
            "circuits/bench/quad4.circuit",
            "--set",
            "w_c=-1.0:-3.0:7",
            "--set",
            "legs[0].u0=0.8:1.2:5",
            "--steps",
            "3000",
            "--metric",
            "period(torque_lf) from 1000",
            "--metric",
            "amplitude(legs[1].u_e)",
        ],
        vec![
            "sweep",
            &grow,
            "--set",
            "g=2,1,1.5,1.3,1.25,1,1.7,1.1,1.05,1.9,1.01,1.6,1.4,1.35,1.45,1.02,1.8",
            "--steps",
            "3000",
            "--metric",
            "max(y)",
        ],
    ];
    for case in &cases {
        let run = |extra: &[&str]| {
            let mut args = case.clone();
            args.extend_from_slice(extra);
            let (code, out, err) = cli(&args);
            assert_eq!(code, 0, "{err}");
            (out, err)
        };
        let (single, _) = run(&["--lanes", "1"]);
        for lanes in ["16", "5"] {
            for backend in ["jit", "interp"] {
                let (out, err) = run(&["--lanes", lanes, "--backend", backend]);
                assert!(err.contains(&format!("{lanes} lanes per kernel")), "{err}");
                assert_eq!(out, single, "{lanes} lanes on the {backend}");
            }
        }
    }
    let (_, _, err) = cli(&cases[0]);
    assert!(err.contains("`y` was NaN at step 1"), "{err}");
    let (_, _, err) = cli(&cases[2]);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(err.contains("`x` was inf at step 1024"), "{err}");
}
