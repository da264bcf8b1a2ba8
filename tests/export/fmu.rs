//! `spinal export-fmu` units (FMI 2.0 and 3.0), validated and simulated by fmpy (PyPI), against
//! `spinal run` on the interpreter with the same parameter and input values; checked by a second
//! checker (fmu-manipulation-toolbox's `fmutool -check`); and rebuilt from their `sources/` by
//! fmpy with CMake, as an importer on another platform builds them.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::{run, scratch};
use crate::support;

/// The Python that has fmpy: `$SPINAL_PYTHON`, else the virtual environment
/// `scripts/setup.sh` makes (`target/pyenv`), else `python3`.
fn python() -> PathBuf {
    let venv = support::root().join("target/pyenv/bin/python");
    let py = std::env::var_os("SPINAL_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            if venv.is_file() {
                venv
            } else {
                "python3".into()
            }
        });
    let ok = Command::new(&py)
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "fmpy is not importable from `{}`, so the FMU tests cannot run. Install it with \
         `scripts/setup.sh` (a virtual environment in target/pyenv with fmpy from PyPI); the \
         README's test command `scripts/test.sh` does this first",
        py.display()
    );
    py
}

/// Exports `file` as an FMI `version` ("2" or "3") unit into a scratch folder of its own for
/// `test` (tests run in parallel); returns its path.
fn export(test: &str, file: &str, version: &str) -> PathBuf {
    let stem = Path::new(file)
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let dir = scratch(&format!("{test}-fmu{version}-{stem}"));
    let fmu = dir.join(format!("{stem}.fmu"));
    let fmu_s = fmu.to_string_lossy().into_owned();
    let (code, out, err) = support::cli(&["export-fmu", file, "--fmi", version, "-o", &fmu_s]);
    assert_eq!(code, 0, "export-fmu {file}: {out}{err}");
    assert!(
        out.contains(&format!("FMI {version}.0 co-simulation")),
        "{out}"
    );
    fmu
}

/// Exports `file` as an FMI `version` unit, simulates it with fmpy for `steps` steps (`every`
/// circuit steps per communication step; 0: fmpy's choice) and compares every output at every
/// communication point with `spinal run --backend interp`. Returns the largest difference.
fn compare(
    file: &str,
    version: &str,
    steps: usize,
    every: usize,
    sets: &[(&str, f64)],
    inputs: &[(&str, f64)],
) -> f64 {
    let fmu = export("compare", file, version);
    let dir = fmu.parent().unwrap().to_path_buf();

    let mut args: Vec<String> = vec![
        "run".into(),
        file.into(),
        "--backend".into(),
        "interp".into(),
        "--steps".into(),
        steps.to_string(),
    ];
    for (n, v) in sets {
        args.extend(["--set".into(), format!("{n}={v:?}")]);
    }
    for (n, v) in inputs {
        args.extend(["--input".into(), format!("{n}={v:?}")]);
    }
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, trace, err) = support::cli(&argv);
    assert_eq!(code, 0, "spinal run {file}: {err}");
    let dt: f64 = trace
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();

    let starts: serde_json::Map<String, serde_json::Value> = sets
        .iter()
        .chain(inputs)
        .map(|(n, v)| (n.to_string(), serde_json::json!(v)))
        .collect();
    let csv = dir.join("fmpy.csv");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("export/fmpy_check.py");
    let o = run(Command::new(python())
        .arg(script)
        .arg(&fmu)
        .arg(format!("{:?}", dt * steps as f64))
        .arg(serde_json::Value::Object(starts).to_string())
        .arg(&csv)
        .arg(every.to_string()));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("refused a step of 1.5 dt"), "{said}");
    assert!(
        said.contains("initialization-mode outputs and FMU state: ok"),
        "{said}"
    );
    assert!(said.contains("refused startTime 1"), "{said}");

    let fmpy_rows: Vec<Vec<f64>> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let spinal_rows: Vec<Vec<f64>> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).map(|x| x.parse().unwrap()).collect())
        .collect();
    // fmpy's rows: t = 0 (the initial outputs), then one per communication step of `stride`
    // circuit steps; spinal's: steps 1..=N.
    let stride = steps / (fmpy_rows.len() - 1);
    assert_eq!(
        stride * (fmpy_rows.len() - 1),
        steps,
        "fmpy returned {} rows for {steps} steps",
        fmpy_rows.len()
    );
    if every > 0 {
        assert_eq!(stride, every);
    }
    // The FMU clamps outputs to their ports' limits, as `spinal drive` and `sim` do; a trace
    // does not.
    let compiled = support::compile(file);
    let limits: Vec<Option<(f64, f64)>> =
        spinal_compiler::layout::Layout::new(&compiled.checked, &[])
            .outputs
            .iter()
            .map(|p| p.meta.limit)
            .collect();
    let mut max_diff = 0.0f64;
    for (k, got) in fmpy_rows.iter().enumerate().skip(1) {
        let want = &spinal_rows[k * stride - 1];
        assert_eq!(got.len(), want.len(), "columns of {file}");
        assert!(
            (got[0] - want[0]).abs() < 1e-9 * want[0].abs().max(1.0),
            "time at step {}",
            k * stride
        );
        for ((g, w), limit) in got[1..].iter().zip(&want[1..]).zip(&limits) {
            let w = match limit {
                Some((lo, hi)) => w.clamp(*lo, *hi),
                None => *w,
            };
            let d = (g - w).abs();
            max_diff = max_diff.max(if d.is_nan() { f64::INFINITY } else { d });
        }
    }
    max_diff
}

