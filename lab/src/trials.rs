//! `spinal trials`: one controller on a family of perturbed robots. Trial `k` of a campaign
//! with seed `S` has its own seed (`trial_seed(S, k)`), from which it draws every varied key
//! uniformly in its range; it then runs exactly as `spinal sim` would with those values as
//! `--model` (or `--set`) arguments, and its row carries that command line, which replays it.
//! With a comparison, the same seeds (so the same robots) run again with other parameters: a
//! paired comparison, summarised by the discordant pairs and the exact McNemar test.
//!
//! Trials run on worker threads, each with its own MuJoCo model and circuit instance; a MuJoCo
//! error ends its trial as a fault (the trial fails with MuJoCo's message) and the campaign goes
//! on. Results do not depend on the thread count or on where a trial ran (every trial is a
//! function of its seed only, and its report's numbers survive JSON exactly). A trial that ends
//! in a fault fails whatever the success condition says.

use std::sync::Mutex;

use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::Compiled;

use crate::robot_file::RobotFile;
use crate::sim::{SimReport, SimRun, simulate};
use crate::success::Condition;
use crate::work_queue::{Keep, Queue, Stopped};

/// A key drawn per trial, uniformly from `lo..hi`: a model key (`mass`) or a circuit parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    pub key: String,
    pub lo: f64,
    pub hi: f64,
}

/// `KEY=LO..HI`.
pub fn vary(s: &str) -> Result<Vary, String> {
    let bad = || format!("`--vary {s}`: expected KEY=LO..HI, e.g. `--vary mass=0.85..1.15`");
    let (k, range) = s.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once("..").ok_or_else(bad)?;
    let num = |x: &str| x.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (lo, hi) = (num(lo).ok_or_else(bad)?, num(hi).ok_or_else(bad)?);
    if lo > hi {
        return Err(format!("`--vary {s}`: the range is empty ({lo} > {hi})"));
    }
    Ok(Vary {
        key: k.trim().to_string(),
        lo,
        hi,
    })
}

/// What a campaign runs.
#[derive(Clone)]
pub struct Campaign<'a> {
    pub compiled: &'a Compiled,
    pub circuit_path: String,
    /// The circuit of that file (`--circuit`; `None`: its last).
    pub circuit_name: Option<String>,
    pub robot: &'a RobotFile,
    pub robot_path: String,
    pub terrain: String,
    pub duration_s: f64,
    /// `--set` (after the robot file's `[params]`), by name.
    pub sets: Vec<(String, f64)>,
    /// `--model` arguments every trial gets (after the robot file's `[model]`; a trial's own
    /// `seed` comes after them).
    pub model: Vec<String>,
    /// `--fixed` commands every trial holds (after the robot file's `[fixed]`), e.g. a
    /// treadmill's belt speed.
    pub fixed: Vec<(String, f64)>,
    /// `--sensor-fault` holds every trial gets (a dead sensor from a time on).
    pub holds: Vec<spinal_runtime::run::SensorHold>,
    pub vary: Vec<Vary>,
    /// A full grid instead of (or beside) random draws (`--grid KEY=A:B:N`): trial `k` runs
    /// grid point `k mod G` (the first key varying slowest); `trials` is a multiple of `G`.
    pub grid: Vec<crate::sweep::Axis>,
    pub trials: usize,
    pub seed: u64,
    pub success: Condition,
    /// Extra table columns (`--column EXPR`): each expression's value on every run's report,
    /// headed by its text, before the per-run fields.
    pub columns: Vec<Condition>,
    /// The second arm's parameters (`--compare`), if any.
    pub compare: Option<Vec<(String, f64)>>,
    pub threads: usize,
    pub backend: Backend,
    /// The backend's name on a replay command line (`jit`, `interp`).
    pub backend_name: &'static str,
}

/// One run of one trial.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The report (`spinal sim --json`'s object), or why the run did not happen.
    pub report: Result<serde_json::Value, String>,
    pub success: bool,
    /// The `spinal sim` command line that replays this run.
    pub replay: String,
}

