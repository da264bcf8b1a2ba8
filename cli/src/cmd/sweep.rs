//! `spinal sweep FILE --set P=A:B:N ... --steps N --metric 'EXPR' ...`: see [`crate::sweep`].
use std::io::Write;
use std::time::Instant;

use spinal_compiler::pipeline::Options;
use spinal_compiler::sources::Loader;

use crate::args::*;
use crate::sweep::{self, Axis, Metric};
use crate::sweep_engine::{self, Refused, Request};
use crate::{compile_or_report, usage};

pub fn sweep_cmd(
    a: SweepArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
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
    let opts = Options {
        circuit: a.circuit.clone(),
        ..Options::default()
    };
    let Some(compiled) = compile_or_report(&a.file, loader, &opts, stderr) else {
        return 1;
    };
    let req = Request {
        compiled: &compiled,
        root: &a.file,
        axes: &axes,
        metrics: &metrics,
        steps: a.steps,
        threads: a.threads,
        lanes: a.lanes,
        backend: backend_of(a.backend, OptArg::Speed),
    };
    let plan = match sweep_engine::plan(&req, loader) {
        Ok(p) => p,
        Err(Refused::Instance(e)) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
        Err(e) => return usage(stderr, &e.to_string()),
    };
    if let Some(note) = &plan.note {
        let _ = writeln!(stderr, "note: {note}");
    }
    let (total, threads, per_kernel) = (plan.total, plan.threads, plan.per_kernel);
    // The progress line rewrites itself with `\r`: only on a terminal. It is written here, on
    // the thread that holds stderr, never by the workers.
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut progress = |done: usize| {
        if terminal {
            let _ = write!(stderr, "\rsweep {done}/{total} instances");
            let _ = stderr.flush();
        }
        std::ops::ControlFlow::Continue(())
    };
    let start = Instant::now();
    let rows = match sweep_engine::run(&req, &plan, &mut progress) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let wall = start.elapsed().as_secs_f64();
    if terminal {
        let _ = writeln!(stderr);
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
