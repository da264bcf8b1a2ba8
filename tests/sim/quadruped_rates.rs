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

use super::campaign::Campaign;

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

fn campaign(name: &str, args: &[&str]) -> Campaign {
    let mut argv: Vec<&str> = FAMILY.to_vec();
    argv.extend_from_slice(args);
    super::campaign::campaign(
        &format!("q-rates-{name}"),
        CIRCUIT,
        "robots/quadruped/robot.toml",
        TRIALS,
        SEED,
        &argv,
    )
}

/// Flat ground, 20 s (S0-1, S0-2): walks (no fall, body clear of the ground, ≥ 5 m) in ≥ 95 %
/// of the family, and every trial that walks trots (lift-off phases after LF: RF and LH within
/// ±0.15 cycle of 0.5, RH within ±0.15 of 0). The stumble detector fires at most once per 20 s
/// in every trial that walks (item 2: there is no obstacle on flat ground; a robot that failed
/// and lies on its belly kicks its legs against the ground, which is no stumble of a walk).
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
    for r in c.arm("base").filter(|r| r["success"] == "1") {
        assert!(
            Campaign::num(r, "onsets_stumbling") <= 1.0,
            "{} flexor responses on flat ground in 20 s: {}",
            r["onsets_stumbling"],
            r["replay"]
        );
    }
}

// Claims of the issue NOT reproduced by this controller on this plant (measured on these seeds,
// 32 trials; robots/quadruped/README.md "Claims as rates" has the runs and what was tried). No
// test asserts them until the robot meets them; the bounds stay the issue's:
// * `rough:rms=0.01`, 20 s: upright in 2 of 32 (6.2 %); with k_tsr halved 1 of 32 (McNemar
//   p = 1: nothing to compare). The issue asks for a paired difference with p < 0.01.
// * `rough:rms=0.01`, 60 s: 0 of 32 upright (bound: ≥ 80 %).
// * `steps:height=0.03`: 0 of 32 cross 5 m, with the flexor response or without (bound: ≥ 85 %,
//   30 points above k_fr = 0). The swing foot hits the first step again and again; the
//   detector fires at those hits (the test below), but the response does not lift the foot
//   over the step.
// * `slope:deg=12` (S0-4): 0 of 32 climb 2 m onto the slope, 0 of 32 with k_vsr = 0 (bound:
//   ≥ 80 %, and fewer without the response).
// * A push of 15 N: forwards 28 of 32 here but 78 of 100 on seed 3000, backwards 25 of 32 and
//   77 of 100. 12 N is the largest tried that both directions survive in ≥ 80 % (the issue:
//   "or the largest the robot survives; state it").

/// A push of 12 N for 0.1 s at t = 8 s, forward and backward (15 N is survived in 77–78 % of
/// 100, above): survived in ≥ 80 % of the family each way.
#[test]
fn pushes_of_12_newtons_either_way() {
    for push in ["push=12@8:0.1", "push=-12@8:0.1"] {
        let c = campaign(
            push,
            &["--duration", "20", "--model", push, "--success", UPRIGHT],
        );
        assert!(c.rate() >= 0.8, "{push}: {}", c.summary);
    }
}

/// The front faces of a `steps:` terrain as (x, height), from the terrain the run builds.
fn step_faces(spec: &str, seed: u64) -> Vec<(f64, f64)> {
    let p = spinal_sim::terrain_gen::parse(spec, seed)
        .expect("a procedural terrain")
        .expect("valid");
    let xml = spinal_sim::terrain_gen::xml(&p);
    let attr = |line: &str, name: &str| -> Vec<f64> {
        let at = line.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
        let end = at + line[at..].find('"').unwrap();
        line[at..end]
            .split(' ')
            .map(|x| x.parse().unwrap())
            .collect()
    };
    xml.lines()
        .filter(|l| l.contains("name=\"step"))
        .map(|l| {
            let (size, pos) = (attr(l, "size"), attr(l, "pos"));
            (pos[0] - size[0], 2.0 * size[2])
        })
        .collect()
}

/// Item 2: the stumble detector fires at stumbles. On `steps:height=0.03` (heights 1.5–4.5 cm),
/// an encounter is a foot touching a step's front face below its top (its centre within a few
/// millimetres of a foot radius in front of the face) while the leg is in swing (N_Tr > 0 when
/// the touch starts); the detector has fired at it if that leg's flexor response starts within
/// 20 ms before to 60 ms after the touch. Over six robots (sensor noise on, seeds 11–16, which
/// the tuning never saw) it fires at ≥ 90 % of encounters.
#[test]
fn the_stumble_detector_fires_when_a_swinging_foot_hits_a_step() {
    const FOOT_RADIUS: f64 = 0.0184;
    // Circuit legs 0..3 are LF, RF, RH, LH (kimura_quadruped.circuit).
    const LEGS: [&str; 4] = ["LF", "RF", "RH", "LH"];
    let (mut encounters, mut fired) = (0usize, 0usize);
    for seed in 11..=16u64 {
        let seed_arg = format!("seed={seed}");
        let (_, rec) = super::sim_run(
            CIRCUIT,
            "robots/quadruped/robot.toml",
            &[
                "--terrain",
                "steps:height=0.03",
                "--duration",
                "20",
                "--model",
                &seed_arg,
            ],
            true,
        );
        let rec = rec.unwrap();
        let faces = step_faces("steps:height=0.03", seed);
        for (i, leg) in LEGS.iter().enumerate() {
            let (x, z) = (&rec[&format!("{leg}_x")], &rec[&format!("{leg}_z")]);
            let contact = &rec[&format!("contact_{leg}")];
            let torque = &rec[&format!("torque[{i}]")];
            let flag = &rec[&format!("stumbling[{i}]")];
            let at_face = |k: usize| {
                contact[k] == 1.0
                    && faces.iter().any(|&(face, h)| {
                        let gap = face - FOOT_RADIUS - x[k];
                        (-0.006..=0.004).contains(&gap) && z[k] < h
                    })
            };
            let n = x.len();
            let mut k = 0;
            while k < n {
                if !at_face(k) {
                    k += 1;
                    continue;
                }
                let start = k;
                while k < n && at_face(k) {
                    k += 1;
                }
                if torque[start] > 0.0 {
                    encounters += 1;
                    let window = start.saturating_sub(20)..(k + 60).min(n);
                    if flag[window].iter().any(|&f| f > 0.5) {
                        fired += 1;
                    }
                }
            }
        }
    }
    println!("swing encounters with a step face: {encounters}, the detector fired at {fired}");
    assert!(encounters >= 30, "only {encounters} encounters");
    assert!(
        fired as f64 >= 0.9 * encounters as f64,
        "fired at {fired} of {encounters} encounters"
    );
}
