//! `spinal trials CIRCUIT --robot ROBOT.toml --trials N ...`: see [`crate::trials`].
use std::io::Write;

use spinal_compiler::sources::Loader;

use crate::args::*;
use crate::success::Condition;
use crate::trials::{self, ArmSummary, Campaign, Trial};
use crate::usage;

/// What `spinal trials`'s flags say, before the robot and circuit are loaded.
pub(crate) struct Parsed {
    vary: Vec<trials::Vary>,
    grid: Vec<crate::sweep::Axis>,
    n_grid: usize,
    n_trials: usize,
    success: Condition,
    columns: Vec<Condition>,
    sets: Vec<(String, f64)>,
    compare: Option<Vec<(String, f64)>>,
}

/// Checks the flags of a campaign (a usage error otherwise).
pub(crate) fn parse(a: &TrialsArgs) -> Result<Parsed, String> {
    if !(a.run.duration.is_finite() && a.run.duration > 0.0 && a.run.duration <= 1e5) {
        return Err("`--duration` must be a positive number of seconds".into());
    }
    let vary: Vec<trials::Vary> = a
        .vary
        .iter()
        .map(|v| trials::vary(v))
        .collect::<Result<_, _>>()?;
    let grid: Vec<crate::sweep::Axis> = a
        .grid
        .iter()
        .map(|g| crate::sweep::axis(g).map_err(|e| e.replace("`--set ", "`--grid ")))
        .collect::<Result<_, _>>()?;
    let n_grid = crate::sweep::count(&grid);
    let n_trials = a
        .trials
        .unwrap_or(if grid.is_empty() { 20 } else { n_grid });
    let success = Condition::parse(&a.success)?;
    let columns = Condition::columns(&a.columns)?;
    let named = |list: &[String], flag: &str| -> Result<Vec<(String, f64)>, String> {
        list.iter()
            .map(|s| crate::split_assignment(s, flag))
            .collect()
    };
    let sets = named(&a.run.sets, "--set")?;
    let compare = match &a.compare {
        None => None,
        Some(c) => {
            let parts: Vec<String> = c.split(',').map(str::to_string).collect();
            let s = named(&parts, "--compare")?;
            if s.is_empty() {
                return Err("`--compare` needs at least one P=V".into());
            }
            Some(s)
        }
    };
    Ok(Parsed {
        vary,
        grid,
        n_grid,
        n_trials,
        success,
        columns,
        sets,
        compare,
    })
}

/// The campaign of `a` on the loaded robot and circuit, checked and preflown (one tick of the
/// first run); `Err` is the exit code, the error already written.
pub(crate) fn campaign<'a>(
    a: &TrialsArgs,
    p: Parsed,
    compiled: &'a spinal_compiler::pipeline::Compiled,
    robot: &'a crate::robot_file::RobotFile,
    terrain: String,
    stderr: &mut dyn Write,
) -> Result<Campaign<'a>, i32> {
    let (fixed, holds) = match (a.run.fixed_commands(), a.run.sensor_holds()) {
        (Ok(f), Ok(h)) => (f, h),
        (Err(e), _) | (_, Err(e)) => return Err(usage(stderr, &e)),
    };
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 256);
    let campaign = Campaign {
        compiled,
        circuit_path: a.run.file.display().to_string(),
        circuit_name: a.run.circuit.clone(),
        robot,
        robot_path: a.run.robot.display().to_string(),
        terrain,
        duration_s: a.run.duration,
        sets: p.sets,
        model: a.run.model.clone(),
        fixed,
        holds,
        vary: p.vary,
        grid: p.grid,
        trials: p.n_trials,
        seed: a.seed,
        success: p.success,
        columns: p.columns,
        compare: p.compare,
        threads,
        backend: backend_of(a.backend, OptArg::Speed),
        backend_name: match a.backend {
            BackendArg::Jit => "jit",
            BackendArg::Interp => "interp",
        },
    };
    if let Err(e) = trials::check(&campaign) {
        return Err(usage(stderr, &e));
    }
    if let Err(e) = trials::preflight(&campaign) {
        let _ = writeln!(stderr, "error: {}: {e}", a.run.robot.display());
        return Err(1);
    }
    Ok(campaign)
}

