//! DACBOT's claims as rates over a family of perturbed robots (issue 29, docs/models.md §3.7,
//! robots/dacbot/README.md "Claims as rates").
//!
//! Family F: mass × 0.85..1.15, friction × 0.6..1.6, motor strength × 0.85..1.15, start height
//! 0..1 cm above the ground, drawn per trial; the robot files' sensor models (potentiometers
//! through a 12-bit ADC, piezo foot switches as ADC counts with noise), each trial its own
//! noise. The body's model values (ankle spring and damper, motor constants, the boom) were
//! tuned with `scripts/tune-dacbot.py` on the training seeds (campaign seed 1000); every
//! campaign here runs on campaign seed 2000, which the tuning never saw. Small campaigns keep
//! the suite short; the 100-trial figures (seed 3000) are in the README and the closing note of
//! issue 29. Every bound is the issue's, chosen from the paper before the runs.

use super::campaign::{Campaign, campaign};

const REFLEX: &str = "circuits/robots/dacbot_reflex.circuit";
const COMBINED: &str = "circuits/robots/dacbot.circuit";
const BOOM: &str = "robots/dacbot/robot.toml";
const TREADMILL: &str = "robots/dacbot/treadmill.toml";
/// Held out: the tuning ran on campaign seed 1000.
const SEED: &str = "2000";
const FAMILY: [&str; 8] = [
    "--vary",
    "mass=0.85..1.15",
    "--vary",
    "friction=0.6..1.6",
    "--vary",
    "strength=0.85..1.15",
    "--vary",
    "height0=0..0.01",
];
/// The claim's walk: no fall, ≥ 4 m in 30 s, no foot on the ground in at most 5 % of ticks,
/// each foot's duty 0.45–0.70, the right foot lifting off 0.5 ± 0.1 cycle after the left.
const WALK: &str = "!fell && distance_m >= 4 && flight_share <= 0.05 && duty_left >= 0.45 && \
                    duty_left <= 0.7 && duty_right >= 0.45 && duty_right <= 0.7 && \
                    phase_right >= 0.4 && phase_right <= 0.6";

fn family(name: &str, circuit: &str, robot: &str, trials: usize, args: &[&str]) -> Campaign {
    let mut argv: Vec<&str> = FAMILY.to_vec();
    argv.extend_from_slice(args);
    campaign(
        &format!("dacbot-{name}"),
        circuit,
        robot,
        trials,
        SEED,
        &argv,
    )
}

/// The combined controller with its CPG in play (`use_cpg = 1`) on the boom, a foot switch
/// dead from a time on (`fault`: `PORT=VALUE@T`), over the family.
fn combined_with_fault(
    name: &str,
    trials: usize,
    seconds: &str,
    fault: &str,
    success: &str,
) -> Campaign {
    family(
        name,
        COMBINED,
        BOOM,
        trials,
        &[
            "--duration",
            seconds,
            "--set",
            "use_cpg=1",
            "--sensor-fault",
            fault,
            "--success",
            success,
        ],
    )
}

/// Reflex-only control on the boom (S2 §2.1, §3.6) walks in ≥ 95 % of the family: the walk of
/// [`WALK`] (a walk, not a hopping run).
#[test]
fn the_reflex_walk_holds_over_the_family() {
    let n = 20;
    let c = family(
        "walk",
        REFLEX,
        BOOM,
        n,
        &["--duration", "30", "--success", WALK],
    );
    assert!(
        c.successes() as f64 >= 0.95 * n as f64,
        "walked in {} of {n}: {}",
        c.successes(),
        c.summary
    );
}

/// Claim S2-4 on the treadmill (the boom holds the robot over the belt, `treadmill.toml`), the
/// combined controller before any switch (`use_cpg = 0`: the reflexes walk, the CPG adapts to
/// the left hip): the stepping rate, from the hip's oscillation, rises with the belt's speed
/// (0.09 / 0.15 / 0.23 m/s) in ≥ 90 % of the family, each trial being the same robot at the
/// three speeds, and in the median; and the CPG tracks it at every speed: over the last 10 s
/// its frequency is the hip's within ±5 % (claim 2's lock band, `dacbot.circuit`).
///
/// Not asserted, a miss (README "Claims as rates"): the paper's 6 / 7 / 8 cycles per 300 steps
/// ±25 %. Held at the boom, the stance foot moves back with the belt, so rate × stride = belt
/// speed: the paper's figures mean strides of 4.5–8.6 cm per cycle; this body's hips swing
/// through their ±24° stops (13–20 cm), and it steps 2.2 / 2.8 / 3.5 times per 300 steps
/// (medians).
#[test]
fn on_the_treadmill_the_rate_rises_with_the_belt_and_the_cpg_tracks_it() {
    let n = 12;
    let mut rates = Vec::new();
    for belt in ["-0.09", "-0.15", "-0.23"] {
        let fixed = format!("actuator/belt={belt}");
        let c = family(
            &format!("belt{belt}"),
            COMBINED,
            TREADMILL,
            n,
            &["--duration", "40", "--fixed", &fixed, "--success", "!fell"],
        );
        assert_eq!(c.successes(), n, "belt {belt} m/s: fell: {}", c.summary);
        let hip = c.column("joint_cycles_per_300_ticks");
        // The CPG's frequency from the record of two of the trials, replayed.
        for (row, &hip_rate) in c.arm("base").zip(&hip).take(2) {
            let replay: Vec<&str> = row["replay"].split(' ').skip(1).collect();
            let r = replay_recorded(&replay);
            let f = &r["cpg_freq"];
            let last = &f[f.len() - 1000..];
            let cpg = 300.0 * last.iter().sum::<f64>() / last.len() as f64;
            assert!(
                (cpg / hip_rate - 1.0).abs() <= 0.05,
                "belt {belt} m/s: the CPG at {cpg:.2} cycles per 300 steps, the hip at \
                 {hip_rate:.2}: {}",
                row["replay"]
            );
        }
        rates.push(hip);
    }
    let m: Vec<f64> = rates
        .iter()
        .map(|r| spinal_lab::stats::quantile(r, 0.5).unwrap())
        .collect();
    assert!(
        m[0] < m[1] && m[1] < m[2],
        "median cycles per 300 steps {m:?}"
    );
    let rising = (0..n)
        .filter(|&k| rates[0][k] < rates[1][k] && rates[1][k] < rates[2][k])
        .count();
    assert!(
        rising as f64 >= 0.9 * n as f64,
        "the rate rose with the belt in {rising} of {n} robots: {rates:?}"
    );
}

