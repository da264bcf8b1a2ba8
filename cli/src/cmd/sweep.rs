//! `spinal sweep FILE --set P=A:B:N ... --steps N --metric 'EXPR' ...`: see [`crate::sweep`].
use std::io::Write;
use std::time::Instant;

use spinal_compiler::instance::instantiate;
use spinal_compiler::pipeline::Options;
use spinal_compiler::sources::Loader;

use crate::args::*;
use crate::sweep::{self, Axis, Metric};
use crate::{compile_or_report, usage};

pub fn sweep_cmd(
    a: SweepArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    if a.steps == 0 || a.steps > 100_000_000 {
        return usage(stderr, "`--steps` must be between 1 and 100000000");
    }
    let axes: Vec<Axis> = match a.sets.iter().map(|s| sweep::axis(s)).collect() {
        Ok(x) => x,
        Err(e) => return usage(stderr, &e),
    };
    let metrics: Vec<Metric> = match a.metrics.iter().map(|s| sweep::metric(s)).collect() {
        Ok(x) => x,
        Err(e) => return usage(stderr, &e),
    };
    if metrics.is_empty() {
        return usage(
            stderr,
            "give at least one `--metric`, e.g. `--metric 'period(y)'`",
        );
    }
    let total = sweep::count(&axes);
    if total > 10_000_000 {
        return usage(stderr, &format!("{total} parameter sets: at most 10000000"));
    }
    let n_signals: usize = metrics.iter().map(|m| m.signals.len()).sum();
    let opts = Options {
        circuit: a.circuit.clone(),
        ..Options::default()
    };
    let Some(compiled) = compile_or_report(&a.file, loader, &opts, stderr) else {
        return 1;
    };
    let ir = compiled.checked.ir();
    let (probes, signals) = match sweep::signals(&compiled.checked, &metrics) {
        Ok(x) => x,
        Err(e) => return usage(stderr, &e),
    };
    let param_names: Vec<String> = ir.params.values().map(|p| p.path.clone()).collect();
    let mut params = Vec::new();
    for ax in &axes {
        match param_names.iter().position(|p| *p == ax.name) {
            Some(0) if ax.values.iter().any(|&v| v <= 0.0) => {
                return usage(stderr, "`dt` must be a positive number of seconds");
            }
            Some(i) => params.push(i),
            None => {
                let hint = spinal_compiler::suggest::hint(&ax.name, "parameters", &param_names)
                    .unwrap_or_default();
                return usage(stderr, &format!("no parameter `{}`; {hint}", ax.name));
            }
        }
    }
    let backend = backend_of(a.backend, OptArg::Speed);
    if let Err(e) = instantiate(&compiled.sources, &compiled.checked, &probes, backend) {
        let _ = writeln!(stderr, "error: {e}");
        return 1;
    }
    if a.lanes == 0 || a.lanes > 4096 {
        return usage(stderr, "`--lanes` must be between 1 and 4096");
    }
    // The batched kernel: `lanes` parameter sets per compiled step, when the sweep allows it.
    let lanes = a.lanes.min(total.max(1));
    let batch = if lanes > 1 {
        let prepared = crate::sweep_lanes::prepare(
            &a.file,
            loader,
            &compiled.checked,
            &probes,
            &signals,
            &axes,
            lanes,
        );
        match prepared {
            Ok(b) => Some(b),
            Err(why) => {
                let _ = writeln!(stderr, "note: one instance per kernel: {why}");
                None
            }
        }
    } else {
        None
    };
    let per_kernel = batch.as_ref().map_or(1, |(b, _)| b.lanes);
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 256)
        .min(total.div_ceil(per_kernel).max(1));
    // Each thread keeps every sample of the measured signals of its instances.
    let bytes = (a.steps as f64) * (n_signals as f64) * (threads * per_kernel) as f64 * 8.0;
    if bytes > 4.0 * (1u64 << 30) as f64 {
        return usage(
            stderr,
            &format!(
                "{} steps x {n_signals} signals x {threads} threads x {per_kernel} lanes needs \
                 {:.1} GiB of samples (at most 4): fewer steps, threads or lanes",
                a.steps,
                bytes / (1u64 << 30) as f64
            ),
        );
    }
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let every = (total / 100).max(1);
    let progress = |done: usize| {
        if terminal && (done.is_multiple_of(every) || done >= total || per_kernel > 1) {
            eprint!("\rsweep {done}/{total} instances");
        }
    };
    let start = Instant::now();
    let rows = match &batch {
        Some((b, lane_signals)) => {
            let make =
                || instantiate(&b.compiled.sources, &b.compiled.checked, &b.probes, backend).ok();
            crate::sweep_lanes::run(
                b,
                &make,
                &axes,
                &metrics,
                lane_signals,
                a.steps,
                threads,
                &progress,
            )
        }
        None => {
            let make = || instantiate(&compiled.sources, &compiled.checked, &probes, backend).ok();
            sweep::run(
                &make, &axes, &params, &metrics, &signals, a.steps, threads, &progress,
            )
        }
    };
    let wall = start.elapsed().as_secs_f64();
    if terminal {
        eprintln!();
    }
    let mut csv = String::new();
    let header = ["instance".to_string()]
        .into_iter()
        .chain(axes.iter().map(|x| x.name.clone()))
        .chain(metrics.iter().map(|m| m.text.replace(',', ";")));
    spinal_runtime::csv::push_line(&mut csv, header);
    let mut failed = vec![0usize; metrics.len()];
    let mut first_failure: Vec<Option<String>> = vec![None; metrics.len()];
    for (k, row) in rows.iter().enumerate() {
        let mut fields = vec![k.to_string()];
        fields.extend(sweep::point(&axes, k).iter().map(|v| format!("{v:?}")));
        for (j, r) in row.iter().enumerate() {
            match r {
                Ok(v) => fields.push(format!("{v:?}")),
                Err(e) => {
                    failed[j] += 1;
                    first_failure[j].get_or_insert_with(|| format!("instance {k}: {e}"));
                    fields.push(String::new());
                }
            }
        }
        spinal_runtime::csv::push_line(&mut csv, fields);
    }
    let written = match &a.out {
        Some(p) => {
            std::fs::write(p, &csv).map_err(|e| format!("cannot write `{}`: {e}", p.display()))
        }
        None => stdout.write_all(csv.as_bytes()).map_err(|e| e.to_string()),
    };
    if let Err(e) = written {
        let _ = writeln!(stderr, "error: {e}");
        return 1;
    }
    let steps_total = total as f64 * a.steps as f64;
    let _ = writeln!(
        stderr,
        "{total} instances x {} steps in {wall:.3} s on {threads} thread{}, {per_kernel} lane{} per kernel ({:.3e} steps/s, {:.1} ns/step per thread)",
        a.steps,
        if threads == 1 { "" } else { "s" },
        if per_kernel == 1 { "" } else { "s" },
        steps_total / wall.max(1e-9),
        wall * threads as f64 * 1e9 / steps_total.max(1.0)
    );
    for (j, m) in metrics.iter().enumerate() {
        if failed[j] > 0 {
            let _ = writeln!(
                stderr,
                "note: `{}` could not be measured in {} of {total} instances (empty fields), e.g. {}",
                m.text,
                failed[j],
                first_failure[j].as_deref().unwrap_or("")
            );
        }
    }
    0
}
