//! `spinal bench FILE`: stage timings and step speed of both backends against the hand-written
//! baselines of `crate::bench`.
use std::io::Write;

use spinal_compiler::codegen::JitOptions;
use spinal_compiler::layout::Layout;
use spinal_compiler::pipeline::Options;
use spinal_compiler::sources::Loader;

use crate::args::*;
use crate::compile_or_report;

pub fn bench_cmd(
    a: BenchArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    if let Some(script) = &a.peers
        && let Err(code) = super::bench_peers::missing_harness(script, stderr)
    {
        return code;
    }
    // With `--json --peers`, the benchmark's object gets a "peers" member: one object.
    let mut own: Vec<u8> = Vec::new();
    let out: &mut dyn Write = if a.json && a.peers.is_some() {
        &mut own
    } else {
        &mut *stdout
    };
    let code = if a.processes > 1 {
        super::bench_processes::bench_processes(&a, out, stderr)
    } else {
        bench_one(&a, loader, out, stderr)
    };
    let Some(script) = a.peers.as_ref().filter(|_| code == 0) else {
        let _ = stdout.write_all(&own);
        return code;
    };
    let Some(compiled) = compile_or_report(&a.file, loader, &Options::default(), stderr) else {
        return 1;
    };
    let opts = jit_options(a.opt_level);
    match super::bench_peers::peers(script, &compiled.checked, &opts, a.steps, stderr) {
        Err(code) => code,
        Ok(p) if a.json => {
            let mut obj: serde_json::Value = String::from_utf8_lossy(&own)
                .lines()
                .rev()
                .find_map(|l| serde_json::from_str(l).ok())
                .unwrap_or_else(|| serde_json::json!({}));
            obj["peers"] = p.json();
            let _ = writeln!(stdout, "{obj}");
            0
        }
        Ok(p) => {
            p.print(script, stdout);
            0
        }
    }
}

