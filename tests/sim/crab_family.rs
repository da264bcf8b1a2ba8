//! The crab's claims as rates over a family of perturbed robots (issue 30, docs/models.md §2.6,
//! robots/crab/README.md "Claims as rates").
//!
//! Family F: mass × 0.85..1.15, friction × 0.6..1.6, servo strength × 0.85..1.15, start pitch
//! and roll ±0.05 rad, drawn per trial; the robot file's sensor models (touch forces in 0.05 N
//! steps, a MEMS IMU's attitude with noise, bias and delay), each trial its own noise; the
//! servos are the robot file's Dynamixel XM430-W350 models. Terrains are families too: every
//! trial meets its own books (`books:`) or pit (`pit:`). Tuning ran on campaign seed 1000;
//! every campaign here runs on campaign seed 2000, which it never saw. Small campaigns keep the
//! suite short; the 100-trial figures (seed 3000) are in the README. Every bound is the
//! issue's, chosen before the runs.

use super::campaign::{Campaign, campaign};
use super::crab::table_phase;

const CIRCUIT: &str = "circuits/robots/crab_hexapod.circuit";
const ROBOT: &str = "robots/crab/robot.toml";
/// Held out: the tuning ran on campaign seed 1000.
const SEED: &str = "2000";
const FAMILY: [&str; 10] = [
    "--vary",
    "mass=0.85..1.15",
    "--vary",
    "friction=0.6..1.6",
    "--vary",
    "strength=0.85..1.15",
    "--vary",
    "pitch0=-0.05..0.05",
    "--vary",
    "roll0=-0.05..0.05",
];

fn family(name: &str, trials: usize, args: &[&str]) -> Campaign {
    let mut argv: Vec<&str> = FAMILY.to_vec();
    argv.extend_from_slice(args);
    campaign(&format!("crab-{name}"), CIRCUIT, ROBOT, trials, SEED, &argv)
}

/// `phase_legN` within `tol` of `c` on the circle of phases, as a `--success` term.
fn phase_near(name: &str, c: f64, tol: f64) -> String {
    let (lo, hi) = (c - tol, c + tol);
    if lo < 0.0 {
        format!("({name} >= {:.4} || {name} <= {hi:.4})", lo + 1.0)
    } else if hi > 1.0 {
        format!("({name} >= {lo:.4} || {name} <= {:.4})", hi - 1.0)
    } else {
        format!("{name} >= {lo:.4} && {name} <= {hi:.4}")
    }
}

/// The gait of `beta` as tests/sim/crab.rs bounds it on the nominal robot: no fall, the period
/// within 1 % of the open-loop one, every duty in beta − 0.03..beta + 0.10, every lift-off
/// phase (after leg 6's) within 0.06 cycles of the §2.2 table (which fixes the swing order).
fn gait_of(beta: f64, period: f64) -> String {
    let mut terms = vec![
        "!fell".to_string(),
        format!("period_s >= {:.4}", period * 0.99),
        format!("period_s <= {:.4}", period * 1.01),
    ];
    for leg in 1..=6 {
        terms.push(format!("duty_leg{leg} >= {:.4}", beta - 0.03));
        terms.push(format!("duty_leg{leg} <= {:.4}", beta + 0.10));
    }
    for leg in 1..=5 {
        terms.push(phase_near(
            &format!("phase_leg{leg}"),
            table_phase(beta, leg),
            0.06,
        ));
    }
    terms.join(" && ")
}

/// Claims 1, 2 and 4's gait table over the family: at every beta the period, the order (the
/// phases) and the duty hold in ≥ 95 % of the robots (20 s on flat ground, as crab.rs).
#[test]
fn the_beta_table_holds_over_the_family() {
    let n = 10;
    for (beta, period) in [
        (0.5, 1.000),
        (2.0 / 3.0, 1.496),
        (0.75, 1.985),
        (5.0 / 6.0, 2.952),
    ] {
        let set = format!("beta={beta:?}");
        let gait = gait_of(beta, period);
        let c = family(
            &format!("beta-{beta:.3}"),
            n,
            &["--duration", "20", "--set", &set, "--success", &gait],
        );
        assert!(
            c.successes() as f64 >= 0.95 * n as f64,
            "beta {beta}: the gait held in {} of {n}: {}",
            c.successes(),
            c.summary
        );
    }
}