/// A trial's replay line (`sim CIRCUIT --robot ROBOT ...`, after `spinal`) run with
/// `--record`: the record's columns.
fn replay_recorded(args: &[&str]) -> std::collections::BTreeMap<String, Vec<f64>> {
    assert_eq!(
        (args[0], args[2]),
        ("sim", "--robot"),
        "not a replay line: {args:?}"
    );
    let (_, r) = super::sim_run(args[1], args[3], &args[4..], true);
    r.expect("a record")
}

/// The enable unit (§3.5, the adaptation rule of `dacbot.circuit`) never switches to a CPG
/// that has not adapted: a left foot switch dead "in the air" (4095) at 10 s, before the
/// earliest switch (20 s), stalls the reflexes, the robot stands, and no trial switches — the
/// report's `onsets_enable` is 0 in every one. Before the rule, the unit fired at 20.01 s on
/// two ≈ 0 V commands and the CPG then sent 0 V forever.
#[test]
fn a_switch_dead_before_adaptation_stops_the_robot_and_nothing_switches() {
    let n = 8;
    let c = combined_with_fault(
        "dead-early",
        n,
        "40",
        "piezo_l=4095@10",
        "onsets_enable == 0 && distance_after_fault_m < 0.5",
    );
    assert_eq!(
        c.successes(),
        n,
        "switched or walked on: enable onsets {:?}, metres after the fault {:?}",
        c.column("onsets_enable"),
        c.column("distance_after_fault_m")
    );
}

/// A foot switch stuck "on the ground" (2048) at 10 s: the reflex controller does not stop but
/// degrades from a walk to a hopping run, paired against the intact sensor on the same robots
/// (the runs are identical up to 10 s). The combined controller, which locks to that rhythm
/// and switches after 20 s, keeps walking in ≥ 90 % (≥ 4 m in the 30 s after the fault, no
/// fall).
#[test]
fn a_switch_stuck_on_the_ground_degrades_the_reflexes_and_the_cpg_walks_on() {
    let n = 8;
    let intact = family("ground-intact", REFLEX, BOOM, n, &["--duration", "40"]);
    let stuck = family(
        "ground-reflex",
        REFLEX,
        BOOM,
        n,
        &["--duration", "40", "--sensor-fault", "piezo_l=2048@10"],
    );
    // Paired on the same robots (identical up to 10 s): with the switch stuck on the ground
    // the robot runs on but hops — its flight share (no foot down) rises in every pair, and is
    // above the walk's 5 % in ≥ 90 % (100 trials, seed 3000: risen in 100, above 5 % in 96,
    // median 12.6 % against ≤ 3.9 % intact; 90 of 100 went farther, median +9.0 m in 40 s).
    let (fa, fb) = (intact.column("flight_share"), stuck.column("flight_share"));
    let risen = (0..n).filter(|&k| fb[k] > fa[k]).count();
    let hopping = fb.iter().filter(|&&f| f > 0.05).count();
    assert!(
        risen == n && hopping as f64 >= 0.9 * n as f64,
        "flight share {fa:?} intact, {fb:?} with the switch stuck on the ground"
    );
    let combined = combined_with_fault(
        "ground-combined",
        n,
        "40",
        "piezo_l=2048@10",
        "!fell && onsets_enable == 1 && distance_after_fault_m >= 4",
    );
    assert!(
        combined.successes() as f64 >= 0.9 * n as f64,
        "the combined controller walked on in {} of {n}: {:?}",
        combined.successes(),
        combined.column("distance_after_fault_m")
    );
}

/// Claim S2-3, combined side, over the family: a foot switch that dies after the switch (at
/// 32 s; the unit switches at 20–30 s), stuck either way, changes nothing — the CPG reads no
/// foot sensor: the robot walks on (≥ 3 m in the 13 s after the fault, no fall) in ≥ 90 %.
#[test]
fn a_switch_dead_after_the_switch_changes_nothing_either_way() {
    let n = 10;
    for stuck in ["4095", "2048"] {
        let fault = format!("piezo_l={stuck}@32");
        let c = combined_with_fault(
            &format!("dead-late-{stuck}"),
            n,
            "45",
            &fault,
            "!fell && first_onset_s_enable <= 30 && distance_after_fault_m >= 3",
        );
        assert!(
            c.successes() as f64 >= 0.9 * n as f64,
            "stuck at {stuck}: walked on in {} of {n}: switched at {:?}, metres after {:?}",
            c.successes(),
            c.column("first_onset_s_enable"),
            c.column("distance_after_fault_m")
        );
    }
}
