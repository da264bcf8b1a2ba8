//! `spinal build` objects in a C harness (`harness.c`), against the interpreter: for every
//! library circuit on x86-64, and on aarch64 under qemu-user.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use spinal_runtime::{Circuit, PortKind};

use super::{define, run, scratch, tool};
use crate::support;

/// Steps compared per circuit; the state is compared every `EVERY` steps.
const STEPS: usize = 3000;
const EVERY: usize = 10;

/// Bound on |artefact − interpreter| for a circuit that calls a math function (the artefact
/// calls the C library's libm, the interpreter the pure-Rust libm crate: both are within an ulp
/// of the exact result). Circuits that call none must agree bit for bit.
/// Chosen before measuring: ulp-level differences in a stable (contracting) circuit stay at
/// the ulp level of the values, about 1e-15 for values of order 1; 1e-9 leaves room for the
/// growth a marginally stable oscillator gives them over 3000 steps.
const LIBM_BOUND: f64 = 1e-9;

/// Circuits whose dynamics are chaotic on purpose (the AMOS CPG with its control switched off
/// at times, §4.1 of docs/models.md): an ulp grows by the Lyapunov exponent each period, so
/// they are compared only while the difference is below the bound, for a stated number of
/// steps (`chaotic_steps`).
fn chaotic_steps(path: &Path) -> Option<usize> {
    let name = path.file_name()?.to_str()?;
    match name {
        "chaos.circuit" | "amos.circuit" => Some(300),
        _ => None,
    }
}

/// Deterministic inputs: booleans toggle, ranged inputs sweep their range, others oscillate
/// around their default. The adaptive SO(2) CPG gets the input of its own test (a 0.02
/// cycles/step sine, docs/models.md §3.2): the generic slow sweep of amplitude 0.5 drives its
/// frequency to 0.37 cycles/step, a regime where it amplifies any difference (measured: an
/// ulp grows to 0.03 by step 2500 there), which would test the regime, not the artefact.
fn inputs(file: &Path, c: &dyn Circuit, steps: usize) -> Vec<f64> {
    if file.ends_with("neurons/adaptive_so2.circuit") {
        return (0..steps)
            .map(|t| 0.2 * (2.0 * std::f64::consts::PI * 0.02 * t as f64).sin())
            .collect();
    }
    let mut v = Vec::with_capacity(steps * c.inputs().len());
    for t in 0..steps {
        for (k, p) in c.inputs().iter().enumerate() {
            let phase = 0.003 * (t as f64) * (k as f64 + 1.0);
            let x = if p.kind == PortKind::Bool {
                f64::from(((t / (97 + 13 * k)) + k) % 2 == 1)
            } else if let Some((lo, hi)) = p.meta.range {
                lo + (hi - lo) * (0.5 + 0.45 * phase.sin())
            } else {
                p.default + 0.5 * phase.sin()
            };
            v.push(x);
        }
    }
    v
}

struct Comparison {
    circuit: PathBuf,
    imports: bool,
    steps: usize,
    max_diff: f64,
    differing: usize,
    object_bytes: u64,
}

