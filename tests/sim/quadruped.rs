//! Kimura's quadruped walking in MuJoCo (docs/models.md §1.8, claims S0-1 to S0-6), through
//! `spinal sim` as a user runs it. Every range is the paper's number (or the bound)
//! with a tolerance chosen before the run; the closing note of issue 11 gives the measured
//! values beside them.

use std::collections::BTreeMap;

use crate::support::cli;

const CIRCUIT: &str = "circuits/robots/kimura_quadruped.circuit";
const ROBOT: &str = "robots/quadruped/robot.toml";

/// `extra`, with 20 s unless it says how long, on ideal sensors: these claims were reproduced
/// on the one tuned robot with ideal sensors, and are kept as that (a regression test of the
/// model). The robot file's realistic sensors (`[sensors]`) and families of robots are where
/// the claims are restated as rates (issue 28, `tests/sim/trials.rs`).
fn twenty_seconds<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["--model", "sensor_noise=0"];
    if !extra.contains(&"--duration") {
        args.extend(["--duration", "20"]);
    }
    args.extend_from_slice(extra);
    args
}

/// `spinal sim` on the quadruped for 20 s with extra flags; the report's JSON line.
fn sim(extra: &[&str]) -> serde_json::Value {
    super::sim_run(CIRCUIT, ROBOT, &twenty_seconds(extra), false).0
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

fn fell(v: &serde_json::Value) -> bool {
    v["fell"].as_bool().expect("fell")
}

/// Circular distance between two phases in cycles.
fn phase_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// A record file as named columns.
fn record(extra: &[&str]) -> BTreeMap<String, Vec<f64>> {
    super::sim_run(CIRCUIT, ROBOT, &twenty_seconds(extra), true)
        .1
        .expect("a record")
}

/// Flat ground, every reflex on: a trot at ≥ 0.3 m/s (S0-2: ≈ 0.6 m/s at a 0.8 s period;
/// 0.3 m/s is the bound) without a fall, diagonal legs in phase and neighbours in
/// antiphase (S0-1), the period near Patrush's 0.8 s.
#[test]
fn flat_ground_trot() {
    let v = sim(&[]);
    assert!(!fell(&v), "fell: {v}");
    assert!(num(&v, "mean_speed_mps") >= 0.3, "{v}");
    let period = num(&v, "period_s");
    assert!((0.6..=1.0).contains(&period), "period {period} s: {v}");
    let ph = |f: &str| {
        v["phase"][f]
            .as_f64()
            .unwrap_or_else(|| panic!("no phase of {f}: {v}"))
    };
    assert!(
        phase_gap(ph("RH"), 0.0) <= 0.15,
        "LF-RH diagonal not in phase: {v}"
    );
    assert!(
        phase_gap(ph("RF"), 0.5) <= 0.15,
        "LF-RF not in antiphase: {v}"
    );
    assert!(
        phase_gap(ph("LH"), 0.5) <= 0.15,
        "LF-LH not in antiphase: {v}"
    );
    assert!(
        phase_gap(ph("LH"), ph("RF")) <= 0.15,
        "RF-LH diagonal not in phase: {v}"
    );
}

/// Without the tonic stretch reflex the walk is markedly worse (S0 model (a) relies on it;
/// docs/hal.md measured 0.17 m against 8 m): at most half the distance, or a fall.
#[test]
fn without_the_stretch_reflex_it_walks_markedly_worse() {
    let with = sim(&[]);
    assert!(!fell(&with), "{with}");
    let on = num(&with, "distance_m");
    let off = sim(&["--set", "k_tsr=0"]);
    let d = num(&off, "distance_m");
    assert!(
        fell(&off) || d <= 0.5 * on,
        "k_tsr = 0: {d} m against {on} m: {off}"
    );
}

// Claims S0-4 (up a 12° slope with the vestibulospinal response) and S0-6 (a 3 cm obstacle
// crossed with the flexor response, a fall without it) are NOT reproduced by the controller
// tuned over family F (issue 28): with ideal sensors it stops at the foot of the slope (0.67 m
// in 20 s, no fall) and at the 3 cm step (0.99 m with the response, 1.00 m without), and over
// families of robots it crosses neither (tests/sim/quadruped_rates.rs). The controller before
// issue 28 crossed step3cm at its one tuned point, and the issue measured that result holding
// in 2 of 20 nearby settings. The ranges chosen from the paper stay as they were ("climbs": at
// least 1 m onto the slope without a fall; the obstacle crossed with the response, a fall or
// 20 % less distance without it); robots/quadruped/README.md ("Claims as rates") has the runs
// and what was tried. No test asserts them until the robot meets them.

/// Debounced switching times of a 0/1 signal: (rising, falling), like the report's contacts.
fn switches(t: &[f64], x: &[bool], hold_s: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut up, mut down) = (Vec::new(), Vec::new());
    let mut state = x[0];
    let mut since: Option<f64> = None;
    for (k, &raw) in x.iter().enumerate() {
        if raw == state {
            since = None;
            continue;
        }
        let s = *since.get_or_insert(t[k]);
        if t[k] - s >= hold_s {
            if raw {
                up.push(s)
            } else {
                down.push(s)
            }
            state = raw;
            since = None;
        }
    }
    (up, down)
}

