//! The crab-like hexapod walking in MuJoCo (docs/models.md §2.6, claims 1, 2, 4 and 6), through
//! `spinal sim` as a user runs it, and the model checked against the geometry its leg networks
//! were fitted to. Ranges come from §2.2–2.6 with tolerances chosen from the mechanism (stated
//! at each); robots/crab/README.md gives the measured numbers beside them.

use std::collections::BTreeMap;

use spinal_sim::{MujocoRobot, SimOptions};

use crate::support::root;

const CIRCUIT: &str = "circuits/robots/crab_hexapod.circuit";
const ROBOT: &str = "robots/crab/robot.toml";

/// `spinal sim` on the crab with extra flags, on ideal sensors; the report's JSON line (and the
/// record, if asked).
fn sim(extra: &[&str], record: bool) -> (serde_json::Value, Option<BTreeMap<String, Vec<f64>>>) {
    super::sim_run_ideal(CIRCUIT, ROBOT, extra, record)
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

fn phase_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// §2.2: the swing onset of leg `n` after leg 6's, in cycles.
pub(super) fn table_phase(beta: f64, leg: usize) -> f64 {
    let segment = ((leg - 1) / 2 + 1) as f64;
    let left = if leg % 2 == 1 { 0.5 } else { 0.0 };
    ((3.0 - segment) * (1.0 - beta) + left).rem_euclid(1.0)
}

/// The model's forward kinematics equal the geometry file's: with each leg's joints at the
/// inverse kinematics of points along its path, MuJoCo puts the foot centre there (torso
/// frame) to 1e-9 m. The leg networks are fitted to that inverse kinematics.
#[test]
fn the_model_matches_the_geometry_the_networks_were_fitted_to() {
    let g = spinal_fit::Geometry::parse(
        &std::fs::read_to_string(root().join("robots/crab/legs.toml")).unwrap(),
    )
    .unwrap();
    let xml = std::fs::read_to_string(root().join("robots/crab/crab.xml")).unwrap();
    let floor = std::fs::read_to_string(root().join("robots/crab/terrain/flat.xml")).unwrap();
    let scene = spinal_sim::scene::compose(&xml, &floor).unwrap();
    let opts = SimOptions {
        physics_dt: 0.0005,
        steps_per_tick: 2,
        torso: "torso".into(),
        feet: Vec::new(),
        perturbation: Default::default(),
        rhythm_joint: None,
        start_key: None,
        physics_thread: true,
    };
    let mut robot = MujocoRobot::new(&scene, &opts).unwrap();
    for leg in &g.legs {
        for k in 0..12 {
            let th = std::f64::consts::TAU * k as f64 / 12.0;
            let want = g.foot_target(leg, th.cos(), th.sin());
            let q = g.inverse(leg, want).unwrap();
            let joints = ["coxa", "femur", "tibia"].map(|j| format!("{}_{j}", leg.name));
            let angles: Vec<(&str, f64)> = joints.iter().map(|j| j.as_str()).zip(q).collect();
            let got = robot.geom_in_body(&angles, &leg.name, "torso").unwrap();
            for i in 0..3 {
                assert!(
                    (got[i] - want[i]).abs() < 1e-9,
                    "{} at {k}/12 of its cycle: MuJoCo {got:?}, legs.toml {want:?}",
                    leg.name
                );
            }
        }
    }
}

/// Claims 1, 2 and 4 on flat ground, reflexes on (they never fire there): for each beta of
/// §2.2 the swing order and phases from the foot contacts follow the table (within 0.06 of a
/// cycle: lift-offs lag the CPG's swing onset by the servo's response), the period is the
/// open-loop one of §2.3 (within 1 %), every foot's duty factor is beta to between -0.03 and
/// +0.10 (the foot touches down while the path's lift, lift * y^2, is still a few millimetres
/// and lifts off as late, lengthening stance), and the speed falls with beta near the no-slip
/// ratios 1 : 1/2 : 1/3 : 1/5 (each within 20 %).
#[test]
fn beta_alone_sets_the_gait_and_the_speed() {
    let rows = [
        (0.5, 1.000, 1.0),
        (2.0 / 3.0, 1.496, 0.5),
        (0.75, 1.985, 1.0 / 3.0),
        (5.0 / 6.0, 2.952, 0.2),
    ];
    let mut v_half = None;
    for (beta, period, speed_ratio) in rows {
        let b = format!("beta={beta}");
        let (v, _) = sim(&["--duration", "20", "--set", &b], false);
        assert!(!v["fell"].as_bool().unwrap(), "beta {beta}: fell: {v}");
        let t = num(&v, "period_s");
        assert!(
            (t - period).abs() / period < 0.01,
            "beta {beta}: period {t} s: {v}"
        );
        for leg in 1..=6 {
            let name = format!("leg{leg}");
            let duty = v["duty"][&name].as_f64().unwrap();
            assert!(
                (beta - 0.03..=beta + 0.10).contains(&duty),
                "beta {beta}: {name} duty {duty}: {v}"
            );
            let ph = v["phase"][&name].as_f64().unwrap();
            assert!(
                phase_gap(ph, table_phase(beta, leg)) <= 0.06,
                "beta {beta}: {name} lifts off at {ph}, the table says {}: {v}",
                table_phase(beta, leg)
            );
        }
        let speed = num(&v, "mean_speed_mps");
        let base = *v_half.get_or_insert(speed);
        assert!(speed > 0.0, "beta {beta}: {speed} m/s: {v}");
        let ratio = speed / base;
        assert!(
            (ratio - speed_ratio).abs() <= 0.2 * speed_ratio,
            "beta {beta}: speed {speed} m/s is {ratio} of beta = 1/2's, theory {speed_ratio}: {v}"
        );
        if beta == 2.0 / 3.0 {
            // Claim 1 as the paper states it: swing order 6 -> 1 -> 4 -> 5 -> 2 -> 3.
            let order: Vec<&str> = v["swing_order"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap())
                .collect();
            assert_eq!(
                order,
                ["leg6", "leg1", "leg4", "leg5", "leg2", "leg3"],
                "{v}"
            );
        }
    }
}

/// Claim 6, the part this robot reproduces. S1: with the reflexes the robot "not only moves in
/// a stable manner but also roughly follows the planned path" over the books. Here, with the
/// reflexes on, it crosses all three (the torso passes x = 1.4 m, beyond the last book's far
/// edge with every foot) without a fall, its heading within 0.35 rad (20°) and its sideways
/// drift within 0.2 m of the straight path; the obstacle reflex fires on the books and a leg
/// that climbs one raises its level. With the reflexes off it must not fall either (it does
/// veer: see robots/crab/README.md). The claim's comparison (pitch and roll fluctuate less WITH the
/// reflexes) is NOT reproduced on this robot: robots/crab/README.md ("Claims") gives the
/// numbers and what was tried; no test asserts it until it holds.
#[test]
fn the_books_are_crossed_on_the_planned_path_with_the_reflexes() {
    // 35 s: on the Dynamixel XM430 servos (issue 30) the crossing takes longer than the 30 s of
    // the first, stiff-servo model (1.36 m at 30 s, 1.66 m at 35 s).
    let (v, rec) = sim(&["--duration", "35", "--terrain", "books"], true);
    let rec = rec.unwrap();
    assert!(!v["fell"].as_bool().unwrap(), "fell: {v}");
    assert!(num(&v, "distance_m") > 1.4, "{v}");
    assert!(num(&v, "yaw_change_rad").abs() < 0.35, "{v}");
    assert!(num(&v, "lateral_m").abs() < 0.2, "{v}");
    let held: usize = (0..6)
        .map(|i| {
            rec[&format!("reflex[{i}]")]
                .windows(2)
                .filter(|w| w[0] == 0.0 && w[1] == 1.0)
                .count()
        })
        .sum();
    assert!(
        held >= 3,
        "the obstacle reflex fired {held} times on three books"
    );
    let raised = (0..6)
        .map(|i| {
            rec[&format!("foot_level[{i}]")]
                .iter()
                .copied()
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(
        raised >= 0.015,
        "no leg raised its level onto a book: {raised} m"
    );
    let (off, _) = sim(
        &[
            "--duration",
            "30",
            "--terrain",
            "books",
            "--set",
            "reflexes=0",
        ],
        false,
    );
    assert!(!off["fell"].as_bool().unwrap(), "reflexes off: fell: {off}");
}

/// The pit: with the reflexes on the robot crosses it without a fall, and every descent of the
/// pit reflex ends with the foot touching ground (never at the bottom of its range, z_lo).
#[test]
fn the_pit_reflex_descends_until_the_foot_touches() {
    let (v, rec) = sim(&["--duration", "30", "--terrain", "pit"], true);
    let rec = rec.unwrap();
    assert!(!v["fell"].as_bool().unwrap(), "fell: {v}");
    assert!(num(&v, "distance_m") > 1.0, "{v}");
    let mut descents = 0;
    for i in 0..6 {
        let mode = &rec[&format!("reflex[{i}]")];
        let level = &rec[&format!("foot_level[{i}]")];
        for k in 1..mode.len() {
            if mode[k - 1] == 3.0 && mode[k] == 0.0 {
                descents += 1;
                assert!(
                    level[k] > -0.04 + 1e-6,
                    "leg {} descended to z_lo at row {k}",
                    i + 1
                );
            }
        }
    }
    assert!(descents >= 1, "the pit reflex never descended");
}