pub fn trials_cmd(
    a: TrialsArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let parsed = match parse(&a) {
        Ok(p) => p,
        Err(e) => return usage(stderr, &e),
    };
    let n_grid = parsed.n_grid;
    let n_trials = parsed.n_trials;
    let Some((robot, terrain, compiled)) = crate::load_robot_run(&a.run, loader, stderr) else {
        return 1;
    };
    let campaign = match campaign(&a, parsed, &compiled, &robot, terrain, stderr) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let threads = campaign.threads;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let n = n_trials;
    let mut progress = |done: usize| {
        if terminal {
            let _ = write!(stderr, "\rtrials {done}/{n}");
            let _ = stderr.flush();
        }
        std::ops::ControlFlow::Continue(())
    };
    let start = std::time::Instant::now();
    let Ok(results) = trials::run(&campaign, &mut progress) else {
        unreachable!("the progress line always continues")
    };
    let wall = start.elapsed().as_secs_f64();
    if terminal {
        let _ = writeln!(stderr);
    }
    let base = trials::summarise(&results, |t| &t.base);
    let compared = campaign
        .compare
        .as_ref()
        .map(|_| trials::summarise(&results, |t| t.compared.as_ref().expect("compared")));
    let paired = trials::paired(&results);
    let _ = writeln!(
        stdout,
        "trials       {n} of {} on `{}`, {:.1} s each; campaign seed {} ({wall:.1} s wall on {} thread{})",
        a.run.robot.display(),
        campaign.terrain,
        a.run.duration,
        a.seed,
        threads.min(n),
        if threads.min(n) == 1 { "" } else { "s" }
    );
    if !campaign.grid.is_empty() {
        let g: Vec<String> = campaign
            .grid
            .iter()
            .map(|x| format!("{} ({} values)", x.name, x.values.len()))
            .collect();
        let _ = writeln!(
            stdout,
            "grid         {} = {n_grid} points, {} trial{} each",
            g.join(" x "),
            n / n_grid.max(1),
            if n / n_grid.max(1) == 1 { "" } else { "s" }
        );
    }
    if !campaign.vary.is_empty() {
        let v: Vec<String> = campaign
            .vary
            .iter()
            .map(|v| format!("{} {}..{}", v.key, v.lo, v.hi))
            .collect();
        let _ = writeln!(stdout, "varied       {} (uniform, per trial)", v.join(", "));
    }
    let _ = writeln!(stdout, "success      `{}`", campaign.success.text);
    print_arm(stdout, "", &base, &results, |t| &t.base, &campaign);
    if let (Some(c), Some(p), Some(extra)) = (&compared, &paired, &campaign.compare) {
        let with: Vec<String> = extra.iter().map(|(k, v)| format!("{k}={v}")).collect();
        print_arm(
            stdout,
            &format!("with         {}\n", with.join(",")),
            c,
            &results,
            |t| t.compared.as_ref().expect("compared"),
            &campaign,
        );
        let _ = writeln!(
            stdout,
            "paired       {} trial{} succeed only as given, {} only with {}; exact McNemar p = {:.4}; median distance change {}",
            p.only_base,
            if p.only_base == 1 { "" } else { "s" },
            p.only_compared,
            with.join(","),
            p.p_value,
            p.median_distance_diff
                .map_or("n/a".into(), |d| format!("{d:+.3} m"))
        );
    }
    if let Some(path) = &a.out
        && let Err(e) = std::fs::write(path, trials::csv(&campaign, &results))
    {
        let _ = writeln!(stderr, "error: cannot write `{}`: {e}", path.display());
        return 1;
    }
    if a.json {
        let _ = writeln!(stdout, "{}", trials::summary_json(&campaign, &results));
    }
    0
}

fn print_arm<'t>(
    out: &mut dyn Write,
    label: &str,
    s: &ArmSummary,
    trials: &'t [Trial],
    arm: impl Fn(&'t Trial) -> &'t trials::Outcome,
    c: &Campaign<'_>,
) {
    let _ = writeln!(
        out,
        "{label}rate         {} of {} ({:.1} %, Wilson 95 % {:.1} %..{:.1} %)",
        s.successes,
        s.n,
        100.0 * s.rate,
        100.0 * s.wilson.0,
        100.0 * s.wilson.1
    );
    let q = |x: Option<[f64; 3]>| {
        x.map_or("n/a".to_string(), |[a, b, c]| {
            format!("median {b:.3} (quartiles {a:.3}..{c:.3})")
        })
    };
    let _ = writeln!(out, "distance_m   {}", q(s.distance));
    let _ = writeln!(out, "speed_mps    {}", q(s.speed));
    for field in trials::per_run_fields(trials) {
        if !field.starts_with("onsets_") {
            continue;
        }
        let counts: Vec<f64> = trials
            .iter()
            .filter_map(|t| arm(t).report.as_ref().ok()?[&field].as_f64())
            .collect();
        let max = counts.iter().copied().fold(0.0, f64::max);
        let any = counts.iter().filter(|&&x| x > 0.0).count();
        let median = spinal_lab::stats::quantile(&counts, 0.5).unwrap_or(f64::NAN);
        let _ = writeln!(
            out,
            "onsets       {}: median {median} per run, max {max}; {any} of {} runs had any",
            field.trim_start_matches("onsets_"),
            counts.len()
        );
    }
    for &k in &s.worst {
        let t = &trials[k];
        let o = arm(t);
        let drawn: Vec<String> = trials::keys(c)
            .iter()
            .zip(&t.drawn)
            .map(|(k, x)| format!("{k}={x:.4}"))
            .collect();
        let what = match &o.report {
            Ok(j) => {
                let fell = j["fell_at_s"]
                    .as_f64()
                    .map_or("stood".to_string(), |s| format!("fell at {s:.2} s"));
                let fault = j["fault"]
                    .as_str()
                    .map_or(String::new(), |f| format!(", fault: {f}"));
                format!(
                    "{}, {fell}, {:+.3} m{fault}",
                    if o.success { "success" } else { "failure" },
                    j["distance_m"].as_f64().unwrap_or(f64::NAN)
                )
            }
            Err(e) => format!("no report: {e}"),
        };
        let drawn = if drawn.is_empty() {
            String::new()
        } else {
            format!("; {}", drawn.join(" "))
        };
        let _ = writeln!(
            out,
            "worst        trial {k} (seed {}): {what}{drawn}",
            t.seed
        );
    }
}