/// One trial: its seed, the drawn values (in `Campaign::vary` order) and its runs.
#[derive(Clone, Debug)]
pub struct Trial {
    pub index: usize,
    pub seed: u64,
    pub drawn: Vec<f64>,
    pub base: Outcome,
    pub compared: Option<Outcome>,
}

pub use spinal_runtime::rng::SplitMix64;

/// The seed of trial `k` of a campaign seeded `seed`.
pub fn trial_seed(seed: u64, k: usize) -> u64 {
    SplitMix64(seed ^ (k as u64).wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64()
}

/// The values trial `seed` draws for `vary`, in order.
pub fn draw(seed: u64, vary: &[Vary]) -> Vec<f64> {
    let mut g = SplitMix64(seed);
    vary.iter()
        .map(|v| v.lo + (v.hi - v.lo) * g.next_f64())
        .collect()
}

/// Checks the campaign before anything runs: varied keys name a model key or a circuit
/// parameter, and one run's arguments are accepted.
pub fn check(c: &Campaign<'_>) -> Result<(), String> {
    if c.trials == 0 || c.trials > 1_000_000 {
        return Err("`--trials` must be between 1 and 1000000".into());
    }
    let params: Vec<String> = c
        .compiled
        .checked
        .ir()
        .params
        .values()
        .map(|p| p.path.clone())
        .collect();
    if !c.grid.is_empty() {
        let g = crate::sweep::count(&c.grid);
        if g == 0 || !c.trials.is_multiple_of(g) {
            return Err(format!(
                "`--trials {}` is not a multiple of the grid's {g} points",
                c.trials
            ));
        }
    }
    let inputs: Vec<String> = c
        .compiled
        .checked
        .ir()
        .inputs
        .values()
        .map(|p| p.name.clone())
        .collect();
    for h in &c.holds {
        if !inputs.contains(&h.port) {
            let hint =
                spinal_compiler::suggest::hint(&h.port, "inputs", &inputs).unwrap_or_default();
            return Err(format!(
                "`--sensor-fault`: the circuit has no input `{}`; {hint}",
                h.port
            ));
        }
    }
    let all_keys = keys(c);
    for (k, key) in all_keys.iter().enumerate() {
        if all_keys[..k].contains(key) {
            return Err(format!(
                "`{key}` is varied twice (`--vary` or `--grid`): give each key one range"
            ));
        }
    }
    for key in all_keys {
        let model = (crate::model_keys::KEYS.iter().any(|(k, _)| *k == key)
            && key != "push"
            && key != "seed")
            || c.robot.values.contains_key(&key);
        if !model && !params.contains(&key) {
            let mut names: Vec<String> = crate::model_keys::KEYS
                .iter()
                .filter(|(k, _)| *k != "push")
                .map(|(k, _)| k.to_string())
                .chain(c.robot.values.keys().cloned())
                .collect();
            names.extend(params.iter().cloned());
            let hint = spinal_compiler::suggest::hint(&key, "model keys and parameters", &names)
                .unwrap_or_default();
            return Err(format!(
                "`{key}` (varied): not a model key, a model value of the robot file or a \
                 parameter of the circuit; {hint}"
            ));
        }
    }
    for (name, _) in c.sets.iter().chain(c.compare.iter().flatten()) {
        if !params.contains(name) {
            let hint =
                spinal_compiler::suggest::hint(name, "parameters", &params).unwrap_or_default();
            return Err(format!("no parameter `{name}`; {hint}"));
        }
    }
    c.robot.perturbation(&c.model)?;
    Ok(())
}

/// One tick of the campaign's first run: finds what fails for every trial alike (a terrain
/// that does not exist, a binding that does not fit) before the campaign starts.
pub fn preflight(c: &Campaign<'_>) -> Result<(), String> {
    let one_tick = 1.0 / c.robot.control_hz;
    simulate_named(
        c.compiled,
        c.backend,
        c.robot,
        &c.robot_path,
        &c.terrain,
        one_tick,
        &c.sets,
        &c.model,
        &c.fixed,
        &c.holds,
    )
    .map(|_| ())
}

/// Runs every trial; `progress(done)` is called on this thread. `Err(Stopped)` when it answered
/// `Break` before every trial ran (the trials under way finish first).
pub fn run(
    c: &Campaign<'_>,
    progress: &mut dyn FnMut(usize) -> Keep,
) -> Result<Vec<Trial>, Stopped> {
    let all: Vec<usize> = (0..c.trials).collect();
    run_indices(c, &all, progress)
}

/// Runs the trials `indices` (of `0..c.trials`), in that order: a part of a campaign, as a
/// Ray task runs it; the rows are the whole campaign's rows for those indices.
pub fn run_indices(
    c: &Campaign<'_>,
    indices: &[usize],
    progress: &mut dyn FnMut(usize) -> Keep,
) -> Result<Vec<Trial>, Stopped> {
    let queue = Queue::new(indices.len());
    let out: Mutex<Vec<Option<Trial>>> = Mutex::new(vec![None; indices.len()]);
    crate::work_queue::on_threads(
        c.threads.min(indices.len()).max(1),
        &queue,
        &|| {
            while let Some(j) = queue.take() {
                let t = one(c, indices[j]);
                out.lock().expect("no trial panics holding it")[j] = Some(t);
                queue.finished(1);
            }
        },
        progress,
    )?;
    Ok(out
        .into_inner()
        .expect("no trial panicked")
        .into_iter()
        .map(|t| t.expect("every trial ran"))
        .collect())
}

/// The keys of a trial's drawn values: the varied keys, then the grid's.
pub fn keys(c: &Campaign<'_>) -> Vec<String> {
    c.vary
        .iter()
        .map(|v| v.key.clone())
        .chain(c.grid.iter().map(|a| a.name.clone()))
        .collect()
}

/// Trial `k`: its draws (and grid point), then its runs.
pub fn one(c: &Campaign<'_>, k: usize) -> Trial {
    let seed = trial_seed(c.seed, k);
    let mut drawn = draw(seed, &c.vary);
    if !c.grid.is_empty() {
        let g = crate::sweep::count(&c.grid);
        drawn.extend(crate::sweep::point(&c.grid, k % g));
    }
    let base = arm(c, seed, &drawn, &[]);
    let compared = c.compare.as_ref().map(|extra| arm(c, seed, &drawn, extra));
    Trial {
        index: k,
        seed,
        drawn,
        base,
        compared,
    }
}

/// One run of a trial with the drawn values, and `extra` parameters over everything else.
fn arm(c: &Campaign<'_>, seed: u64, drawn: &[f64], extra: &[(String, f64)]) -> Outcome {
    let mut model_args = c.model.clone();
    // Each trial's sensors have their own noise: the trial's seed.
    model_args.push(format!("seed={seed}"));
    let mut sets = c.sets.clone();
    for (key, x) in keys(c).iter().zip(drawn) {
        if is_model_key(c.robot, key) {
            model_args.push(format!("{key}={x:?}"));
        } else {
            sets.push((key.clone(), *x));
        }
    }
    sets.extend(extra.iter().cloned());
    let replay = replay_line(c, &sets, &model_args);
    let report = run_one(c, &sets, &model_args);
    let success = report
        .as_ref()
        .is_ok_and(|r| r["fault"].is_null() && c.success.holds(r));
    Outcome {
        report,
        success,
        replay,
    }
}

/// Whether `key` goes to `--model` (a model key or one of the robot file's model values)
/// rather than `--set`.
pub fn is_model_key(robot: &RobotFile, key: &str) -> bool {
    crate::model_keys::KEYS.iter().any(|(k, _)| *k == key) || robot.values.contains_key(key)
}

fn quote(s: &str) -> String {
    if s.chars()
        .all(|ch| ch.is_ascii_alphanumeric() || "-_./=:@,+".contains(ch))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The `spinal sim` arguments of one run (after `spinal`).
fn sim_args(c: &Campaign<'_>, sets: &[(String, f64)], model: &[String]) -> Vec<String> {
    let mut w = vec![
        "sim".to_string(),
        c.circuit_path.clone(),
        "--robot".into(),
        c.robot_path.clone(),
        "--terrain".into(),
        c.terrain.clone(),
        "--duration".into(),
        format!("{:?}", c.duration_s),
    ];
    if let Some(name) = &c.circuit_name {
        w.push("--circuit".into());
        w.push(name.clone());
    }
    for (n, v) in sets {
        w.push("--set".into());
        w.push(format!("{n}={v:?}"));
    }
    for m in model {
        w.push("--model".into());
        w.push(m.clone());
    }
    for (res, v) in &c.fixed {
        w.push("--fixed".into());
        w.push(format!("{res}={v:?}"));
    }
    for h in &c.holds {
        w.push("--sensor-fault".into());
        w.push(h.arg());
    }
    if c.backend_name != "jit" {
        w.push("--backend".into());
        w.push(c.backend_name.into());
    }
    w
}

/// The `spinal sim` command line of one run (what its row carries).
fn replay_line(c: &Campaign<'_>, sets: &[(String, f64)], model: &[String]) -> String {
    std::iter::once("spinal".to_string())
        .chain(sim_args(c, sets, model).iter().map(|a| quote(a)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs one simulation exactly as `spinal sim` with these arguments would (robot `[params]`
/// first, then `sets`; robot `[model]`, then `model`).
fn run_one(
    c: &Campaign<'_>,
    sets: &[(String, f64)],
    model: &[String],
) -> Result<serde_json::Value, String> {
    let report = simulate_named(
        c.compiled,
        c.backend,
        c.robot,
        &c.robot_path,
        &c.terrain,
        c.duration_s,
        sets,
        model,
        &c.fixed,
        &c.holds,
    )?;
    Ok(report.json())
}

/// A whole `spinal sim` run: the robot file's parameters, then `sets` by name, the robot file's
/// `[model]`, then `model`; no record, no progress line. The run has a supervised thread of its
/// own and steps its physics there ([`spinal_sim::run_supervised`]): a MuJoCo error fails it
/// with MuJoCo's message, and the caller goes on.
#[allow(clippy::too_many_arguments)]
pub fn simulate_named(
    compiled: &Compiled,
    backend: Backend,
    robot: &RobotFile,
    robot_path: &str,
    terrain: &str,
    duration_s: f64,
    sets: &[(String, f64)],
    model: &[String],
    fixed: &[(String, f64)],
    holds: &[spinal_runtime::run::SensorHold],
) -> Result<SimReport, String> {
    let mut circuit = configured(compiled, backend, robot, sets)?;
    let model = robot.perturbation(model)?;
    let (fixed, holds) = (fixed.to_vec(), holds.to_vec());
    let (robot, robot_name, terrain) = (robot.clone(), robot_path.to_string(), terrain.to_string());
    spinal_sim::run_supervised(move || {
        let run = SimRun {
            robot: &robot,
            robot_name,
            terrain,
            duration_s,
            holds,
            inputs: Vec::new(),
            fixed,
            model,
            on_tick: None,
            stop: None,
            physics_thread: false,
            record_state: false,
            video: None,
        };
        simulate(circuit.as_mut(), run, None, &mut std::io::sink())
    })
    .map_err(|why| {
        format!(
            "MuJoCo stopped the simulation: {why} (the run's report is lost with its thread; \
             `spinal sim` with the replay line gives it)"
        )
    })?
}

/// The circuit of a run: the robot file's parameters, then `sets` by name, applied and reset.
fn configured(
    compiled: &Compiled,
    backend: Backend,
    robot: &RobotFile,
    sets: &[(String, f64)],
) -> Result<Box<dyn spinal_runtime::Circuit + Send>, String> {
    let mut circuit = instantiate(&compiled.sources, &compiled.checked, &[], backend)
        .map_err(|e| e.to_string())?;
    let names: Vec<String> = circuit.params().iter().map(|p| p.name.clone()).collect();
    let index = |n: &str| {
        names
            .iter()
            .position(|p| p == n)
            .ok_or_else(|| format!("no parameter `{n}`"))
    };
    let mut all = Vec::new();
    for (n, &v) in &robot.params {
        all.push((index(n)?, v));
    }
    for (n, v) in sets {
        all.push((index(n)?, *v));
    }
    crate::apply_sets(circuit.as_mut(), &all, compiled.checked.ir())?;
    circuit.reset();
    Ok(circuit)
}

/// The values the campaign's runs give the named parameters (the circuit's defaults, the robot
/// file's `[params]`, then `--set`) and model values (their `default`, the robot file's
/// `[model]`, then `--model`).
pub fn param_values(c: &Campaign<'_>, names: &[String]) -> Result<Vec<f64>, String> {
    let circuit = configured(c.compiled, c.backend, c.robot, &c.sets)?;
    let values = circuit.param_values();
    names
        .iter()
        .map(|n| {
            if let Some(v) = c.robot.model_value(n, &c.model) {
                return v;
            }
            circuit
                .params()
                .iter()
                .position(|p| &p.name == n)
                .map(|k| values[k])
                .ok_or_else(|| format!("no parameter `{n}`"))
        })
        .collect()
}

/// The summary of one arm.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmSummary {
    pub successes: usize,
    pub n: usize,
    pub rate: f64,
    pub wilson: (f64, f64),
    /// Quartiles (25 %, 50 %, 75 %) of `distance_m` and `mean_speed_mps` over the runs that
    /// produced a report.
    pub distance: Option<[f64; 3]>,
    pub speed: Option<[f64; 3]>,
    /// The trial indices of the three worst runs (failures first, then the shortest distance).
    pub worst: Vec<usize>,
}

fn num(r: &Result<serde_json::Value, String>, f: &str) -> f64 {
    r.as_ref()
        .ok()
        .and_then(|j| j[f].as_f64())
        .unwrap_or(f64::NAN)
}

fn quartiles(xs: &[f64]) -> Option<[f64; 3]> {
    use crate::stats::quantile;
    Some([quantile(xs, 0.25)?, quantile(xs, 0.5)?, quantile(xs, 0.75)?])
}

pub fn summarise<'t>(trials: &'t [Trial], arm: impl Fn(&'t Trial) -> &'t Outcome) -> ArmSummary {
    let success: Vec<bool> = trials.iter().map(|t| arm(t).success).collect();
    let column = |f: &str| -> Vec<f64> { trials.iter().map(|t| num(&arm(t).report, f)).collect() };
    let mut s = summarise_columns(&success, &column("distance_m"), &column("mean_speed_mps"));
    s.worst = s.worst.iter().map(|&k| trials[k].index).collect();
    s
}

/// The summary of an arm from its table's columns (`worst` holds row positions); NaN marks a
/// run without a report. Python's tuner summarises a table with it, as the CLI does.
pub fn summarise_columns(success: &[bool], dist: &[f64], speed: &[f64]) -> ArmSummary {
    let n = success.len();
    let successes = success.iter().filter(|&&s| s).count();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let key = |k: usize| (success[k], dist.get(k).copied().unwrap_or(f64::NAN));
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1)).then(a.cmp(&b))
    });
    ArmSummary {
        successes,
        n,
        rate: successes as f64 / n.max(1) as f64,
        wilson: crate::stats::wilson(successes, n),
        distance: quartiles(dist),
        speed: quartiles(speed),
        worst: order.into_iter().take(3).collect(),
    }
}

/// A paired comparison: `b` trials where only the first arm succeeded, `c` where only the
/// second did, McNemar's exact p, and the median of (second − first) distance.
#[derive(Clone, Debug, PartialEq)]
pub struct Paired {
    pub only_base: usize,
    pub only_compared: usize,
    pub p_value: f64,
    pub median_distance_diff: Option<f64>,
}

pub fn paired(trials: &[Trial]) -> Option<Paired> {
    let mut b = 0;
    let mut c = 0;
    let mut diffs = Vec::new();
    for t in trials {
        let x = t.compared.as_ref()?;
        match (t.base.success, x.success) {
            (true, false) => b += 1,
            (false, true) => c += 1,
            _ => {}
        }
        diffs.push(num(&x.report, "distance_m") - num(&t.base.report, "distance_m"));
    }
    Some(Paired {
        only_base: b,
        only_compared: c,
        p_value: crate::stats::mcnemar_exact(b, c),
        median_distance_diff: crate::stats::quantile(&diffs, 0.5),
    })
}

/// One row of the table: a trial's run in one arm.
#[derive(Clone, Debug, PartialEq)]
pub struct TableRow {
    pub trial: usize,
    pub seed: u64,
    /// `base`, or `compare` for the second arm.
    pub arm: &'static str,
    pub drawn: Vec<f64>,
    pub success: bool,
    /// `None` when the run did not happen.
    pub fell: Option<bool>,
    pub fell_at_s: f64,
    pub distance_m: f64,
    pub mean_speed_mps: f64,
    pub min_torso_height_m: f64,
    pub body_contact_s: f64,
    pub flight_share: f64,
    /// The fault that ended the run, or why it did not run; empty if none.
    pub fault: String,
    pub replay: String,
    /// The campaign's `--column` values, then the run's per-run fields ([`per_run_fields`]:
    /// `onsets_NAME`, `first_onset_s_NAME`, `distance_after_fault_m`), NaN without a report or
    /// a value; [`per_run_names`] gives their names.
    pub per_run: Vec<(String, f64)>,
}

/// Report fields that are columns of the table where some run has them: the stepping rates
/// (a run with fewer than two cycles has none), `distance_after_fault_m` (with
/// `--sensor-fault`) and `idle_share` (a circuit with limited outputs).
const OPTIONAL_COLUMNS: &[&str] = &[
    "cycles_per_300_ticks",
    "joint_cycles_per_300_ticks",
    "distance_after_fault_m",
    "idle_share",
];

/// The per-run fields the campaign's reports carry beyond the fixed columns, in their order:
/// `onsets_NAME` and `first_onset_s_NAME` of the monitored flags, and the
/// `OPTIONAL_COLUMNS` some run has.
pub fn per_run_fields(trials: &[Trial]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for t in trials {
        for o in std::iter::once(&t.base).chain(t.compared.as_ref()) {
            if let Ok(serde_json::Value::Object(m)) = &o.report {
                let per_run = |k: &String| {
                    k.starts_with("onsets_")
                        || k.starts_with("first_onset_s_")
                        || (OPTIONAL_COLUMNS.contains(&k.as_str()) && !m[k.as_str()].is_null())
                };
                for k in m.keys().filter(|k| per_run(k)) {
                    if !names.contains(k) {
                        names.push(k.clone());
                    }
                }
            }
        }
    }
    names
}

/// The names of a [`TableRow::per_run`]: the `--column` expressions' texts, then the
/// [`per_run_fields`] that are not among them.
pub fn per_run_names(trials: &[Trial], columns: &[Condition]) -> Vec<String> {
    let mut names: Vec<String> = columns.iter().map(|c| c.text.clone()).collect();
    for f in per_run_fields(trials) {
        if !names.contains(&f) {
            names.push(f);
        }
    }
    names
}

/// The table's columns after the drawn values (the CSV puts the runs' `onsets_NAME` columns
/// before `fault`).
pub const COLUMNS: &[&str] = &[
    "success",
    "fell",
    "fell_at_s",
    "distance_m",
    "mean_speed_mps",
    "min_torso_height_m",
    "body_contact_s",
    "flight_share",
    "fault",
    "replay",
];

/// One row per trial (and per arm with a comparison); `columns` are the campaign's
/// `--column` expressions.
pub fn table(trials: &[Trial], columns: &[Condition]) -> Vec<TableRow> {
    let mut out = Vec::new();
    // The per-run fields a `--column` does not already show.
    let fields: Vec<String> = per_run_fields(trials)
        .into_iter()
        .filter(|f| !columns.iter().any(|c| &c.text == f))
        .collect();
    for t in trials {
        let arms =
            std::iter::once(("base", &t.base)).chain(t.compared.iter().map(|o| ("compare", o)));
        for (arm, o) in arms {
            let n = |f: &str| num(&o.report, f);
            out.push(TableRow {
                trial: t.index,
                seed: t.seed,
                arm,
                drawn: t.drawn.clone(),
                success: o.success,
                fell: o.report.as_ref().ok().and_then(|j| j["fell"].as_bool()),
                fell_at_s: n("fell_at_s"),
                distance_m: n("distance_m"),
                mean_speed_mps: n("mean_speed_mps"),
                min_torso_height_m: n("min_torso_height_m"),
                body_contact_s: n("body_contact_s"),
                flight_share: n("flight_share"),
                fault: match &o.report {
                    Ok(j) => j["fault"].as_str().unwrap_or("").to_string(),
                    Err(e) => format!("no report: {e}"),
                },
                replay: o.replay.clone(),
                per_run: columns
                    .iter()
                    .map(|c| {
                        let v = o.report.as_ref().map_or(f64::NAN, |j| c.value(j));
                        (c.text.clone(), v)
                    })
                    .chain(fields.iter().map(|k| (k.clone(), n(k))))
                    .collect(),
            });
        }
    }
    out
}

/// A number as a CSV field: exact (`{:?}`), empty for NaN (no value). The tables of trials and
/// of tuning write their numbers with it.
pub fn csv_cell(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x:?}")
    }
}

