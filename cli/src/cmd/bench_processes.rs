//! `spinal bench --processes N`: the benchmark run in N fresh processes of this executable, one
//! after another, reported as the median and the worst of them. One process's figures depend on
//! where its allocator and loader put code and buffers; the best run of one process says
//! nothing about the next (issue 35 item 0).
use std::io::Write;
use std::process::Command;

use crate::args::{BenchArgs, OptArg};

/// The figures reported: (label, JSON key). The worst is the largest value: every figure is a
/// time or a ratio of a time to a baseline.
const ROWS: &[(&str, &str)] = &[
    ("jit", "ns_per_step_jit"),
    ("jit in place", "ns_per_step_jit_in_place"),
    ("jit run (many steps per call)", "ns_per_step_jit_run"),
    ("jit spec.", "ns_per_step_jit_specialized"),
    ("jit spec. in place", "ns_per_step_jit_specialized_in_place"),
    ("interpreter", "ns_per_step_interp"),
    ("native host", "ns_per_step_native_host"),
    ("native sse2", "ns_per_step_native_host_sse2"),
    ("jit / native host", "ratio_jit_native_host"),
    (
        "jit in place / native host",
        "ratio_jit_in_place_native_host",
    ),
    (
        "jit spec. in place / native host",
        "ratio_jit_specialized_in_place_native_host",
    ),
    ("jit / native sse2", "ratio_jit_native_host_sse2"),
    ("jit run / jit in place", "ratio_jit_run_jit_in_place"),
    ("jit run / native host", "ratio_jit_run_native_host"),
];

/// Runs the benchmark of `a` in `a.processes` child processes and prints their median and
/// worst figures.
pub fn bench_processes(a: &BenchArgs, stdout: &mut dyn Write, stderr: &mut dyn Write) -> i32 {
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            let _ = writeln!(
                stderr,
                "error: cannot find this executable to run it again: {e}"
            );
            return 1;
        }
    };
    use std::io::IsTerminal;
    // A progress line on a terminal only: a log or a pipe gets the results alone.
    let progress = !a.json && std::io::stderr().is_terminal();
    let mut runs: Vec<serde_json::Value> = Vec::new();
    for k in 0..a.processes {
        let mut cmd = Command::new(&exe);
        cmd.arg("bench")
            .arg(&a.file)
            .args(["--json", "--processes", "1", "--runs"])
            .arg(a.runs.to_string())
            .args([
                "--opt-level",
                match a.opt_level {
                    OptArg::None => "none",
                    OptArg::Speed => "speed",
                    OptArg::SpeedAndSize => "speed-and-size",
                },
            ]);
        if let Some(s) = a.steps {
            cmd.args(["--steps", &s.to_string()]);
        }
        let out = match cmd.output() {
            Ok(o) => o,
            Err(e) => {
                let _ = writeln!(stderr, "error: cannot run `{}`: {e}", exe.display());
                return 1;
            }
        };
        let text = String::from_utf8_lossy(&out.stdout);
        let parsed = text
            .lines()
            .rev()
            .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok());
        match parsed {
            Some(v) if out.status.success() => runs.push(v),
            _ => {
                let _ = writeln!(
                    stderr,
                    "error: process {} of the benchmark failed ({}):\n{}{}",
                    k + 1,
                    out.status,
                    text,
                    String::from_utf8_lossy(&out.stderr)
                );
                return 1;
            }
        }
        if progress {
            let _ = write!(stderr, "\rbench: process {}/{}", k + 1, a.processes);
            let _ = stderr.flush();
        }
    }
    if progress {
        let _ = writeln!(stderr);
    }
    let stats = |key: &str| -> Option<(f64, f64)> {
        let v: Vec<f64> = runs.iter().filter_map(|r| r[key].as_f64()).collect();
        if v.len() != runs.len() || v.is_empty() {
            return None;
        }
        let worst = v.iter().copied().max_by(f64::total_cmp)?;
        Some((crate::bench::median_of(v), worst))
    };
    let first = &runs[0];
    if a.json {
        let mut obj = serde_json::json!({
            "circuit": first["circuit"],
            "processes": a.processes,
            "runs": a.runs,
            "steps": first["steps"],
            "native_host_isa": first["native_host_isa"],
        });
        for (_, key) in ROWS {
            if let Some((m, w)) = stats(key) {
                obj[*key] = serde_json::json!({ "median": m, "worst": w });
            }
        }
        let _ = writeln!(stdout, "{obj}");
        return 0;
    }
    let _ = writeln!(
        stdout,
        "circuit {}: {} processes, each the median of {} rounds of {} steps per backend (a ratio is taken within its round); median and worst over the processes",
        first["circuit"].as_str().unwrap_or("?"),
        a.processes,
        a.runs,
        first["steps"]
    );
    if let Some(isa) = first["native_host_isa"].as_str() {
        let _ = writeln!(stdout, "host baseline ISA: {isa}");
    }
    for (label, key) in ROWS {
        if let Some((m, w)) = stats(key) {
            let unit = if key.starts_with("ns_") {
                " ns/step"
            } else {
                ""
            };
            let _ = writeln!(
                stdout,
                "  {label:<34} median {m:>10.3}{unit}   worst {w:>10.3}{unit}"
            );
        }
    }
    0
}