#[test]
fn quad4_fmu_matches_spinal_run_bit_for_bit() {
    // No math function: the FMU and the interpreter agree exactly.
    for version in ["3", "2"] {
        let d = compare(
            "circuits/bench/quad4.circuit",
            version,
            2000,
            1,
            &[("legs[0].tau", 0.3)],
            &[],
        );
        assert_eq!(d, 0.0, "quad4 FMI {version} FMU vs spinal run");
    }
}

#[test]
fn kimura_fmu_with_inputs_matches_spinal_run() {
    for version in ["3", "2"] {
        let d = compare(
            "circuits/robots/kimura_quadruped.circuit",
            version,
            2000,
            0,
            &[],
            &[("hip[0]", 0.1), ("fz[2]", 30.0), ("gyro", -0.05)],
        );
        assert_eq!(d, 0.0, "kimura_quadruped FMI {version} FMU vs spinal run");
    }
    // The inputs reach the circuit: without them the trace is another.
    let file = "circuits/robots/kimura_quadruped.circuit";
    let (_, plain, _) = support::cli(&["run", file, "--steps", "300"]);
    let (_, driven, _) = support::cli(&[
        "run",
        file,
        "--steps",
        "300",
        "--input",
        "hip[0]=0.1",
        "--input",
        "fz[2]=30.0",
        "--input",
        "gyro=-0.05",
    ]);
    assert_ne!(plain, driven);
}

#[test]
fn dacbot_fmu_matches_spinal_run_within_the_libm_bound() {
    // tanh and friends come from the C library in the FMU: within the bound of
    // export::aot::LIBM_BOUND.
    let d = compare("circuits/robots/dacbot.circuit", "3", 3000, 0, &[], &[]);
    eprintln!("dacbot FMU vs spinal run: max |diff| {d:e}");
    assert!(d <= 1e-9, "dacbot FMU vs spinal run: {d:e}");
}

/// Code review 2, R7–R9: the FMU continues only from its own time, clamps outputs to their
/// limits, refuses parameter values that change a node's step count (all of one call or none),
/// and checks a serialised state before using it (its model, dt, counters).
#[test]
fn the_fmu_guards_time_limits_node_steps_and_states() {
    let dir = scratch("fmu-guards");
    let circuit = |name: &str, growth: &str| {
        format!(
            "circuit Clock {{ dt = 0.0005  state x = 0  d(x)/dt = 1  output o = x }}\n\
             circuit {name} {{\n    dt = 0.001\n    param gain = 1\n    state y = 0\n    y(t+1) = y + {growth}\n    \
             delay h[3] = y init 0\n    node c = Clock() {{ dt = 0.0005 }}\n    \
             output raw = gain * y + 0 * h[3] + 0 * c.o\n    output o = gain * y {{ limit -1..1 }}\n}}\n"
        )
    };
    let mut fmus = Vec::new();
    for (name, growth) in [("Guarded", "0.05"), ("Other", "0.07")] {
        let src = dir.join(format!("{name}.circuit"));
        std::fs::write(&src, circuit(name, growth)).unwrap();
        let fmu = dir.join(format!("{name}.fmu"));
        let (code, out, err) = support::cli(&[
            "export-fmu",
            src.to_str().unwrap(),
            "-o",
            fmu.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{out}{err}");
        fmus.push(fmu);
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("export/fmu_guards.py");
    let o = Command::new(python())
        .arg(script)
        .args(&fmus)
        .output()
        .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{said}");
    assert!(said.contains("fmu guards: ok"), "{said}");
    assert!(said.contains("is not the unit's time"), "{said}");
    assert!(
        said.contains("do not give node c its 2 inner steps"),
        "{said}"
    );
}

/// Item 5 of issue 34: the unit an importer builds from `sources/` (fmpy's CMake build, every
/// warning on) is the shipped one, output for output and bit for bit, in both FMI versions; both
/// checkers (fmpy's validation, fmutool -check) pass on both. A circuit with inputs and a
/// sub-stepped RK4 node (the half-centre), one with math functions and delay lines (DACBOT).
#[test]
fn fmus_rebuilt_from_their_sources_match_the_shipped_binary() {
    let cases: [(&str, &str); 3] = [
        (
            "circuits/robots/kimura_quadruped.circuit",
            r#"{"hip[0]": 0.1, "gyro": -0.05}"#,
        ),
        ("circuits/robots/dacbot.circuit", "{}"),
        ("examples/language/half_centre.circuit", "{}"),
    ];
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("export/fmu_sources.py");
    for (file, starts) in cases {
        for version in ["3", "2"] {
            let fmu = export("rebuilt", file, version);
            let o = Command::new(python())
                .arg(&script)
                .arg(&fmu)
                .arg("1.0")
                .arg(starts)
                .output()
                .unwrap();
            let said = format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            eprintln!("{file} FMI {version}:\n{said}");
            assert!(o.status.success(), "{file} FMI {version}: {said}");
            assert!(said.contains("fmutool -check: compliant"), "{said}");
            assert!(
                said.contains("built from sources/ with 0 compiler warnings"),
                "{said}"
            );
            assert!(said.contains("identical bit for bit: True"), "{said}");
        }
    }
}