/// The table as CSV (the header names the drawn keys; empty fields for NaN and null).
pub fn csv(c: &Campaign<'_>, trials: &[Trial]) -> String {
    let mut out = String::new();
    let mut header = vec!["trial".to_string(), "seed".into(), "arm".into()];
    header.extend(keys(c));
    header.extend(COLUMNS[..COLUMNS.len() - 2].iter().map(|s| s.to_string()));
    header.extend(per_run_names(trials, &c.columns));
    header.extend(COLUMNS[COLUMNS.len() - 2..].iter().map(|s| s.to_string()));
    spinal_runtime::csv::push_line(&mut out, header);
    let f = csv_cell;
    for r in table(trials, &c.columns) {
        let mut row = vec![r.trial.to_string(), r.seed.to_string(), r.arm.to_string()];
        row.extend(r.drawn.iter().map(|x| format!("{x:?}")));
        row.push(u8::from(r.success).to_string());
        row.push(r.fell.map_or(String::new(), |b| u8::from(b).to_string()));
        row.extend(
            [
                r.fell_at_s,
                r.distance_m,
                r.mean_speed_mps,
                r.min_torso_height_m,
                r.body_contact_s,
                r.flight_share,
            ]
            .map(f),
        );
        row.extend(r.per_run.iter().map(|(_, x)| f(*x)));
        row.push(spinal_runtime::csv::text_field(&r.fault.replace('\n', " ")));
        row.push(spinal_runtime::csv::text_field(&r.replay));
        spinal_runtime::csv::push_line(&mut out, row);
    }
    out
}

/// The summary of a campaign as one JSON object (`spinal trials --json`, Python's summary).
pub fn summary_json(c: &Campaign<'_>, trials: &[Trial]) -> serde_json::Value {
    let arm = |s: &ArmSummary| {
        serde_json::json!({
            "successes": s.successes,
            "trials": s.n,
            "rate": s.rate,
            "wilson95": [s.wilson.0, s.wilson.1],
            "distance_m_quartiles": s.distance,
            "mean_speed_mps_quartiles": s.speed,
            "worst": s.worst,
        })
    };
    let base = summarise(trials, |t| &t.base);
    let compared = c
        .compare
        .as_ref()
        .map(|_| summarise(trials, |t| t.compared.as_ref().expect("compared")));
    let paired = paired(trials);
    serde_json::json!({
        "robot": c.robot_path,
        "terrain": c.terrain,
        "seed": c.seed,
        "success": c.success.text,
        "base": arm(&base),
        "compared": compared.as_ref().map(arm),
        "paired": paired.as_ref().map(|p| serde_json::json!({
            "only_base": p.only_base,
            "only_compared": p.only_compared,
            "mcnemar_p": p.p_value,
            "median_distance_diff_m": p.median_distance_diff,
        })),
    })
}