/// Mean lag (s) from each `cause` to the first `effect` after it, within `max` s.
fn mean_lag(cause: &[f64], effect: &[f64], max: f64) -> Option<f64> {
    let lags: Vec<f64> = cause
        .iter()
        .filter_map(|&c| effect.iter().find(|&&e| e >= c).map(|&e| e - c))
        .filter(|&l| l <= max)
        .collect();
    (!lags.is_empty()).then(|| lags.iter().sum::<f64>() / lags.len() as f64)
}

/// Claim S0-3: the extensor/flexor torque switching leads the support/swing switching by about
/// 60° of phase on flat ground. Measured over the second half of the run, every leg: N_Tr
/// turning positive (flexor) before lift-off, negative (extensor) before touch-down. Range
/// 30°..90°.
#[test]
fn torque_switching_leads_the_support_swing_switching() {
    let r = record(&[]);
    let t = &r["t"];
    let half = t.len() / 2;
    let feet = ["LF", "RF", "RH", "LH"]; // circuit legs 0..3
    let period = num(&sim(&[]), "period_s");
    let mut leads = Vec::new();
    for (i, foot) in feet.iter().enumerate() {
        let contact: Vec<bool> = r[&format!("contact_{foot}")][half..]
            .iter()
            .map(|&c| c > 0.5)
            .collect();
        let flexor: Vec<bool> = r[&format!("torque[{i}]")][half..]
            .iter()
            .map(|&n| n > 0.0)
            .collect();
        let tt = &t[half..];
        let (touchdown, liftoff) = switches(tt, &contact, 0.02);
        let (to_flexor, to_extensor) = switches(tt, &flexor, 0.005);
        for (cause, effect) in [(&to_flexor, &liftoff), (&to_extensor, &touchdown)] {
            if let Some(l) = mean_lag(cause, effect, period / 2.0) {
                leads.push(360.0 * l / period);
            }
        }
    }
    assert_eq!(leads.len(), 8, "a switch pair missing: {leads:?}");
    let mean = leads.iter().sum::<f64>() / leads.len() as f64;
    assert!(
        (30.0..=90.0).contains(&mean),
        "lead {mean:.1} degrees (per leg and switch: {leads:.1?})"
    );
}

/// The same run twice, and on the interpreter instead of the JIT: identical trajectories.
#[test]
fn a_simulated_walk_is_deterministic_on_both_backends() {
    let a = record(&["--duration", "5"]);
    let b = record(&["--duration", "5"]);
    let c = record(&["--duration", "5", "--backend", "interp"]);
    let bits = |r: &BTreeMap<String, Vec<f64>>| -> Vec<(String, Vec<u64>)> {
        r.iter()
            .map(|(k, v)| (k.clone(), v.iter().map(|x| x.to_bits()).collect()))
            .collect()
    };
    assert!(a["t"].len() == 5000, "{} ticks", a["t"].len());
    assert!(bits(&a) == bits(&b), "a rerun differs");
    assert!(
        bits(&a) == bits(&c),
        "the interpreter's run differs from the JIT's"
    );
}

/// `--sensor-fault PORT=VALUE@T` holds an input from T on: the record shows the held value from
/// the first tick at or after T, and the sensor's own before.
#[test]
fn a_sensor_fault_holds_the_input_from_its_time_on() {
    let r = record(&["--duration", "2", "--sensor-fault", "fz[0]=5@1"]);
    let (t, fz) = (&r["t"], &r["fz[0]"]);
    // The record's `t` is after the tick's physics: the tick at 1.0 s is the row with t = 1.001.
    let held: Vec<f64> = t
        .iter()
        .zip(fz)
        .filter(|(t, _)| **t > 1.0005)
        .map(|(_, f)| *f)
        .collect();
    assert!(
        !held.is_empty() && held.iter().all(|&f| f == 5.0),
        "{held:?}"
    );
    let before: Vec<f64> = t
        .iter()
        .zip(fz)
        .filter(|(t, _)| **t < 0.9995)
        .map(|(_, f)| *f)
        .collect();
    assert!(
        before.iter().any(|&f| f != 5.0),
        "the sensor was held before 1 s"
    );
}

