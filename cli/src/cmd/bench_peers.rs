//! `spinal bench FILE --peers`: the benchmark circuit as gcc, numba and JAX users write it
//! (`scripts/peers/peers.py`, run with `$SPINAL_PYTHON` or `python3`), side by side with the
//! JIT's many-steps entry timed in this process right after them: every peer runs its own loop
//! over all steps, so `Circuit::run` is the figure to compare.
use std::io::Write;
use std::path::Path;
use std::process::Command;

use spinal_compiler::layout::Layout;

use crate::bench::Baseline;

/// The `spinal` whose interpreter checks the peers: `$SPINAL_BIN`, else this executable.
fn spinal_for_reference() -> std::ffi::OsString {
    std::env::var_os("SPINAL_BIN")
        .or_else(|| std::env::current_exe().ok().map(Into::into))
        .unwrap_or_else(|| "spinal".into())
}

/// Runs the peers for `checked`'s circuit and prints them (JSON: one object on its own line).
pub fn print_peers(
    script: &Path,
    checked: &std::sync::Arc<spinal_compiler::check::Checked>,
    json: bool,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let ir = checked.ir();
    let which: Vec<String> = match Baseline::for_circuit(&ir.name, ir.states.len()) {
        Some(Baseline::Quad4) => vec!["quad4".into()],
        Some(Baseline::Ring(n)) => vec!["ring".into(), "--n".into(), n.to_string()],
        _ => {
            let _ = writeln!(
                stderr,
                "error: `--peers` has peers for circuits/bench/quad4.circuit and ring1000.circuit (any N) only, not `{}`",
                ir.name
            );
            return 2;
        }
    };
    if !script.is_file() {
        let _ = writeln!(
            stderr,
            "error: no peer harness at `{}`: run from the repository's root, or give its path: `--peers PATH/scripts/peers/peers.py`",
            script.display()
        );
        return 2;
    }
    let python = std::env::var("SPINAL_PYTHON").unwrap_or_else(|_| "python3".into());
    let out = Command::new(&python)
        .arg(script)
        .args(&which)
        .arg("--json")
        .env("SPINAL_BIN", spinal_for_reference())
        .output();
    let out = match out {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            let _ = writeln!(
                stderr,
                "error: the peer harness failed ({}):\n{}",
                o.status,
                String::from_utf8_lossy(&o.stderr)
            );
            return 1;
        }
        Err(e) => {
            let _ = writeln!(
                stderr,
                "error: cannot run `{python}` (set SPINAL_PYTHON to the Python that has numba and jax): {e}"
            );
            return 1;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let Some(v) = text
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
    else {
        let _ = writeln!(stderr, "error: the peer harness printed no JSON:\n{text}");
        return 1;
    };
    let steps = v["steps"].as_u64().unwrap_or(100_000);
    // The JIT's many-steps entry, now, beside them.
    let layout = Layout::new(checked, &[]);
    let jit_run = match spinal_compiler::codegen::compile(checked, &layout, &Default::default()) {
        Ok(code) => match spinal_compiler::codegen::JitCircuit::new(
            std::sync::Arc::new(code),
            std::sync::Arc::clone(checked),
            std::sync::Arc::new(layout),
        ) {
            Ok(mut c) => {
                crate::bench::time_run(&mut c, steps.min(10_000));
                let mut t: Vec<f64> = (0..5)
                    .map(|_| crate::bench::time_run(&mut c, steps))
                    .collect();
                t.sort_by(f64::total_cmp);
                t[2]
            }
            Err(e) => {
                let _ = writeln!(stderr, "error: {e}");
                return 1;
            }
        },
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let empty = Vec::new();
    let peers = v["peers"].as_array().unwrap_or(&empty);
    if json {
        let obj = serde_json::json!({
            "peers": peers,
            "steps": steps,
            "ns_per_step_jit_run": jit_run,
        });
        let _ = writeln!(stdout, "{obj}");
        return 0;
    }
    let _ = writeln!(
        stdout,
        "peers ({}, {steps} steps per run, the median of 5; each its own loop over every step):",
        script.display()
    );
    let _ = writeln!(
        stdout,
        "  {:<34} {jit_run:>10.2} ns/step   (Circuit::run, timed just after the peers)",
        "spinal jit run"
    );
    for p in peers {
        let label = p["peer"].as_str().unwrap_or("?");
        let check = p["check"].as_str().unwrap_or("?");
        match p["ns_per_step"].as_f64() {
            Some(ns) => {
                let _ = writeln!(
                    stdout,
                    "  {label:<34} {ns:>10.2} ns/step   jit run / peer = {:.3}   output: {check}",
                    jit_run / ns
                );
            }
            None => {
                let _ = writeln!(stdout, "  {label:<34} {:>18}", "not installed");
            }
        }
    }
    0
}
