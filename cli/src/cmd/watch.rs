//! `spinal run --watch`: run, then run again each time the circuit's file or a file it imports
//! changes on disk (the standard library is inside the binary and never changes), until Ctrl-C.
//! Each run is a complete one: its trace rewritten, or its diagnostics printed and the last
//! trace left as it was.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, SystemTime};

use spinal_compiler::sources::Loader;

/// How often the files are looked at.
const POLL: Duration = Duration::from_millis(200);

/// The files on disk the circuit at `root` reads: itself and its imports, as far as they
/// parse (a file that does not parse yet is still watched).
fn watched_files(root: &Path, loader: &mut dyn Loader) -> Vec<PathBuf> {
    let (sources, _, _) = spinal_compiler::pipeline::parse_all(root, loader);
    let mut files: Vec<PathBuf> = sources
        .files
        .iter()
        .map(|f| f.path.clone())
        .filter(|p| crate::std_lib::under_std(p).is_none())
        .collect();
    if files.is_empty() {
        files.push(root.to_path_buf());
    }
    files
}

fn stamps(files: &[PathBuf]) -> Vec<Option<(SystemTime, u64)>> {
    files
        .iter()
        .map(|f| {
            std::fs::metadata(f)
                .ok()
                .and_then(|m| Some((m.modified().ok()?, m.len())))
        })
        .collect()
}

/// Runs `once` now and after every change, until Ctrl-C (exit code 130, as a drive stopped
/// that way). A Ctrl-C during a run ends the watch when that run is done (a run is never cut
/// short: its trace is complete).
pub fn watch(
    root: &Path,
    loader: &mut dyn Loader,
    stderr: &mut dyn Write,
    mut once: impl FnMut(&mut dyn Loader, &mut dyn Write) -> i32,
) -> i32 {
    let signals = crate::drive::signal_count();
    let baseline = signals.load(Ordering::SeqCst);
    let mut runs = 0u64;
    loop {
        let files = watched_files(root, loader);
        let before = stamps(&files);
        runs += 1;
        let code = once(loader, stderr);
        let outcome = if code == 0 { "done" } else { "failed" };
        let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
        let _ = writeln!(
            stderr,
            "watch: run {runs} {outcome}; watching {} (Ctrl-C stops)",
            names.join(", ")
        );
        let _ = stderr.flush();
        loop {
            std::thread::sleep(POLL);
            if signals.load(Ordering::SeqCst) != baseline {
                let plural = if runs == 1 { "" } else { "s" };
                let _ = writeln!(stderr, "watch: stopped after {runs} run{plural}");
                return 130;
            }
            let now = stamps(&files);
            if let Some(k) = (0..files.len()).find(|&k| now[k] != before[k]) {
                let _ = writeln!(
                    stderr,
                    "watch: {} changed; running again",
                    files[k].display()
                );
                break;
            }
        }
    }
}
