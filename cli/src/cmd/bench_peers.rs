//! `spinal bench FILE --peers`: the benchmark circuit as gcc, numba and JAX users write it
//! (`scripts/peers/peers.py`, run with `$SPINAL_PYTHON` or `python3`), side by side with the
//! JIT's many-steps entry timed in this process just before and just after them: every peer
//! runs its own loop over all steps, so `Circuit::run` is the figure to compare.
use std::io::Write;
use std::path::Path;
use std::process::Command;

use spinal_compiler::codegen::{JitCircuit, JitOptions};
use spinal_compiler::layout::Layout;

use crate::bench::Baseline;

/// What `--peers` measured.
pub struct Peers {
    /// The harness's own object: `steps`, `peers` (`peer`, `ns_per_step`, `check`).
    harness: serde_json::Value,
    steps: u64,
    /// The JIT's `run`, ns/step: the median of runs before and after the peers.
    jit_run: f64,
}

/// The `spinal` whose interpreter checks the peers: `$SPINAL_BIN`, else this executable.
fn spinal_for_reference() -> std::ffi::OsString {
    std::env::var_os("SPINAL_BIN")
        .or_else(|| std::env::current_exe().ok().map(Into::into))
        .unwrap_or_else(|| "spinal".into())
}

/// `Err(2)` after saying so when there is no peer harness at `script`: checked before the
/// benchmark runs, and again before the peers.
pub fn missing_harness(script: &Path, stderr: &mut dyn Write) -> Result<(), i32> {
    if !script.is_file() {
        let _ = writeln!(
            stderr,
            "error: no peer harness at `{}`: run from the repository's root, or give its path: `--peers PATH/scripts/peers/peers.py`",
            script.display()
        );
        return Err(2);
    }
    Ok(())
}

/// Runs the peers for `checked`'s circuit (`steps` per timed run, else the harness's default)
/// and times the JIT's `run` around them; `Err(exit code)` after saying why.
pub fn peers(
    script: &Path,
    checked: &std::sync::Arc<spinal_compiler::check::Checked>,
    opts: &JitOptions,
    steps: Option<u64>,
    stderr: &mut dyn Write,
) -> Result<Peers, i32> {
    let ir = checked.ir();
    // Steps per timed run: given, else about 40 ms of the hand-written code.
    let (which, default_steps): (Vec<String>, u64) = match Baseline::for_circuit(
        &ir.name,
        ir.states.len(),
    ) {
        Some(Baseline::Quad4) => (vec!["quad4".into()], 2_000_000),
        Some(Baseline::Ring(n)) => (
            vec!["ring".into(), "--n".into(), n.to_string()],
            (20_000_000 / n as u64).max(2_000),
        ),
        _ => {
            let _ = writeln!(
                stderr,
                "error: `--peers` has peers for circuits/bench/quad4.circuit and ring1000.circuit (any N) only, not `{}`",
                ir.name
            );
            return Err(2);
        }
    };
    missing_harness(script, stderr)?;
    let layout = Layout::new(checked, &[]);
    let mut jit = match spinal_compiler::codegen::compile(checked, &layout, opts)
        .map_err(|e| e.to_string())
        .and_then(|code| {
            JitCircuit::new(
                std::sync::Arc::new(code),
                std::sync::Arc::clone(checked),
                std::sync::Arc::new(layout),
            )
            .map_err(|e| e.to_string())
        }) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return Err(1);
        }
    };
    let python = std::env::var("SPINAL_PYTHON").unwrap_or_else(|_| "python3".into());
    let mut cmd = Command::new(&python);
    cmd.arg(script)
        .args(&which)
        .arg("--json")
        .env("SPINAL_BIN", spinal_for_reference());
    let jit_steps = steps.unwrap_or(default_steps).max(1);
    cmd.args(["--steps", &jit_steps.to_string()]);
    // The JIT before the peers (its figure is the median of these and the runs after).
    crate::bench::time_run(&mut jit, jit_steps.min(10_000));
    let mut times: Vec<f64> = (0..3)
        .map(|_| crate::bench::time_run(&mut jit, jit_steps))
        .collect();
    let out = match cmd.output() {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            let _ = writeln!(
                stderr,
                "error: the peer harness failed ({}):\n{}",
                o.status,
                String::from_utf8_lossy(&o.stderr)
            );
            return Err(1);
        }
        Err(e) => {
            let _ = writeln!(
                stderr,
                "error: cannot run `{python}` (set SPINAL_PYTHON to the Python that has numba and jax): {e}"
            );
            return Err(1);
        }
    };
    times.extend((0..3).map(|_| crate::bench::time_run(&mut jit, jit_steps)));
    let jit_run = crate::bench::median_of(times);
    let text = String::from_utf8_lossy(&out.stdout);
    let Some(harness) = text
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
    else {
        let _ = writeln!(stderr, "error: the peer harness printed no JSON:\n{text}");
        return Err(1);
    };
    let steps = harness["steps"].as_u64().unwrap_or(jit_steps);
    Ok(Peers {
        harness,
        steps,
        jit_run,
    })
}

impl Peers {
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "peers": self.harness["peers"],
            "steps": self.steps,
            "ns_per_step_jit_run": self.jit_run,
        })
    }

    pub fn print(&self, script: &Path, stdout: &mut dyn Write) {
        let _ = writeln!(
            stdout,
            "peers ({}, {} steps per run, the median of 5; each its own loop over every step, recording nothing):",
            script.display(),
            self.steps
        );
        let _ = writeln!(
            stdout,
            "  {:<34} {:>10.2} ns/step   (Circuit::run, records every output and checks every step; 6 runs around the peers)",
            "spinal jit run", self.jit_run
        );
        let empty = Vec::new();
        for p in self.harness["peers"].as_array().unwrap_or(&empty) {
            let label = p["peer"].as_str().unwrap_or("?");
            let check = p["check"].as_str().unwrap_or("?");
            match p["ns_per_step"].as_f64() {
                Some(ns) => {
                    let _ = writeln!(
                        stdout,
                        "  {label:<34} {ns:>10.2} ns/step   jit run / peer = {:.3}   output: {check}",
                        self.jit_run / ns
                    );
                }
                None => {
                    let _ = writeln!(stdout, "  {label:<34} {:>18}", "not installed");
                }
            }
        }
    }
}
