//! `spinal plot SOURCE -o FILE.svg|png [--columns ...] [--xy a,b] [--gait]`: see `crate::plot`.
use std::io::Write;

use spinal_compiler::instance::Backend;
use spinal_compiler::pipeline::Options;
use spinal_compiler::sources::Loader;
use spinal_compiler::trace::{self, InputPlan};

use crate::args::PlotArgs;
use crate::plot::{self, Picture, Table};
use crate::{compile_or_report, instantiate_or_report, usage};

pub fn plot_cmd(
    a: PlotArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let ext = a
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let png = match ext.as_deref() {
        Some("png") => true,
        Some("svg") => false,
        _ => return usage(stderr, "`-o` must name a .svg or a .png file"),
    };
    // A trials table (`spinal trials --out`): its map.
    if a.source.extension().is_some_and(|e| e == "csv")
        && let Ok(text) = std::fs::read_to_string(&a.source)
        && let Some(parsed) = crate::plot_trials::Trials::parse(&text)
    {
        return plot_trials(&a, parsed, png, stdout, stderr);
    }
    let table = match read_source(&a, loader, stderr) {
        Some(t) => t,
        None => return 1,
    };
    let what = if let Some(xy) = &a.xy {
        match xy.split_once(',') {
            Some((x, y)) => Picture::PhasePortrait {
                x: x.trim().into(),
                y: y.trim().into(),
            },
            None => return usage(stderr, "`--xy` takes two columns: `--xy x,y`"),
        }
    } else if a.gait {
        Picture::Gait
    } else if let Some(c) = &a.columns {
        Picture::Series(
            c.split(';')
                .map(|p| p.split(',').map(|n| n.trim().to_string()).collect())
                .collect(),
        )
    } else {
        Picture::Series(plot::default_panels(&table))
    };
    if let Picture::Series(p) = &what {
        if p.is_empty() {
            return usage(
                stderr,
                "nothing to plot: the trace has no columns besides time",
            );
        }
        for n in p.iter().flatten() {
            if let Err(e) = table.col(n) {
                return usage(stderr, &e);
            }
        }
    }
    let written = if png {
        plot::png(&table, &what, &a.out)
    } else {
        plot::svg(&table, &what).and_then(|s| std::fs::write(&a.out, s).map_err(|e| e.to_string()))
    };
    match written {
        Ok(()) => {
            let _ = writeln!(stdout, "wrote {}", a.out.display());
            0
        }
        Err(e) => {
            let _ = writeln!(stderr, "error: {}: {e}", a.out.display());
            1
        }
    }
}

fn read_source(a: &PlotArgs, loader: &mut dyn Loader, stderr: &mut dyn Write) -> Option<Table> {
    let is_circuit = a.source.extension().is_some_and(|e| e == "circuit");
    if !is_circuit {
        let text = match std::fs::read_to_string(&a.source) {
            Ok(t) => t,
            Err(e) => {
                let _ = writeln!(stderr, "error: cannot read {}: {e}", a.source.display());
                return None;
            }
        };
        return match Table::parse(&text) {
            Ok(t) => Some(t),
            Err(e) => {
                let _ = writeln!(stderr, "error: {}: {e}", a.source.display());
                None
            }
        };
    }
    let compiled = compile_or_report(&a.source, loader, &Options::default(), stderr)?;
    let names: Vec<String> = compiled
        .checked
        .ir()
        .params
        .values()
        .map(|p| p.path.clone())
        .collect();
    let sets = match crate::param_sets(&a.sets, &names) {
        Ok(s) => s,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return None;
        }
    };
    let mut c = instantiate_or_report(&compiled, Backend::Jit(Default::default()), stderr)?;
    if let Err(e) = crate::apply_sets(c.as_mut(), &sets, compiled.checked.ir()) {
        let _ = writeln!(stderr, "error: {e}");
        return None;
    }
    c.reset();
    let plan = InputPlan::defaults(c.as_ref());
    let mut csv = Vec::new();
    if let Err(e) = trace::run(c.as_mut(), a.steps, &plan, &mut csv) {
        let _ = writeln!(stderr, "error: {e}");
        return None;
    }
    match Table::parse(&String::from_utf8_lossy(&csv)) {
        Ok(t) => Some(t),
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            None
        }
    }
}

fn plot_trials(
    a: &PlotArgs,
    parsed: Result<crate::plot_trials::Trials, String>,
    png: bool,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    use crate::plot_trials as pt;
    let t = match parsed {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(stderr, "error: {}: {e}", a.source.display());
            return 1;
        }
    };
    let chosen = match &a.xy {
        Some(xy) => match xy.split_once(',') {
            Some((x, y)) => Some((x.trim(), y.trim())),
            None => return usage(stderr, "`--xy` takes two varied keys: `--xy mass,friction`"),
        },
        None => None,
    };
    let keys = match pt::pick(&t, chosen) {
        Ok(k) => k,
        Err(e) => return usage(stderr, &e),
    };
    let written = if png {
        pt::png(&t, &keys, &a.out)
    } else {
        pt::svg(&t, &keys).and_then(|s| std::fs::write(&a.out, s).map_err(|e| e.to_string()))
    };
    match written {
        Ok(()) => {
            let _ = writeln!(stdout, "wrote {}", a.out.display());
            0
        }
        Err(e) => {
            let _ = writeln!(stderr, "error: {}: {e}", a.out.display());
            1
        }
    }
}