/// The benchmark in this process.
fn bench_one(
    a: &BenchArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    use crate::bench::{Baseline, median_of, time_circuit};
    let t0 = std::time::Instant::now();
    let Some(compiled) = compile_or_report(&a.file, loader, &Options::default(), stderr) else {
        return 1;
    };
    let front_s = t0.elapsed().as_secs_f64();
    let checked = &compiled.checked;
    let ir = checked.ir();
    let opts = jit_options(a.opt_level);
    let layout = Layout::new(checked, &[]);
    let build = |opts: &JitOptions| {
        spinal_compiler::codegen::compile(checked, &layout, opts).map(std::sync::Arc::new)
    };
    let spec_opts = JitOptions {
        specialize: true,
        ..opts
    };
    // The default code (timed from the start: source to callable), then the specialised one.
    let both = build(&opts).and_then(|code| {
        let total_s = t0.elapsed().as_secs_f64();
        let t_spec = std::time::Instant::now();
        let spec = build(&spec_opts)?;
        Ok((code, total_s, spec, t_spec.elapsed().as_secs_f64()))
    });
    let (code, total_s, spec_code, spec_compile_s) = match both {
        Ok(x) => x,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let times = code.times;
    let baseline = Baseline::for_circuit(&ir.name, ir.states.len());
    let steps = a
        .steps
        .unwrap_or_else(|| baseline.map_or(100_000, Baseline::default_steps))
        .max(1);
    let interp_steps = (steps / 10).max(1);
    let instance = |code: std::sync::Arc<spinal_compiler::codegen::JitCode>| {
        spinal_compiler::codegen::JitCircuit::new(
            code,
            std::sync::Arc::clone(checked),
            std::sync::Arc::new(layout.clone()),
        )
    };
    let (mut jit, mut spec) =
        match instance(code.clone()).and_then(|j| Ok((j, instance(spec_code)?))) {
            Ok(x) => x,
            Err(e) => {
                let _ = writeln!(stderr, "error: {e}");
                return 1;
            }
        };
    let mut interp = spinal_compiler::interp::Interp::new(std::sync::Arc::new(
        spinal_compiler::interp::Program::new(checked.clone(), layout),
    ));
    // Warm up each backend once, then time them in rounds: each round times every backend
    // once, back to back, and a ratio is taken within its round. On a shared machine the speed
    // of the host changes over seconds (docs/performance.md, "Stable figures"): a figure timed
    // minutes after its baseline compares two machine states, one timed beside it does not.
    time_circuit(&mut jit, steps.min(10_000));
    time_circuit(&mut spec, steps.min(10_000));
    time_circuit(&mut interp, interp_steps.min(1_000));
    if let Some(b) = baseline {
        b.time(steps.min(10_000));
        crate::bench_host::time(b, steps.min(10_000));
        crate::bench_host::time_sse2(b, steps.min(10_000));
    }
    let host_isa = baseline.map(|b| crate::bench_host::time(b, 1).1);
    let rounds: Vec<Round> = (0..a.runs.max(1))
        .map(|_| Round {
            jit: time_circuit(&mut jit, steps),
            jit_raw: crate::bench::time_jit_in_place(&mut jit, steps),
            jit_run: crate::bench::time_run(&mut jit, steps),
            spec: time_circuit(&mut spec, steps),
            spec_raw: crate::bench::time_jit_in_place(&mut spec, steps),
            native: baseline.map(|b| b.time(steps)),
            host: baseline.map(|b| crate::bench_host::time(b, steps).0),
            sse2: baseline.map(|b| crate::bench_host::time_sse2(b, steps)),
            // Last: its long run is not between two figures a ratio compares.
            interp: time_circuit(&mut interp, interp_steps),
        })
        .collect();
    let med = |f: &dyn Fn(&Round) -> f64| median_of(rounds.iter().map(f).collect());
    let ratio = |f: &dyn Fn(&Round) -> Option<f64>| -> Option<f64> {
        let v: Option<Vec<f64>> = rounds.iter().map(f).collect();
        v.map(median_of)
    };
    let (ns_jit, ns_jit_raw) = (med(&|r| r.jit), med(&|r| r.jit_raw));
    let ns_jit_run = med(&|r| r.jit_run);
    let r_run_raw = ratio(&|r| Some(r.jit_run / r.jit_raw));
    let r_run_host = ratio(&|r| r.host.map(|h| r.jit_run / h));
    let (ns_spec, ns_spec_raw) = (med(&|r| r.spec), med(&|r| r.spec_raw));
    let ns_interp = med(&|r| r.interp);
    let ns_native = baseline.map(|_| med(&|r| r.native.unwrap_or(f64::NAN)));
    let host = host_isa.map(|isa| (med(&|r| r.host.unwrap_or(f64::NAN)), isa));
    let sse2 = baseline.map(|_| med(&|r| r.sse2.unwrap_or(f64::NAN)));
    // Ratios within rounds, then their median.
    let r_native = ratio(&|r| r.native.map(|n| r.jit / n));
    let r_raw_native = ratio(&|r| r.native.map(|n| r.jit_raw / n));
    let r_host = ratio(&|r| r.host.map(|h| r.jit / h));
    let r_raw_host = ratio(&|r| r.host.map(|h| r.jit_raw / h));
    let r_spec_host = ratio(&|r| r.host.map(|h| r.spec / h));
    let r_spec_raw_host = ratio(&|r| r.host.map(|h| r.spec_raw / h));
    let r_sse2 = ratio(&|r| r.sse2.map(|h| r.jit / h));
    let r_spec_sse2 = ratio(&|r| r.sse2.map(|h| r.spec / h));
    let r_spec_raw_sse2 = ratio(&|r| r.sse2.map(|h| r.spec_raw / h));
    let r_raw_sse2 = ratio(&|r| r.sse2.map(|h| r.jit_raw / h));
    let ms = |s: f64| s * 1e3;
    if a.json {
        let mut obj = serde_json::json!({
            "circuit": ir.name,
            "steps": steps,
            "runs": a.runs,
            "opt_level": format!("{:?}", code.opts.opt_level).to_lowercase(),
            "ns_per_step_jit": ns_jit,
            "ns_per_step_jit_in_place": ns_jit_raw,
            "ns_per_step_jit_run": ns_jit_run,
            "ratio_jit_run_jit_in_place": r_run_raw,
            "ns_per_step_jit_specialized": ns_spec,
            "ns_per_step_jit_specialized_in_place": ns_spec_raw,
            "specialized_compile_ms": ms(spec_compile_s),
            "ns_per_step_interp": ns_interp,
            "ratio_interp_jit": ns_interp / ns_jit,
            "clif_insts": times.n_clif_insts,
            "ir_bytes": ir.heap_bytes(),
            "ir_exprs": ir.exprs.len(),
            "compile_ms": {
                "parse": ms(compiled.times.parse_s),
                "lower": ms(compiled.times.lower_s),
                "check": ms(compiled.times.check_s),
                "codegen_plan": ms(times.plan_s),
                "codegen_ir": ms(times.build_ir_s),
                "cranelift": ms(times.cranelift_s),
                "source_to_callable": ms(total_s),
            },
        });
        if let Some(n) = ns_native {
            obj["ns_per_step_native"] = serde_json::json!(n);
            obj["ratio_jit_native"] = serde_json::json!(r_native);
            obj["ratio_jit_in_place_native"] = serde_json::json!(r_raw_native);
        }
        if let Some((n, isa)) = host {
            obj["ns_per_step_native_host"] = serde_json::json!(n);
            obj["native_host_isa"] = serde_json::json!(isa);
            obj["ratio_jit_native_host"] = serde_json::json!(r_host);
            obj["ratio_jit_in_place_native_host"] = serde_json::json!(r_raw_host);
            obj["ratio_jit_run_native_host"] = serde_json::json!(r_run_host);
            obj["ratio_jit_specialized_native_host"] = serde_json::json!(r_spec_host);
            obj["ratio_jit_specialized_in_place_native_host"] = serde_json::json!(r_spec_raw_host);
        }
        if let Some(n) = sse2 {
            obj["ns_per_step_native_host_sse2"] = serde_json::json!(n);
            obj["ratio_jit_native_host_sse2"] = serde_json::json!(r_sse2);
            obj["ratio_jit_in_place_native_host_sse2"] = serde_json::json!(r_raw_sse2);
            obj["ratio_jit_specialized_native_host_sse2"] = serde_json::json!(r_spec_sse2);
            obj["ratio_jit_specialized_in_place_native_host_sse2"] =
                serde_json::json!(r_spec_raw_sse2);
        }
        let _ = writeln!(stdout, "{obj}");
        return 0;
    }
    let _ = writeln!(
        stdout,
        "circuit {} ({}): {} states, {} CLIF instructions, opt level {:?}",
        ir.name,
        a.file.display(),
        ir.states.len(),
        times.n_clif_insts,
        code.opts.opt_level
    );
    let ir_bytes = ir.heap_bytes();
    let instances: u64 = ir.arrays.iter().map(|x| u64::from(x.n)).sum();
    let per_instance = (ir_bytes as u64)
        .checked_div(instances)
        .map(|b| format!(", {b} bytes per node-array instance"))
        .unwrap_or_default();
    let _ = writeln!(
        stdout,
        "IR: {ir_bytes} bytes ({} expressions){per_instance}",
        ir.exprs.len()
    );
    let _ = writeln!(
        stdout,
        "source to callable: {:.2} ms (parse {:.2}, lower {:.2}, check {:.2}, codegen plan {:.2}, codegen IR {:.2}, Cranelift {:.2}; front end total {:.2})",
        ms(total_s),
        ms(compiled.times.parse_s),
        ms(compiled.times.lower_s),
        ms(compiled.times.check_s),
        ms(times.plan_s),
        ms(times.build_ir_s),
        ms(times.cranelift_s),
        ms(front_s)
    );
    let _ = writeln!(
        stdout,
        "stepping, median of {} rounds, each timing every backend once ({steps} steps JIT/native, {interp_steps} interpreter); ratios within a round:",
        a.runs
    );
    let _ = writeln!(
        stdout,
        "  jit          {ns_jit:>12.2} ns/step   (through the Circuit trait object)"
    );
    let _ = writeln!(
        stdout,
        "  jit in place {ns_jit_raw:>12.2} ns/step   (step_in_place on the instance's own buffers)"
    );
    let _ = writeln!(
        stdout,
        "  jit run      {ns_jit_run:>12.2} ns/step   (Circuit::run: a block of steps per call, every output recorded, every step checked; {:.3}x in place)",
        r_run_raw.unwrap_or(f64::NAN)
    );
    let _ = writeln!(
        stdout,
        "  jit spec.    {ns_spec:>12.2} ns/step   (specialised: parameters folded in as constants; in place {ns_spec_raw:.2}; compiled in {:.2} ms)",
        ms(spec_compile_s)
    );
    let _ = writeln!(
        stdout,
        "  interpreter  {ns_interp:>12.2} ns/step   ({:.1}x the JIT)",
        ns_interp / ns_jit
    );
    match ns_native {
        Some(n) => {
            let _ = writeln!(
                stdout,
                "  native Rust  {n:>12.2} ns/step   jit/native = {:.3}   (portable x86-64, the old baseline)",
                r_native.unwrap_or(f64::NAN)
            );
            if let Some((h, isa)) = host {
                let _ = writeln!(
                    stdout,
                    "  native host  {h:>12.2} ns/step   jit/native = {:.3}, in place {:.3}   (host CPU: {isa}, constants folded, ring edges peeled)",
                    r_host.unwrap_or(f64::NAN),
                    r_raw_host.unwrap_or(f64::NAN)
                );
                let _ = writeln!(
                    stdout,
                    "                                        jit spec./native = {:.3}, in place {:.3}",
                    r_spec_host.unwrap_or(f64::NAN),
                    r_spec_raw_host.unwrap_or(f64::NAN)
                );
            }
            if let Some(h) = sse2 {
                let _ = writeln!(
                    stdout,
                    "  native sse2  {h:>12.2} ns/step   jit/native = {:.3}, in place {:.3}; jit spec./native = {:.3}, in place {:.3}   (the same hand-written code for 128-bit SSE2, Cranelift's vector width)",
                    r_sse2.unwrap_or(f64::NAN),
                    r_raw_sse2.unwrap_or(f64::NAN),
                    r_spec_sse2.unwrap_or(f64::NAN),
                    r_spec_raw_sse2.unwrap_or(f64::NAN)
                );
            }
        }
        None => {
            let _ = writeln!(stdout, "  (no hand-written baseline for this circuit)");
        }
    }
    0
}

/// One round of the benchmark: every backend timed once, back to back (ns/step).
struct Round {
    jit: f64,
    jit_raw: f64,
    jit_run: f64,
    spec: f64,
    spec_raw: f64,
    interp: f64,
    native: Option<f64>,
    host: Option<f64>,
    sse2: Option<f64>,
}