/// Builds `file` for `target` with the CLI, links the harness with `cc`, runs it (through
/// `runner` if given) and compares every output and state value with the interpreter.
fn compare(
    file: &Path,
    target: &str,
    cc: &Path,
    runner: Option<&[&str]>,
    sets: &[(usize, f64)],
) -> Comparison {
    let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
    let dir = scratch(&format!("{target}-{stem}-{}", sets.len()));
    let file_s = file.to_string_lossy().into_owned();
    let dir_s = dir.to_string_lossy().into_owned();
    let (code, out, err) = support::cli(&[
        "build", &file_s, "--target", target, "-o", &dir_s, "--name", "circuit",
    ]);
    assert_eq!(code, 0, "spinal build {file_s}: {out}{err}");
    let header = std::fs::read_to_string(dir.join("circuit.h")).unwrap();
    let math_c = std::fs::read_to_string(dir.join("spinal_math.c")).unwrap();
    let imports = !math_c.contains("calls no math function");
    let exe = dir.join("harness");
    // Portable C is built the way a user's build would: optimised for this machine, in GNU C
    // (where GCC fuses multiply-adds unless the file's pragma stops it). Straight-line C of
    // more than a megabyte (ring1000: 2.5 MB) is built unoptimised: GCC takes minutes over one
    // function that large at -O1 and above (measured 4.6 min at -O1, 12 s at -O0; docs/deploy.md).
    let c_file = dir.join("circuit.c");
    let big = std::fs::metadata(&c_file).is_ok_and(|m| m.len() > 1_000_000);
    let (flags, code_file): (&[&str], _) = if target == "c" && big {
        (&["-O0", "-std=gnu11"], c_file)
    } else if target == "c" {
        (&["-O3", "-march=native", "-std=gnu11"], c_file)
    } else {
        (&["-O2", "-std=c11"], dir.join("circuit.o"))
    };
    run(Command::new(cc)
        .args(flags)
        .args(["-Wall", "-Werror", "-o"])
        .arg(&exe)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("export/harness.c"))
        .arg(&code_file)
        .arg(dir.join("spinal_math.c"))
        .arg("-I")
        .arg(&dir)
        .arg("-lm"));
    let n_state_all = define(&header, "CIRCUIT_N_STATE");
    let n_params = define(&header, "CIRCUIT_N_PARAMS");
    let n_out = define(&header, "CIRCUIT_N_OUTPUTS");

    let mut interp = support::interp(support::compile(&file_s), &[]);
    for &(i, v) in sets {
        interp.set_param(i, v);
    }
    // The initial state from the pinned parameters, as the harness's init after prepare.
    interp.reset();
    let steps = chaotic_steps(file).unwrap_or(STEPS);
    let ins = inputs(file, &interp, steps);
    let n_in = interp.inputs().len();
    let mut cmd = match runner {
        Some(r) => {
            let mut c = Command::new(r[0]);
            c.args(&r[1..]).arg(&exe);
            c
        }
        None => Command::new(&exe),
    };
    cmd.arg(steps.to_string()).arg(EVERY.to_string());
    for &(i, v) in sets {
        cmd.arg(format!("{i}={:x}", v.to_bits()));
    }
    let mut child = cmd
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start the harness: {e}"));
    let bytes: Vec<u8> = ins.iter().flat_map(|x| x.to_le_bytes()).collect();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&bytes);
    });
    let output = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(
        output.status.success(),
        "harness of {file_s} on {target}: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let got: Vec<f64> = output
        .stdout
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();

    // Expected stream, from the interpreter, in the harness's order.
    let n_state = interp.state_values().len();
    let mut want: Vec<(f64, Option<usize>)> = Vec::new();
    want.extend(interp.param_values().iter().map(|&v| (v, None)));
    let state_row = |c: &dyn Circuit| -> Vec<(f64, Option<usize>)> {
        let mut row: Vec<(f64, Option<usize>)> =
            c.state_values().iter().map(|&v| (v, None)).collect();
        // The artefact's loop scratch is not the interpreter's: skipped.
        row.extend((n_state..n_state_all).map(|_| (0.0, Some(0))));
        row
    };
    want.extend(state_row(&interp));
    let mut outs = vec![0.0; n_out];
    for t in 1..=steps {
        interp.step(&ins[(t - 1) * n_in..t * n_in], &mut outs);
        want.extend(outs.iter().map(|&v| (v, None)));
        if t % EVERY == 0 {
            want.extend(state_row(&interp));
        }
    }
    assert_eq!(n_params, interp.param_values().len());
    assert_eq!(
        got.len(),
        want.len(),
        "{file_s} on {target}: the harness wrote {} values, expected {}",
        got.len(),
        want.len()
    );
    let (mut max_diff, mut differing) = (0.0f64, 0);
    for (g, (w, skip)) in got.iter().zip(&want) {
        if skip.is_some() || g.to_bits() == w.to_bits() {
            continue;
        }
        differing += 1;
        let d = (g - w).abs();
        max_diff = max_diff.max(if d.is_nan() { f64::INFINITY } else { d });
    }
    Comparison {
        circuit: file.to_path_buf(),
        imports,
        steps,
        max_diff,
        differing,
        object_bytes: std::fs::metadata(&code_file).unwrap().len(),
    }
}

fn check_all(target: &str, cc: &Path, runner: Option<&[&str]>) {
    let mut failures = Vec::new();
    let mut table = String::new();
    for file in support::library() {
        let c = compare(&file, target, cc, runner, &[]);
        table.push_str(&format!(
            "{target} {:<40} {:>6} steps  object {:>6} B  libm {:<3}  differing {:>6}  max |diff| {:e}\n",
            c.circuit.display(),
            c.steps,
            c.object_bytes,
            if c.imports { "yes" } else { "no" },
            c.differing,
            c.max_diff
        ));
        let ok = if c.imports {
            c.max_diff <= LIBM_BOUND
        } else {
            c.differing == 0
        };
        if !ok {
            failures.push(c.circuit.display().to_string());
        }
    }
    eprint!("{table}");
    assert!(
        failures.is_empty(),
        "{target}: outside the bound: {failures:?}\n{table}"
    );
}

