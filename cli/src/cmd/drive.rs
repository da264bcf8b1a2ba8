//! `spinal drive CIRCUIT --binding FILE.toml`: run a circuit on a robot through the runner.
use std::io::Write;
use std::path::Path;

use spinal_compiler::layout::Layout;
use spinal_compiler::pipeline::{Compiled, Options};
use spinal_compiler::sources::Loader;

use crate::args::*;
use crate::{compile_or_report, usage};

pub fn drive_cmd(
    a: DriveArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    if !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= 100_000.0) {
        return usage(stderr, "`--rate` must be between 0 and 100000 Hz");
    }
    if !(a.duration.is_finite() && a.duration > 0.0) {
        return usage(stderr, "`--duration` must be a positive number of seconds");
    }
    if !(a.soft_start.is_finite() && a.soft_start >= 0.0) {
        return usage(
            stderr,
            "`--soft-start` must be a finite number of seconds >= 0",
        );
    }
    let Ok(wall) = std::time::Duration::try_from_secs_f64(a.duration) else {
        return usage(stderr, "`--duration` is too large");
    };
    let Some((compiled, manifest)) = load_drive(&a.circuit, &a.binding, loader, stderr) else {
        return 1;
    };
    let schema = {
        let layout = Layout::new(&compiled.checked, &[]);
        spinal_runtime::schema_hash(&layout.inputs, &layout.outputs)
    };
    let mut hw = match crate::drive::backend(&manifest, schema) {
        Ok(h) => h,
        Err(e) => {
            let _ = writeln!(stderr, "error: {}: {e}", a.binding.display());
            return 1;
        }
    };
    let backend = backend_of(a.backend, OptArg::Speed);
    let Some(circuit) = crate::instantiate_or_report(&compiled, backend, stderr) else {
        return 1;
    };
    let swaps = match crate::reload::parse_swaps(&a.reload.swap_to) {
        Ok(s) => s,
        Err(e) => return crate::usage(stderr, &e),
    };
    // Hot reload: the runner drives a `Reloadable`, the session swaps in new instances.
    let reloading = a.reload.watch || !swaps.is_empty();
    let (mut reloadable, mut session, mut plain) = if reloading {
        let (r, w) = crate::reload::Watcher::new(a.circuit.clone(), circuit, backend, Vec::new());
        (
            Some(r),
            Some(crate::reload::Session::new(w, swaps, a.reload.watch)),
            None,
        )
    } else {
        (None, None, Some(circuit))
    };
    // Lockstep: simulated time, i.e. a number of ticks; real time: the wall clock.
    let cfg = spinal_runtime::run::RunConfig {
        rate_hz: a.rate,
        max_ticks: a
            .lockstep
            .then(|| (a.duration * a.rate).round().max(1.0) as u64),
        max_wall: (!a.lockstep).then_some(wall),
        lockstep: a.lockstep,
        soft_start_s: a.soft_start,
        ..Default::default()
    };
    let Ok(mut file) = crate::record_file(a.record.as_deref(), stderr) else {
        return 1;
    };
    let entries = crate::drive::entries(&manifest);
    let mut record = file.as_mut().map(|f| crate::record::Record::new(f));
    let running: &mut dyn spinal_runtime::Circuit = match (reloadable.as_mut(), plain.as_mut()) {
        (Some(r), _) => r,
        (None, Some(c)) => c.as_mut(),
        (None, None) => unreachable!("one of the two is set"),
    };
    let mut hook = |tick: u64| {
        if let Some(s) = session.as_mut() {
            s.after_tick(tick, loader);
        }
    };
    let on_tick: Option<&mut dyn FnMut(u64)> = if reloading { Some(&mut hook) } else { None };
    // Outputs the binding leaves out are recorded, never sent (as `spinal sim` does).
    let monitors = spinal_runtime::monitored::unbound_outputs(running.outputs(), &entries);
    let (mut monitored, extra) = spinal_runtime::monitored::Monitored::new(hw.as_mut(), &monitors);
    let entries: Vec<_> = entries.into_iter().chain(extra).collect();
    if !monitors.is_empty() {
        let _ = writeln!(
            stderr,
            "warning: not bound, so recorded only (sent to no actuator): {}",
            monitors.join(", ")
        );
    }
    let result = crate::drive::drive_with(
        running,
        &mut monitored,
        &entries,
        cfg,
        record.as_mut(),
        stderr,
        on_tick,
    );
    let ticks = result.as_ref().ok().map(|r| r.ticks);
    crate::reload::Session::print_log(session.as_ref(), ticks, stdout);
    let finished = record.map(crate::record::Record::finish);
    let recorded = crate::record_closed(finished, file.as_ref(), a.record.as_deref());
    match result {
        Ok(report) => {
            let _ = write!(stdout, "{report}");
            if !monitors.is_empty() {
                let _ = writeln!(
                    stdout,
                    "monitored    {} (not bound: recorded only)",
                    monitors.join(", ")
                );
            }
            let code = match (&report.fault, report.stopped) {
                (Some(_), _) => 1,
                // Like a shell: 128 + SIGINT.
                (None, Some(_)) => 130,
                (None, None) => 0,
            };
            crate::record_outcome(recorded, code, stderr)
        }
        Err(spinal_runtime::run::StartError::Binding(errors)) => {
            let _ = writeln!(
                stderr,
                "error: the binding `{}` does not fit the circuit; nothing was started:",
                a.binding.display()
            );
            for e in errors {
                let _ = writeln!(stderr, "  - {e}");
            }
            1
        }
        Err(e) => {
            let _ = writeln!(
                stderr,
                "error: `{}`: the backend did not start: {e}",
                a.binding.display()
            );
            1
        }
    }
}

/// The circuit and the binding manifest of `drive` and `fake-robot` (errors already printed).
pub(crate) fn load_drive(
    circuit: &Path,
    binding: &Path,
    loader: &mut dyn Loader,
    stderr: &mut dyn Write,
) -> Option<(Compiled, crate::drive::Manifest)> {
    let compiled = compile_or_report(circuit, loader, &Options::default(), stderr)?;
    match crate::drive::read_manifest(binding) {
        Ok(m) => Some((compiled, m)),
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            None
        }
    }
}
