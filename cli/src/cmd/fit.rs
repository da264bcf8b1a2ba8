//! `spinal fit GEOMETRY [--out DIR] [--prefix P]`: reads a leg geometry file, fits one 2–8–3
//! network per leg (`spinal_fit`), prints the errors and writes the weight files.
use std::io::Write;

use spinal_fit::{FitOptions, Geometry, csv};

use crate::args::FitArgs;
use crate::usage;

pub fn fit_cmd(a: FitArgs, stdout: &mut dyn Write, stderr: &mut dyn Write) -> i32 {
    if a.samples < 8 || a.samples > 10_000 {
        return usage(stderr, "`--samples` must be between 8 and 10000");
    }
    if a.starts == 0 || a.starts > 1000 || a.iterations == 0 || a.iterations > 100_000 {
        return usage(
            stderr,
            "`--starts` must be 1..1000 and `--iterations` 1..100000",
        );
    }
    if a.prefix.is_empty() || a.prefix.contains(['/', '\\']) {
        return usage(stderr, "`--prefix` must be a plain file name prefix");
    }
    let shown = a.geometry.display();
    let text = match std::fs::read_to_string(&a.geometry) {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(stderr, "error: cannot read {shown}: {e}");
            return 1;
        }
    };
    let geometry = match Geometry::parse(&text) {
        Ok(g) => g,
        Err(e) => {
            let _ = writeln!(stderr, "error: {shown}: {e}");
            return 1;
        }
    };
    let opt = FitOptions {
        samples: a.samples,
        starts: a.starts,
        iterations: a.iterations,
        ..FitOptions::default()
    };
    let fits = match spinal_fit::fit_all(&geometry, &opt) {
        Ok(f) => f,
        Err(e) => {
            let _ = writeln!(stderr, "error: {shown}: {e}");
            return 1;
        }
    };
    let _ = writeln!(
        stdout,
        "leg     rms (rad)   max (rad)   max coxa / femur / tibia (rad)"
    );
    for f in &fits {
        let r = &f.report;
        let _ = writeln!(
            stdout,
            "{:<7} {:<11.2e} {:<11.2e} {:.2e} / {:.2e} / {:.2e}",
            f.name,
            r.rms_rad,
            r.max_rad,
            r.max_per_joint_rad[0],
            r.max_per_joint_rad[1],
            r.max_per_joint_rad[2]
        );
    }
    let Some(dir) = a.out else {
        return 0;
    };
    let header = format!(
        "written by `spinal fit {} --prefix {}` ({} samples per cycle, {} starts, {} iterations); do not edit",
        file_name(&a.geometry),
        a.prefix,
        a.samples,
        a.starts,
        a.iterations
    );
    for (name, body) in csv::weight_files(&a.prefix, &geometry, &fits, &header) {
        let path = dir.join(&name);
        if let Err(e) = std::fs::write(&path, body) {
            let _ = writeln!(stderr, "error: cannot write {}: {e}", path.display());
            return 1;
        }
        let _ = writeln!(stdout, "wrote {}", path.display());
    }
    0
}

fn file_name(p: &std::path::Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}