#[test]
fn x86_64_objects_reproduce_the_interpreter() {
    let cc = tool("cc", "gcc");
    check_all("x86_64", &cc, None);
}

#[test]
fn portable_c_reproduces_the_interpreter() {
    let cc = tool("cc", "gcc");
    check_all("c", &cc, None);
}

#[test]
fn aarch64_objects_reproduce_the_interpreter_under_qemu() {
    let cc = tool("aarch64-linux-gnu-gcc", "gcc-aarch64-linux-gnu");
    let qemu = tool("qemu-aarch64", "qemu-user");
    let qemu = qemu.to_string_lossy().into_owned();
    check_all(
        "aarch64",
        &cc,
        Some(&[qemu.as_str(), "-L", "/usr/aarch64-linux-gnu"]),
    );
}

#[test]
fn pinned_parameters_and_derived_defaults_follow_the_interpreter() {
    // `b` defaults to a function of `a`; pinning `a` must move `b` (prepare evaluates the
    // defaults in dependency order), and the initial state reads both.
    let dir = scratch("derived-src");
    let file = dir.join("derived.circuit");
    std::fs::write(
        &file,
        "circuit Derived {\n    dt = 0.01\n    param a = 2\n    param b = a * 3 + 1\n    param tau = b / 10\n    state x = b\n    tau * d(x)/dt = a - x\n    output y = x\n    output bb = b\n}\n",
    )
    .unwrap();
    let cc = tool("cc", "gcc");
    let c = compare(&file, "x86_64", &cc, None, &[(1, 5.0)]);
    assert_eq!(c.differing, 0, "pinned `a`: {} values differ", c.differing);
    // A library circuit with a hoisted factor (dt / tau) recomputed after the pin.
    let c = compare(
        Path::new("circuits/bench/quad4.circuit"),
        "x86_64",
        &cc,
        None,
        &[(6, 0.3), (9, -1.5)],
    );
    assert_eq!(c.differing, 0, "quad4 with two pinned parameters");
}

#[test]
fn the_deploy_example_loop_runs_on_aarch64_and_matches_spinal_run() {
    // docs/deploy.md's worked example, exactly as the document builds it.
    let cc = tool("aarch64-linux-gnu-gcc", "gcc-aarch64-linux-gnu");
    let qemu = tool("qemu-aarch64", "qemu-user");
    let dir = scratch("deploy-example");
    let dir_s = dir.to_string_lossy().into_owned();
    let file = "circuits/robots/kimura_quadruped.circuit";
    let (code, out, err) = support::cli(&["build", file, "--target", "aarch64", "-o", &dir_s]);
    assert_eq!(code, 0, "{out}{err}");
    let exe = dir.join("loop");
    run(Command::new(cc)
        .args(["-O2", "-Wall", "-Werror", "-I", &dir_s])
        .arg(support::root().join("examples/deploy/kimura_loop.c"))
        .arg(dir.join("kimura_quadruped.o"))
        .arg(dir.join("spinal_math.c"))
        .arg("-lm")
        .arg("-o")
        .arg(&exe));
    let o = run(Command::new(qemu)
        .args(["-L", "/usr/aarch64-linux-gnu"])
        .arg(&exe));
    let printed = String::from_utf8_lossy(&o.stdout).into_owned();
    let (code, trace, err) = support::cli(&["run", file, "--steps", "2000"]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = trace.lines().collect();
    let mut n = 0;
    for line in printed.lines() {
        let f: Vec<&str> = line.split(' ').collect();
        let step: usize = f[0].parse().unwrap();
        assert_eq!(f[1], "torque[0]");
        let got: f64 = f[2].parse().unwrap();
        let want: f64 = rows[step].split(',').nth(2).unwrap().parse().unwrap();
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "step {step}: {got} vs {want}"
        );
        n += 1;
    }
    assert_eq!(n, 4, "the loop printed:\n{printed}");
}

#[test]
fn the_header_compiles_as_c_plus_plus() {
    let cxx = tool("c++", "g++");
    for file in [
        "circuits/bench/quad4.circuit",
        "circuits/robots/kimura_quadruped.circuit",
        "circuits/robots/crab_hexapod.circuit",
    ] {
        let stem = Path::new(file)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let dir = scratch(&format!("cxx-{stem}"));
        let dir_s = dir.to_string_lossy().into_owned();
        let (code, out, err) = support::cli(&["build", file, "-o", &dir_s, "--name", "circuit"]);
        assert_eq!(code, 0, "{out}{err}");
        run(Command::new(&cxx)
            .args([
                "-std=c++17",
                "-fsyntax-only",
                "-Wall",
                "-Werror",
                "-x",
                "c++",
                "-I",
                &dir_s,
            ])
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("export/harness.c")));
    }
}
