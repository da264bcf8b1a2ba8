//! Simulated robots: the MuJoCo backend (`backend`) and `spinal sim` with the seed robots and
//! their closed-loop claims (`quadruped`, `dacbot`).

mod amos;
mod amos_family;
mod backend;
mod campaign;
mod cli_inputs;
mod crab;
mod crab_family;
mod dacbot;
mod dacbot_family;
mod gait;
mod model_values;
mod quadruped;
mod quadruped_rates;
mod reload;
mod trials;
mod tune;
mod video;

use std::collections::BTreeMap;

/// A `spinal sim --record` file as named columns (empty fields read as NaN).
pub fn columns(text: &str) -> BTreeMap<String, Vec<f64>> {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: BTreeMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for l in lines {
        for (h, x) in header.iter().zip(l.split(',')) {
            cols.get_mut(h).unwrap().push(x.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

/// The first arguments of a claim test's run: ideal sensors. The closed-loop claims of the seed
/// robots were reproduced on ideal sensors and are kept as such (regression tests of each model
/// as tuned); the robot files' sensor models and families of robots are where they are restated
/// as rates (issues 28–30, `trials.rs`).
pub const IDEAL_SENSORS: [&str; 2] = ["--model", "sensor_noise=0"];

/// [`sim_run`] on ideal sensors ([`IDEAL_SENSORS`]).
pub fn sim_run_ideal(
    circuit: &str,
    robot: &str,
    extra: &[&str],
    record: bool,
) -> (serde_json::Value, Option<BTreeMap<String, Vec<f64>>>) {
    let args: Vec<&str> = IDEAL_SENSORS
        .iter()
        .copied()
        .chain(extra.iter().copied())
        .collect();
    sim_run(circuit, robot, &args, record)
}

/// `spinal sim CIRCUIT --robot ROBOT --json [--record] EXTRA...` in-process; the report's JSON
/// line and, with `record`, the record file's columns.
pub fn sim_run(
    circuit: &str,
    robot: &str,
    extra: &[&str],
    record: bool,
) -> (serde_json::Value, Option<BTreeMap<String, Vec<f64>>>) {
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let robot = crate::support::root().join(robot).display().to_string();
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("spinal-sim-{}-{n}.csv", std::process::id()));
    let p = path.display().to_string();
    let mut args = vec!["sim", circuit, "--robot", robot.as_str(), "--json"];
    if record {
        args.extend(["--record", p.as_str()]);
    }
    args.extend_from_slice(extra);
    let (code, out, err) = crate::support::cli(&args);
    assert_eq!(code, 0, "spinal sim {extra:?} failed:\n{out}\n{err}");
    let last = out.lines().last().expect("a report");
    let v = serde_json::from_str(last).unwrap_or_else(|e| panic!("not JSON ({e}): {last}"));
    let rec = record.then(|| {
        let text = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        columns(&text)
    });
    (v, rec)
}
