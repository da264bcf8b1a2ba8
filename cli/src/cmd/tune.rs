//! `spinal tune CIRCUIT --robot ROBOT.toml --param NAME=LO..HI ... --objective EXPR`: see
//! [`crate::tune`]. The campaign flags are `spinal trials`'s; `--out` gets every candidate.
use std::io::Write;

use spinal_compiler::sources::Loader;

use crate::args::TuneArgs;
use crate::success::Condition;
use crate::tune::{self, Tuning};
use crate::usage;

pub fn tune_cmd(
    a: TuneArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let c = &a.campaign;
    if c.compare.is_some() || !c.grid.is_empty() {
        return usage(
            stderr,
            "`spinal tune` scores every candidate on one arm of random draws: no `--compare` or \
             `--grid`",
        );
    }
    if !(1..=10_000).contains(&a.generations) {
        return usage(stderr, "`--generations` must be 1..10000");
    }
    if a.population.is_some_and(|p| !(2..=1000).contains(&p)) {
        return usage(stderr, "`--population` must be 2..1000");
    }
    if let Err(e) = tune::check_step(a.step) {
        return usage(stderr, &format!("`--step {}`: {e}", a.step));
    }
    let params: Vec<tune::Tuned> = match a.params.iter().map(|p| tune::tuned(p)).collect() {
        Ok(p) => p,
        Err(e) => return usage(stderr, &e),
    };
    let objective = match Condition::objective(&a.objective) {
        Ok(o) => o,
        Err(e) => return usage(stderr, &e),
    };
    let parsed = match crate::cmd::trials::parse(c) {
        Ok(p) => p,
        Err(e) => return usage(stderr, &e),
    };
    let Some((robot, terrain, compiled)) = crate::load_robot_run(&c.run, loader, stderr) else {
        return 1;
    };
    let campaign = match crate::cmd::trials::campaign(c, parsed, &compiled, &robot, terrain, stderr)
    {
        Ok(x) => x,
        Err(code) => return code,
    };
    // Every tuned name must be a parameter of the circuit or a model value of the robot file
    // (checked as `--vary` would be).
    let probe = crate::trials::Campaign {
        vary: params
            .iter()
            .map(|p| crate::trials::Vary {
                key: p.name.clone(),
                lo: p.lo,
                hi: p.hi,
            })
            .collect(),
        ..campaign.clone()
    };
    if let Err(e) = crate::trials::check(&probe) {
        return usage(stderr, &e.replace("--vary", "--param"));
    }
    if params
        .iter()
        .any(|p| crate::model_keys::KEYS.iter().any(|(k, _)| *k == p.name))
    {
        return usage(
            stderr,
            "`--param` tunes circuit parameters and the robot file's model values \
             (`[values]`); model keys (mass, friction, ...) are the family (`--vary`), not \
             tunable",
        );
    }
    // A tuned model value stays inside the range its robot file gives it.
    for p in &params {
        if let Some(line) = robot.values.get(&p.name) {
            let [lo, hi] = line.range;
            if p.lo < lo || p.hi > hi {
                return usage(
                    stderr,
                    &format!(
                        "`--param {}={}..{}`: the robot file gives model value `{}` the range \
                         {lo}..{hi}",
                        p.name, p.lo, p.hi, p.name
                    ),
                );
            }
        }
    }
    // The search starts where the controller is (circuit defaults, `[params]`, `--set`),
    // clamped into the ranges.
    let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
    let start = match crate::trials::param_values(&campaign, &names) {
        Ok(v) => v,
        Err(e) => return usage(stderr, &e),
    };
    let t = Tuning {
        campaign,
        params,
        objective,
        generations: a.generations,
        population: a.population,
        seed: a.tune_seed,
        start: Some(start),
        step: a.step,
    };
    let resume = match &a.resume {
        None => Vec::new(),
        Some(path) => {
            let parsed = std::fs::read_to_string(path)
                .map_err(|e| e.to_string())
                .and_then(|text| tune::parse_csv(&t, &text));
            match parsed {
                Ok(r) => r,
                Err(e) => {
                    let _ = writeln!(stderr, "error: `--resume {}`: {e}", path.display());
                    return 1;
                }
            }
        }
    };
    let _ = writeln!(
        stdout,
        "tune         {} on {} (`{}`): {} trials of {:.1} s per candidate, training seed {}; \
         objective `{}`",
        c.run.file.display(),
        c.run.robot.display(),
        t.campaign.terrain,
        t.campaign.trials,
        c.run.duration,
        c.seed,
        t.objective.text
    );
    if !resume.is_empty() {
        let _ = writeln!(
            stdout,
            "resumed      {} candidates from `{}`",
            resume.len(),
            a.resume
                .as_ref()
                .map_or(String::new(), |p| p.display().to_string())
        );
    }
    let names: Vec<&str> = t.params.iter().map(|p| p.name.as_str()).collect();
    let start = std::time::Instant::now();
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let (generations, trials_per) = (t.generations, t.campaign.trials);
    let mut bar = |p: tune::Progress| {
        if terminal {
            let _ = write!(
                stderr,
                "\rgeneration {}/{generations}  candidate {}/{}  trials {}/{trials_per}  [{:.0} s] ",
                p.generation + 1,
                p.candidate + 1,
                p.population,
                p.trials_done,
                start.elapsed().as_secs_f64()
            );
            let _ = stderr.flush();
        }
    };
    let mut write_error = None;
    let mut report = |g: usize, all: &[tune::Candidate]| {
        // The file after every generation: an interrupted search resumes from it.
        if let Some(path) = &c.out
            && let Err(e) = write_whole(path, &tune::csv(&t, all))
        {
            write_error.get_or_insert(format!("cannot write `{}`: {e}", path.display()));
        }
        let Some(best) = tune::best(all) else {
            return;
        };
        if terminal {
            let _ = write!(stdout, "\r\x1b[K");
        }
        let vals: Vec<String> = names
            .iter()
            .zip(&best.values)
            .map(|(n, v)| format!("{n}={v:.4}"))
            .collect();
        let _ = writeln!(
            stdout,
            "generation   {}/{}: best {:.4} (rate {:.2}, median {:.3} m) {} [{:.0} s]",
            g + 1,
            t.generations,
            best.score,
            best.summary.rate,
            best.summary.distance.map_or(f64::NAN, |d| d[1]),
            vals.join(" "),
            start.elapsed().as_secs_f64()
        );
        let _ = stdout.flush();
    };
    let all = match tune::run(&t, &resume, &mut bar, &mut report) {
        Ok(all) => all,
        Err(e) => {
            let path = a
                .resume
                .as_ref()
                .map_or(String::new(), |p| p.display().to_string());
            let _ = writeln!(stderr, "error: `--resume {path}`: {e}");
            return 1;
        }
    };
    if let Some(e) = write_error {
        let _ = writeln!(stderr, "error: {e}");
        return 1;
    }
    let Some(best) = tune::best(&all) else {
        let _ = writeln!(
            stderr,
            "error: no candidate had a score (every objective was NaN)"
        );
        return 1;
    };
    // Circuit parameters as `--set`, the robot file's model values as `--model`.
    let is_value = |n: &str| robot.values.contains_key(n);
    let sets: Vec<String> = names
        .iter()
        .zip(&best.values)
        .map(|(n, v)| {
            let flag = if is_value(n) { "--model" } else { "--set" };
            format!("{flag} {n}={v:?}")
        })
        .collect();
    // The same campaign on the next seed set, with the best parameters.
    let mut check = vec![
        format!("spinal trials {}", c.run.file.display()),
        format!("--robot {}", c.run.robot.display()),
        format!("--terrain {}", t.campaign.terrain),
        format!("--duration {}", c.run.duration),
        format!("--trials {}", t.campaign.trials),
    ];
    if let Some(name) = &c.run.circuit {
        check.push(format!("--circuit {name}"));
    }
    check.push(format!("--seed {}", c.seed.wrapping_add(1)));
    check.extend(c.vary.iter().map(|v| format!("--vary {v}")));
    check.extend(c.run.model.iter().map(|m| format!("--model {m}")));
    check.extend(
        c.run
            .sets
            .iter()
            .filter(|s| !names.iter().any(|n| s.split('=').next() == Some(n)))
            .map(|s| format!("--set {s}")),
    );
    check.push(format!("--success '{}'", t.campaign.success.text));
    check.extend(sets.iter().cloned());
    let _ = writeln!(
        stdout,
        "best         {:.4}: {}\ncheck        on seeds the tuning never saw: {}",
        best.score,
        sets.join(" "),
        check.join(" ")
    );
    if let Some(path) = &a.best {
        let mut text = format!(
            "# spinal tune: the best of {} generations, objective `{}` = {:?}, training seed {}\n[params]\n",
            t.generations, t.objective.text, best.score, c.seed
        );
        for (n, v) in names.iter().zip(&best.values).filter(|(n, _)| !is_value(n)) {
            text.push_str(&format!("{n} = {v:?}\n"));
        }
        if names.iter().any(|n| is_value(n)) {
            text.push_str("[model]\n");
            for (n, v) in names.iter().zip(&best.values).filter(|(n, _)| is_value(n)) {
                text.push_str(&format!("{n} = {v:?}\n"));
            }
        }
        if let Err(e) = std::fs::write(path, text) {
            let _ = writeln!(stderr, "error: cannot write `{}`: {e}", path.display());
            return 1;
        }
    }
    0
}

/// Writes `text` to a file beside `path` and renames it over `path`: an interrupted search
/// leaves the last whole generation, never half a row.
fn write_whole(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}