/// The books as a family (`books:count=3`: three books 1–3 cm thick at random places and
/// angles, their own in every trial), 35 s, paired with the reflexes off on the same robots and
/// layouts. What holds over the family (robots/crab/README.md, 100 trials): the reflexes keep
/// every robot walking over the books, where the plain gait stalls at a book's edge in about a
/// fifth of them (0 of 100 against 21 of 100 under 0.5 m), and neither falls. The issue's
/// on-course rate (≥ 80 %, 30 points above reflexes off) is a miss, reported there, not
/// asserted.
#[test]
fn on_the_books_the_reflexes_keep_every_robot_walking() {
    let n = 12;
    let c = family(
        "books",
        n,
        &[
            "--duration",
            "35",
            "--terrain",
            "books:count=3",
            "--compare",
            "reflexes=0",
            "--column",
            "pitch_std_rad",
        ],
    );
    for arm in ["base", "compare"] {
        assert!(
            c.arm(arm).all(|r| r["fell"] == "0"),
            "{arm}: a fall: {}",
            c.summary
        );
    }
    let walked = c.column("distance_m");
    assert!(
        walked.iter().all(|&d| d >= 0.5),
        "with the reflexes a robot stalled: {walked:?}"
    );
}

/// The pit family (`pit:min=0.015,max=0.03`: a gap 9.6–14.4 cm wide and 1.5–3 cm deep across
/// the path, starting 0.35–0.5 m ahead, its own in every trial), 30 s: the descending reflex
/// (§2.5 item 2) finds ground in ≥ 90 % of the leg encounters, pooled over the campaign (an
/// encounter is a leg hanging over the pit, `onsets_pit_hang`; found ground is a descent that
/// ended on a touch, `onsets_descent_found`), and never gives up.
#[test]
fn the_pit_reflex_finds_ground_over_the_family() {
    let n = 10;
    let c = family(
        "pit",
        n,
        &["--duration", "30", "--terrain", "pit:min=0.015,max=0.03"],
    );
    let hangs: f64 = c.column("onsets_pit_hang").iter().sum();
    let found: f64 = c.column("onsets_descent_found").iter().sum();
    let gave_up: f64 = c.column("onsets_descent_gave_up").iter().sum();
    assert!(hangs >= n as f64, "{hangs} encounters in {n} runs");
    assert!(
        found >= 0.9 * hangs && gave_up == 0.0,
        "of {hangs} encounters the descent found ground in {found} and gave up in {gave_up}: {}",
        c.summary
    );
}

/// One dead touch sensor from 5 s on, on flat ground (30 s), paired with the intact robot on
/// the same seeds. Stuck "in the air" (0 N): leg 1's sensor is taken for dead (`sensor_dead`)
/// and the leg walks the plain gait; the distance is within 15 % of the intact robot's in
/// ≥ 90 % of the robots (100 trials: 94). Stuck "on the ground" (20 N): neither reflex fires
/// again and no robot stalls (every one keeps at least half the intact distance; 100 trials:
/// 0.65 at worst); within 15 % is a miss there (63 of 100, README), not asserted.
#[test]
fn a_dead_touch_sensor_degrades_to_the_plain_gait() {
    let n = 10;
    let intact = family("intact", n, &["--duration", "30"]);
    let base = intact.column("distance_m");
    let ratios = |fault: &str, name: &str| -> Vec<f64> {
        let c = family(
            &format!("dead-{name}"),
            n,
            &["--duration", "30", "--sensor-fault", fault],
        );
        if name == "air" {
            let dead = c.column("onsets_sensor_dead");
            assert!(
                dead.iter().all(|&k| k >= 1.0),
                "never taken for dead: {dead:?}"
            );
        }
        assert!(c.arm("base").all(|r| r["fell"] == "0"), "{}", c.summary);
        c.column("distance_m")
            .iter()
            .zip(&base)
            .map(|(d, b)| d / b)
            .collect()
    };
    let air = ratios("touch[0]=0@5", "air");
    let kept = air.iter().filter(|&&r| r >= 0.85).count();
    assert!(
        kept as f64 >= 0.9 * n as f64,
        "stuck in the air: within 15 % of the intact distance in {kept} of {n}: {air:?}"
    );
    let ground = ratios("touch[0]=20@5", "ground");
    assert!(
        ground.iter().all(|&r| r >= 0.5),
        "stuck on the ground, a robot stalled: {ground:?}"
    );
}
