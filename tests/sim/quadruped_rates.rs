//! Kimura's quadruped claims as success rates over a family of perturbed robots (issue 28,
//! docs/models.md §1.8, robots/quadruped/README.md "Claims as rates").
//!
//! Family F: mass × 0.85..1.15, friction × 0.6..1.6, motor strength × 0.85..1.15, start pitch
//! ±0.05 rad, drawn per trial; the robot file's sensor models (encoders, MEMS gyro and
//! accelerometer, force sensors) with each trial's own noise. The controller's parameters were
//! tuned with `spinal tune` on the training seeds (campaign seed 1000); every campaign here
//! runs on campaign seed 2000, which the tuning never saw. 32 trials per claim keep the suite
//! short; the 100-trial figures (seed 3000) are in the README and the closing note of issue 28.
//! Every bound is the issue's, chosen from the paper before the runs.

use crate::support::{cli, root, scratch_dir};

const CIRCUIT: &str = "circuits/robots/kimura_quadruped.circuit";
/// Held out: the tuning ran on campaign seed 1000.
const SEED: &str = "2000";
const TRIALS: usize = 32;
const FAMILY: [&str; 8] = [
    "--vary",
    "mass=0.85..1.15",
    "--vary",
    "friction=0.6..1.6",
    "--vary",
    "strength=0.85..1.15",
    "--vary",
    "pitch0=-0.05..0.05",
];
/// Walks: no fall, the body never on the ground.
const UPRIGHT: &str = "!fell && body_contact_s == 0";

/// One campaign's summary (`--json`) and its table (`--out`), by column.
struct Campaign {
    summary: serde_json::Value,
    rows: Vec<std::collections::BTreeMap<String, String>>,
}

impl Campaign {
    fn rate(&self) -> f64 {
        self.summary["base"]["rate"].as_f64().unwrap()
    }
    fn arm_rate(&self, arm: &str) -> f64 {
        self.summary[arm]["rate"].as_f64().unwrap()
    }
    fn mcnemar_p(&self) -> f64 {
        self.summary["paired"]["mcnemar_p"].as_f64().unwrap()
    }
    fn num(row: &std::collections::BTreeMap<String, String>, k: &str) -> f64 {
        row[k].parse().unwrap_or(f64::NAN)
    }
    /// The rows of one arm (`base` or `compare`).
    fn arm(&self, arm: &str) -> impl Iterator<Item = &std::collections::BTreeMap<String, String>> {
        self.rows.iter().filter(move |r| r["arm"] == arm)
    }
}

fn campaign(name: &str, args: &[&str]) -> Campaign {
    let robot = root().join("robots/quadruped/robot.toml");
    let out = scratch_dir(&format!("q-rates-{name}")).join("trials.csv");
    let trials = TRIALS.to_string();
    let mut argv = vec![
        "trials",
        CIRCUIT,
        "--robot",
        robot.to_str().unwrap(),
        "--trials",
        &trials,
        "--seed",
        SEED,
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    argv.extend_from_slice(&FAMILY);
    argv.extend_from_slice(args);
    let (code, text, err) = cli(&argv);
    assert_eq!(code, 0, "{text}{err}");
    let summary: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows = lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .map(|(h, x)| (h.to_string(), x.to_string()))
                .collect()
        })
        .collect();
    println!("{name}:\n{text}");
    Campaign { summary, rows }
}

/// Flat ground, 20 s (S0-1, S0-2): walks (no fall, body clear of the ground, ≥ 5 m) in ≥ 95 %
/// of the family, and every trial that walks trots (lift-off phases after LF: RF and LH within
/// ±0.15 cycle of 0.5, RH within ±0.15 of 0). The stumble detector fires at most once per 20 s
/// in every trial (item 2: there is no obstacle on flat ground).
#[test]
fn on_flat_ground_the_family_walks_in_a_trot_without_false_stumbles() {
    let trot = "phase_RF >= 0.35 && phase_RF <= 0.65 && phase_LH >= 0.35 && phase_LH <= 0.65 \
                && (phase_RH <= 0.15 || phase_RH >= 0.85)";
    let walk = format!("{UPRIGHT} && distance_m >= 5");
    let both = format!("{walk} && {trot}");
    let c = campaign(
        "flat",
        &["--duration", "20", "--terrain", "flat", "--success", &both],
    );
    let walked = c
        .arm("base")
        .filter(|r| {
            r["fell"] == "0"
                && Campaign::num(r, "body_contact_s") == 0.0
                && Campaign::num(r, "distance_m") >= 5.0
        })
        .count();
    assert!(
        walked as f64 >= 0.95 * TRIALS as f64,
        "walked in {walked} of {TRIALS}"
    );
    let trotted = c.arm("base").filter(|r| r["success"] == "1").count();
    assert_eq!(trotted, walked, "every trial that walks trots");
    for r in c.arm("base") {
        assert!(
            Campaign::num(r, "onsets_stumbling") <= 1.0,
            "{} flexor responses on flat ground in 20 s: {}",
            r["onsets_stumbling"],
            r["replay"]
        );
    }
}

/// `rough:rms=0.01`, 20 s: with the tonic stretch reflex halved (k_tsr / 2, not zeroed) the
/// robot walks measurably worse on the same robots (paired, McNemar p < 0.01); the stumble
/// detector fires at most once in 20 s in every trial that stays upright (no obstacles).
#[test]
fn on_rough_ground_a_halved_stretch_reflex_walks_worse_on_the_same_robots() {
    let half = format!("k_tsr={}", tuned("k_tsr") / 2.0);
    let c = campaign(
        "rough-tsr",
        &[
            "--duration",
            "20",
            "--terrain",
            "rough:rms=0.01",
            "--success",
            UPRIGHT,
            "--compare",
            &half,
        ],
    );
    assert!(c.mcnemar_p() < 0.01, "{}", c.summary);
    assert!(c.rate() > c.arm_rate("compared"), "{}", c.summary);
    for r in c.arm("base").filter(|r| r["success"] == "1") {
        assert!(
            Campaign::num(r, "onsets_stumbling") <= 1.0,
            "{} flexor responses on rough ground in 20 s: {}",
            r["onsets_stumbling"],
            r["replay"]
        );
    }
}

/// `rough:rms=0.01` for 60 s: upright in ≥ 80 % of the family.
#[test]
fn a_minute_on_rough_ground() {
    let c = campaign(
        "rough-60",
        &[
            "--duration",
            "60",
            "--terrain",
            "rough:rms=0.01",
            "--success",
            UPRIGHT,
        ],
    );
    assert!(c.rate() >= 0.8, "{}", c.summary);
}

/// A push of 15 N for 0.1 s at t = 8 s, forward and backward (the size): survived in
/// ≥ 80 % of the family each way.
#[test]
fn pushes_of_15_newtons_either_way() {
    for push in ["push=15@8:0.1", "push=-15@8:0.1"] {
        let c = campaign(
            push,
            &["--duration", "20", "--model", push, "--success", UPRIGHT],
        );
        assert!(c.rate() >= 0.8, "{push}: {}", c.summary);
    }
}

/// The circuit's default of a parameter (the tuned controller).
fn tuned(name: &str) -> f64 {
    let text = std::fs::read_to_string(root().join(CIRCUIT)).unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("param {name} = ")))
        .unwrap_or_else(|| panic!("no param {name}"));
    line.split('=')
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}
