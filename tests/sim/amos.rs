//! The AMOS-WD06-like hexapod in MuJoCo (docs/models.md §4.10, claims 3, 5, 8 and 9), through
//! `spinal sim` as a user runs it. Ranges come from §4.6 and §4.10 with tolerances chosen from
//! the mechanism (stated at each); robots/amos/README.md gives the measured numbers.

use std::collections::BTreeMap;

const CIRCUIT: &str = "circuits/robots/amos.circuit";
const ROBOT: &str = "robots/amos/robot.toml";

fn sim(extra: &[&str]) -> (serde_json::Value, BTreeMap<String, Vec<f64>>) {
    let (v, rec) = super::sim_run(CIRCUIT, ROBOT, extra, true);
    (v, rec.expect("a record"))
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

fn fell(v: &serde_json::Value) -> bool {
    v["fell"].as_bool().expect("fell")
}

fn phase_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// Claim 3 from the foot contacts: p = 4, 5, 6 and 9 (forced; foothold search on) give the
/// tripod, the tetrapod-like three pairs, the transition gait (ipsilateral lag 18/78 = 0.23,
/// §4.6) and the wave. Each foot lifts off where the delay lines put its
/// leg (§4.6: R0 2 tau, R1 tau, R2 0, L0 2 tau + tau_l, L1 tau + tau_l, L2 tau_l over the period
/// p(2p + 1); phases relative to R0, within 0.05 of a cycle), its duty factor is the stance
/// share 1 - 1/p of claim 4 within 0.05 (touch-down and lift-off lag the CTr command), the
/// period is p(2p + 1) steps of 26 ms within 1 %, and the speed falls from tripod to wave.
#[test]
fn the_period_p_sets_the_gait() {
    let (tau, tau_l) = (18.0, 54.0);
    let delay = [
        ("R0", 2.0 * tau),
        ("R1", tau),
        ("R2", 0.0),
        ("L0", 2.0 * tau + tau_l),
        ("L1", tau + tau_l),
        ("L2", tau_l),
    ];
    let mut last_speed = f64::INFINITY;
    for p in [4.0, 5.0, 6.0, 9.0] {
        let set = format!("force_p={p}");
        let (v, _) = sim(&["--duration", "40", "--set", &set]);
        assert!(!fell(&v), "p {p}: fell: {v}");
        let steps = p * (2.0 * p + 1.0);
        let period = num(&v, "period_s");
        assert!(
            (period - steps * 0.026).abs() / (steps * 0.026) < 0.01,
            "p {p}: period {period}: {v}"
        );
        for (leg, d) in delay {
            let want = ((d - 2.0 * tau) / steps).rem_euclid(1.0);
            let ph = v["phase"][leg].as_f64().unwrap();
            assert!(
                phase_gap(ph, want) <= 0.05,
                "p {p}: {leg} lifts off at {ph}, the delays say {want}: {v}"
            );
            let duty = v["duty"][leg].as_f64().unwrap();
            assert!(
                (duty - (1.0 - 1.0 / p)).abs() <= 0.05,
                "p {p}: {leg} duty {duty}: {v}"
            );
        }
        let speed = num(&v, "mean_speed_mps");
        assert!(speed > 0.0 && speed < last_speed, "p {p}: {speed} m/s: {v}");
        last_speed = speed;
    }
}

/// Claim 5 on the robot: inverting the VRN inputs (drive = -1) walks it backwards, here with the
/// tripod (at least 1 m back in 30 s, no fall).
#[test]
fn a_reversed_vrn_input_walks_backwards() {
    let (v, _) = sim(&[
        "--duration",
        "30",
        "--set",
        "force_p=4",
        "--set",
        "drive=-1",
    ]);
    assert!(!fell(&v), "fell: {v}");
    assert!(num(&v, "distance_m") < -1.0, "{v}");
}

/// Obstacle avoidance: facing the wall (its face at x = 1.2 m), the MRC turns the robot away
/// (a yaw change of more than 1 rad, about 60 degrees) before it touches it: no fall (a torso
/// touch counts as one), the front rangefinders never closer than 0.1 m, the torso centre never
/// past x = 0.95 m (0.25 m short of the face: half the body and a leg's reach).
#[test]
fn the_mrc_turns_away_from_a_wall() {
    let (v, rec) = sim(&["--duration", "40", "--terrain", "wall"]);
    assert!(!fell(&v), "fell: {v}");
    assert!(num(&v, "yaw_change_rad").abs() > 1.0, "{v}");
    let nearest = ["ir_fl", "ir_fr"]
        .iter()
        .flat_map(|k| rec[*k].iter().copied().filter(|&d| d >= 0.0))
        .fold(f64::INFINITY, f64::min);
    assert!(nearest > 0.1, "a front rangefinder read {nearest} m");
    let furthest = rec["torso_x"].iter().copied().fold(f64::MIN, f64::max);
    assert!(furthest < 0.95, "the torso came to x = {furthest} m");
}

/// The foothold search fires where a foot finds no ground: over the hole the chaos control goes
/// off (the CPG runs free) and comes back once the foot has ground, and the robot walks on.
/// (Claim 8 itself, a trapped leg freed by chaos within 10-14 s, is not reproduced: on this
/// position-controlled robot a foot over the hole hangs at ground level and is never trapped;
/// robots/amos/README.md.)
#[test]
fn the_foothold_search_fires_over_the_hole() {
    let (v, rec) = sim(&["--duration", "40", "--terrain", "hole"]);
    assert!(!fell(&v), "fell: {v}");
    assert!(num(&v, "distance_m") > 1.0, "{v}");
    let off = rec["control_on"].iter().filter(|&&c| c == 0.0).count();
    assert!(off >= 1, "the chaos control never went off over the hole");
    assert_eq!(
        *rec["control_on"].last().unwrap(),
        1.0,
        "the control did not come back"
    );
}

/// Claim 9 on the slope (learning on; the foothold search off, see robots/amos/README.md: on the
/// slope's foot the search's free chaotic motion rears the robot up and over): with the motor
/// effort as the error, the learner passes the fast gaits and ends on the slow wave p = 9 while
/// the robot is on the incline.
#[test]
fn learning_settles_on_the_slow_wave_on_the_slope() {
    let (v, rec) = sim(&[
        "--duration",
        "88",
        "--terrain",
        "slope",
        "--set",
        "learn=1",
        "--set",
        "chaos_search=0",
    ]);
    assert!(!fell(&v), "fell: {v}");
    let p = &rec["period"];
    assert_eq!(
        *p.last().unwrap(),
        9.0,
        "the learner ended on p = {}",
        p.last().unwrap()
    );
    assert!(
        p.iter().any(|&x| x != 9.0),
        "it started on the wave: nothing was learned"
    );
    let pitch = *rec["pitch"].last().unwrap();
    assert!(
        pitch < -0.1,
        "not on the incline at the end (pitch {pitch})"
    );
}