/// Mistakes in a robot file or a command line are errors that say what to change.
#[test]
fn robot_file_and_flag_mistakes_are_clear_errors() {
    let robot = crate::support::root().join(ROBOT).display().to_string();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "sim",
            CIRCUIT,
            "--robot",
            robot.as_str(),
            "--duration",
            "0.1",
        ];
        args.extend_from_slice(extra);
        cli(&args)
    };
    let (code, _, err) = run(&["--terrain", "moon"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("unknown terrain `moon`; this robot has: flat, slope12, step3cm, undulating"),
        "{err}"
    );
    let (code, _, err) = run(&["--set", "dt=0.002"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("the circuit steps dt = 0.002 s but the robot's controller runs at 1000 Hz"),
        "{err}"
    );
    let (code, _, err) = run(&["--sensor-fault", "fz[0]=5"]);
    assert_eq!(code, 2);
    assert!(err.contains("expected PORT=VALUE@T"), "{err}");
    // A usage error (exit 2) naming the input, with the nearest names.
    let (code, _, err) = run(&["--sensor-fault", "knee=5@1"]);
    assert_eq!(code, 2);
    assert!(err.contains("the circuit has no input `knee`"), "{err}");
    let (code, _, err) = run(&["--set", "k_tsx=0"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no parameter `k_tsx`") && err.contains("k_tsr"),
        "{err}"
    );
    // A robot file whose rates do not divide.
    let dir = crate::support::scratch_dir("robot");
    let text = std::fs::read_to_string(&robot)
        .unwrap()
        .replace("physics_hz = 2000", "physics_hz = 2500");
    let bad = dir.join("robot.toml");
    std::fs::write(&bad, text).unwrap();
    let bad = bad.display().to_string();
    let (code, _, err) = cli(&["sim", CIRCUIT, "--robot", bad.as_str()]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("`physics_hz` (2500) must be a whole multiple of `control_hz` (1000)"),
        "{err}"
    );
}

#[test]
fn absurd_rates_in_a_robot_file_are_errors_not_crashes() {
    let robot = crate::support::root().join(ROBOT).display().to_string();
    let dir = crate::support::scratch_dir("rates");
    let text = std::fs::read_to_string(&robot).unwrap();
    for (from, to, says) in [
        (
            "control_hz = 1000",
            "control_hz = 1e-20",
            "`control_hz` must be between",
        ),
        (
            "physics_hz = 2000",
            "physics_hz = 1e300",
            "`physics_hz` must be between",
        ),
    ] {
        let bad = dir.join("robot.toml");
        std::fs::write(&bad, text.replace(from, to)).unwrap();
        let bad = bad.display().to_string();
        let (code, _, err) = cli(&["sim", CIRCUIT, "--robot", bad.as_str(), "--duration", "1"]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(says), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A robot file's `[params]` are set before the command line's `--set`, which overrides them:
/// `k_tsr = 0` in the file walks exactly as `--set k_tsr=0`, a note says the file set it, and a
/// name the circuit lacks is an error naming the file and the nearest parameter.
#[test]
fn a_robot_files_params_are_set_before_the_command_line() {
    let folder = crate::support::root().join("robots/quadruped");
    let text = std::fs::read_to_string(folder.join("robot.toml"))
        .unwrap()
        .replace(
            "\"quadruped.xml\"",
            &format!("{:?}", folder.join("quadruped.xml")),
        )
        .replace("\"terrain/", &format!("\"{}/terrain/", folder.display()));
    let dir = crate::support::scratch_dir("params");
    let write = |name: &str, params: &str| {
        let path = dir.join(name);
        std::fs::write(&path, format!("{text}\n[params]\n{params}\n")).unwrap();
        path.display().to_string()
    };
    let with_file = write("params.toml", "k_tsr = 0");
    let misspelt = write("misspelt.toml", "k_tsx = 0");
    let distance = |robot: &str, extra: &[&str]| {
        let mut args = vec![
            "sim",
            CIRCUIT,
            "--robot",
            robot,
            "--duration",
            "2",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
        (num(&v, "distance_m"), err)
    };
    let plain = crate::support::root().join(ROBOT).display().to_string();
    let (from_file, note) = distance(&with_file, &[]);
    assert!(
        note.contains("note: the robot file sets k_tsr = 0"),
        "{note}"
    );
    assert_eq!(from_file, distance(&plain, &["--set", "k_tsr=0"]).0);
    assert_ne!(from_file, distance(&plain, &[]).0);
    let overridden = distance(&with_file, &["--set", "k_tsr=0.5"]).0;
    assert_eq!(overridden, distance(&plain, &["--set", "k_tsr=0.5"]).0);
    let (code, _, err) = cli(&[
        "sim",
        CIRCUIT,
        "--robot",
        misspelt.as_str(),
        "--duration",
        "1",
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(code, 1);
    assert!(
        err.contains(
            "misspelt.toml`: `[params]` sets `k_tsx = 0`: the circuit has no such parameter"
        ) && err.contains("did you mean `k_tsr`"),
        "{err}"
    );
}
