//! `spinal test` on the library: every circuit file declares scenarios, they all pass against
//! their stored snapshots, and a changed parameter fails with a readable diff.

use std::ffi::OsString;

use spinal_cli::FsLoader;

use crate::support::root;

fn spinal_test(args: &[&str]) -> (i32, String, String) {
    let mut argv: Vec<OsString> = vec!["spinal".into(), "test".into()];
    argv.extend(args.iter().map(OsString::from));
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = spinal_cli::run_with(argv, &mut FsLoader::default(), &mut out, &mut err);
    (
        code,
        String::from_utf8_lossy(&out).into_owned(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

#[test]
fn spinal_test_passes_on_the_library() {
    let dir = root().join("circuits");
    let (code, out, err) = spinal_test(&[dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    let last = out.lines().last().unwrap_or("");
    assert!(last.ends_with(" passed, 0 failed"), "{last}");
    let n: usize = last.split(' ').next().unwrap().parse().unwrap();
    assert!(n >= 15, "only {n} scenarios ran");
}

#[test]
fn every_library_circuit_has_a_scenario_with_a_snapshot() {
    for f in crate::support::library() {
        let text = std::fs::read_to_string(root().join(&f)).unwrap();
        assert!(text.contains("\ntest "), "{} declares no test", f.display());
        let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
        let snaps = root().join(f.parent().unwrap()).join("snapshots");
        let has = std::fs::read_dir(&snaps)
            .map(|rd| {
                rd.flatten().any(|e| {
                    e.file_name()
                        .to_string_lossy()
                        .starts_with(&format!("{stem}__"))
                })
            })
            .unwrap_or(false);
        assert!(
            has,
            "{} has no snapshot in {}",
            f.display(),
            snaps.display()
        );
    }
}

#[test]
fn a_changed_parameter_fails_with_a_readable_diff() {
    let tmp = std::env::temp_dir().join(format!("spinal-scenario-{}", std::process::id()));
    std::fs::create_dir_all(tmp.join("snapshots")).unwrap();
    let src = std::fs::read_to_string(root().join("circuits/neurons/so2.circuit")).unwrap();
    let snap =
        std::fs::read_to_string(root().join("circuits/neurons/snapshots/so2__frequency.snap"))
            .unwrap();
    std::fs::write(tmp.join("snapshots/so2__frequency.snap"), snap).unwrap();
    // Unchanged: passes.
    std::fs::write(tmp.join("so2.circuit"), &src).unwrap();
    let (code, out, _) = spinal_test(&[tmp.join("so2.circuit").to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    // One parameter changed: fails, naming the first differing step and column.
    std::fs::write(
        tmp.join("so2.circuit"),
        src.replace("param alpha = 1.01", "param alpha = 1.02"),
    )
    .unwrap();
    let (code, out, _) = spinal_test(&[tmp.join("so2.circuit").to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("FAILED"), "{out}");
    assert!(
        out.contains("first difference at step 40 (line 2), column `o0`: expected"),
        "{out}"
    );
    assert!(out.ends_with("0 passed, 1 failed\n"), "{out}");
    // --accept writes the new snapshot; then it passes again.
    let (code, _, _) = spinal_test(&["--accept", tmp.join("so2.circuit").to_str().unwrap()]);
    assert_eq!(code, 0);
    let (code, out, _) = spinal_test(&[tmp.join("so2.circuit").to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn expectation_failures_say_what_was_measured() {
    let tmp = crate::support::scratch_dir("expect");
    let f = tmp.join("osc.circuit");
    std::fs::write(
        &f,
        "circuit Osc { state a = 0.1  state b = 0  a(t+1) = 0.99 * a + 0.1 * b  b(t+1) = -0.1 * a + 0.99 * b  output o = a }
         test slow { node o = Osc()  output y = o.o  steps = 1000  expect frequency(y) in 0.5..0.6  snapshot none }",
    )
    .unwrap();
    let (code, out, _) = spinal_test(&[f.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        out.contains("expect frequency(y) in 0.5..0.6: measured 0.01"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}

/// Regression (language trial): a trot test on a quenched CPG passed, because the correlation of
/// two decayed signals is 1. A measure of a dead signal now fails, saying why.
#[test]
fn a_measure_of_a_dead_signal_fails() {
    let tmp = crate::support::scratch_dir("dead");
    let f = tmp.join("dead.circuit");
    std::fs::write(
        &f,
        "circuit Dead { state a = 1  state b = 0.5  a(t+1) = 0.9 * a  b(t+1) = 0.9 * b
           output x = a  output y = b }
         test trot { node d = Dead()  output x = d.x  output y = d.y  steps = 6000
           expect correlation(x, y) from 5000 in 0.99..1  snapshot none }
         test ticking { node d = Dead()  output x = d.x  steps = 600
           expect period(x) in 1..100  snapshot none }",
    )
    .unwrap();
    let (code, out, _) = spinal_test(&[f.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("expect correlation(x, y) from 5000 in 0.99..1.0: cannot be measured: `x`: the signal is constant (dead)"),
        "{out}"
    );
    assert!(
        out.contains("expect period(x) in 1.0..100.0: cannot be measured: `x`: the signal"),
        "{out}"
    );
    assert!(out.ends_with("0 passed, 2 failed\n"), "{out}");
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn measures_refuse_constant_signals_and_keep_live_ones() {
    use spinal_compiler::measure::{self, MeasureError};
    let sine: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.1).sin()).collect();
    let flat = vec![0.25; 1000];
    let noise: Vec<f64> = (0..1000).map(|k| 3.0 + (k % 2) as f64 * 1e-12).collect();
    assert!(measure::correlation(&sine, &sine).unwrap() > 0.999_999);
    assert!((measure::period(&sine).unwrap() - std::f64::consts::TAU / 0.1).abs() < 0.05);
    assert!(matches!(
        measure::correlation(&sine, &flat),
        Err(MeasureError::Constant { signal: 1, .. })
    ));
    assert!(matches!(
        measure::correlation(&noise, &noise),
        Err(MeasureError::Constant { signal: 0, .. })
    ));
    assert!(matches!(
        measure::period(&flat),
        Err(MeasureError::Constant { .. })
    ));
    assert!(matches!(
        measure::phase_lag(&sine, &flat),
        Err(MeasureError::Constant { signal: 1, .. })
    ));
    assert_eq!(
        measure::correlation(&sine, &flat[..10]),
        Err(MeasureError::LengthMismatch)
    );
    // Amplitude, mean, min and max of a constant are well defined (an amplitude test is how a
    // dead oscillator is asserted).
    assert_eq!(measure::amplitude(&flat), 0.0);
}

/// `value(x) at STEP`, windows `from A to B`, the step of an event, and a new test without a
/// snapshot passing with a note.
#[test]
fn harness_reads_values_windows_and_events() {
    let tmp = crate::support::scratch_dir("harness");
    let f = tmp.join("ramp.circuit");
    // n counts steps (n = k at step k); gate is true from step 200 to step 299.
    std::fs::write(
        &f,
        "circuit Ramp { state n = 0  n(t+1) = n + 1  output count = n  output gate = n >= 200 and n < 300 }
         test reads { node r = Ramp()  output n = r.count  output g = r.gate  steps = 400
           expect value(n) at 150 in 150..150
           expect mean(n) from 101 to 201 in 151..151
           expect max(n) to 50 in 50..50
           expect first(rising(g)) in 200..200
           expect first(falling(g)) from 250 in 300..300
           expect value(g) at 199 in 0..0 }",
    )
    .unwrap();
    let (code, out, err) = spinal_test(&[f.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("value(n) at 150 in 150.0..150.0 = 150"),
        "{out}"
    );
    assert!(
        out.contains("mean(n) from 101 to 201 in 151.0..151.0 = 151"),
        "{out}"
    );
    assert!(
        out.contains("first(rising(g)) in 200.0..200.0 = 200"),
        "{out}"
    );
    assert!(
        out.contains("first(falling(g)) from 250 in 300.0..300.0 = 300"),
        "{out}"
    );
    assert!(out.contains("no snapshot yet at"), "{out}");
    assert!(
        !tmp.join("snapshots").exists(),
        "nothing written without --accept"
    );
    let (code, out, _) = spinal_test(&["--accept", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("snapshot written"), "{out}");
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn harness_misuse_is_a_diagnostic() {
    let tmp = crate::support::scratch_dir("harness-bad");
    let f = tmp.join("bad.circuit");
    std::fs::write(
        &f,
        "circuit A { state n = 0  n(t+1) = n + 1  output o = n }
         test bad { node a = A()  output o = a.o  steps = 10
           expect value(o) in 0..1
           expect first(o) in 0..1
           expect mean(rising(o)) in 0..1
           expect first(spike(o)) in 0..1
           expect mean(o) from 8 to 3 in 0..1
           expect first(rising(o)) from 5 in 0..1  snapshot none }",
    )
    .unwrap();
    let (code, out, err) = spinal_test(&[f.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    for want in [
        "`value` reads one step: write `value(x) at STEP`",
        "`first` measures an event",
        "`mean` measures a signal, not an event",
        "unknown event `spike`",
        "the window ends (step 3) before it starts (step 8)",
    ] {
        assert!(err.contains(want), "missing {want:?} in\n{err}");
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn expectations_measure_elements_of_output_arrays() {
    let tmp = crate::support::scratch_dir("harness-arrays");
    let f = tmp.join("arrays.circuit");
    // x[i] -> 10 * drive[i]; only drive[1] is wired. gate[1] turns on once x[1] passes 0.5.
    std::fs::write(
        &f,
        "circuit Pair { input drive[2] = 0  state x[i in 0..2] = 0
           for i in 0..2 { x[i](t+1) = 0.9 * x[i] + drive[i] }
           output pos[i in 0..2] = x[i]  output gate[i in 0..2] = x[i] > 0.5 }
         test elements { node p = Pair()  p.drive[1] = 0.1
           output x[i in 0..2] = p.pos[i]  output g[i in 0..2] = p.gate[i]  steps = 300
           expect final(x[1]) in 0.999..1.001
           expect max(x[0]) in 0..0
           expect value(x[1]) at 1 in 0.1..0.1
           expect first(rising(g[1])) in 7..7
           snapshot none }
         test whole { node p = Pair()  output x[i in 0..2] = p.pos[i]  steps = 10
           expect final(x) in 0..1  snapshot none }",
    )
    .unwrap();
    let (code, out, err) = spinal_test(&[f.to_str().unwrap(), "--filter", "elements"]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("first(rising(g[1])) in 7.0..7.0 = 7"), "{out}");
    assert!(out.contains("value(x[1]) at 1 in 0.1..0.1 = 0.1"), "{out}");
    let (code, _, err) = spinal_test(&[f.to_str().unwrap(), "--filter", "whole"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("`x` is not an output of the test")
            && err.contains("`x` is an array of 2 outputs; measure one element, `x[0]` to `x[1]`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}
