//! DACBOT on a boom in MuJoCo (docs/models.md §3.7, claims S2-1 to S2-5), through `spinal sim`.
//! Ranges are the paper's (or the issue's) chosen before the runs; the misses are listed at the
//! end of this file and in the closing note of issue 12.

use std::collections::BTreeMap;

use crate::support::cli;

const REFLEX: &str = "circuits/robots/dacbot_reflex.circuit";
const COMBINED: &str = "circuits/robots/dacbot.circuit";
const ROBOT: &str = "robots/dacbot/robot.toml";

/// `spinal sim` for `seconds` with extra flags, on ideal sensors: the JSON report and the
/// record's columns.
fn sim(
    circuit: &str,
    seconds: &str,
    extra: &[&str],
) -> (serde_json::Value, BTreeMap<String, Vec<f64>>) {
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("spinal-dacbot-{}-{n}.csv", std::process::id()));
    let (robot, rec) = (
        crate::support::root().join(ROBOT).display().to_string(),
        path.display().to_string(),
    );
    let mut args = vec![
        "sim",
        circuit,
        "--robot",
        robot.as_str(),
        "--duration",
        seconds,
        "--json",
        "--record",
        rec.as_str(),
    ];
    args.extend(super::IDEAL_SENSORS);
    args.extend_from_slice(extra);
    let (code, out, err) = cli(&args);
    assert_eq!(
        code, 0,
        "spinal sim {circuit} {extra:?} failed:\n{out}\n{err}"
    );
    let json = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    (json, super::columns(&text))
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

/// Torso x at the record row whose time is closest to `t`.
fn x_at(r: &BTreeMap<String, Vec<f64>>, t: f64) -> f64 {
    let k = r["t"]
        .iter()
        .position(|&s| s >= t - 1e-9)
        .unwrap_or(r["t"].len() - 1);
    r["torso_x"][k]
}

/// Reflex-only control walks on the boom (S2, §3.6): forward, no fall, in 30 s; the report's
/// cycle gives the stepping rate (claim 4's unit: walking cycles per 300 steps of 10 ms, ≈ 6–8 on
/// the robot).
#[test]
fn the_reflex_network_walks_on_the_boom() {
    let (v, _) = sim(REFLEX, "30", &[]);
    assert!(!v["fell"].as_bool().unwrap(), "{v}");
    assert!(num(&v, "distance_m") >= 2.0, "{v}");
    let cycles = num(&v, "cycles_per_300_ticks");
    assert!(
        (4.0..=10.0).contains(&cycles),
        "{cycles:.2} cycles per 300 steps: {v}"
    );
}

/// The combined controller with `use_cpg = 0` is the reflex controller, bit for bit.
#[test]
fn the_combined_controller_without_the_cpg_is_the_reflex_controller() {
    let (a, ra) = sim(REFLEX, "10", &[]);
    let (b, rb) = sim(COMBINED, "10", &[]);
    assert_eq!(a["distance_m"], b["distance_m"]);
    for c in ["v_hl", "v_hr", "v_kl", "v_kr", "torso_x", "torso_pitch"] {
        assert!(
            ra[c]
                .iter()
                .zip(&rb[c])
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{c} differs"
        );
    }
}

/// Claim S2-3, reflex side: with a dead left foot switch (it reads 4095, "in the air", from
/// 25 s on) the reflex-only robot stops walking: less than 0.3 m in the 15 s after the fault,
/// where it walked several metres in the 15 s before.
#[test]
fn reflex_only_control_stops_when_a_foot_sensor_dies() {
    let (v, r) = sim(REFLEX, "40", &["--sensor-fault", "piezo_l=4095@25"]);
    let before = x_at(&r, 25.0) - x_at(&r, 10.0);
    let after = x_at(&r, 40.0) - x_at(&r, 25.0);
    assert!(before >= 2.0, "did not walk before the fault: {before} m");
    assert!(
        after.abs() < 0.3,
        "still walking after the fault: {after} m in 15 s: {v}"
    );
}

/// The enable unit (§3.5) hands the motors to the CPG once the CPG has adapted: not before step
/// 2000 (20 s), and then for good; from then on the commands are the CPG's, which read no foot
/// sensor, so a dead foot switch changes nothing.
#[test]
fn the_enable_unit_switches_to_the_cpg_and_then_ignores_the_feet() {
    let (v, r) = sim(COMBINED, "40", &["--set", "use_cpg=1"]);
    let enable = &r["enable"];
    let first = enable
        .iter()
        .position(|&e| e > 0.5)
        .expect("the enable unit never switched");
    let t_switch = r["t"][first];
    assert!(
        (20.0..=30.0).contains(&t_switch),
        "switched at {t_switch} s: {v}"
    );
    assert!(
        enable[first..].iter().all(|&e| e > 0.5),
        "the enable latch let go"
    );
    let (w, _) = sim(
        COMBINED,
        "40",
        &["--set", "use_cpg=1", "--sensor-fault", "piezo_l=4095@35"],
    );
    assert_eq!(
        v["distance_m"], w["distance_m"],
        "a dead foot switch changed the CPG's walk"
    );
}

/// Claim S2-3, combined side: once the CPG drives the motors the robot keeps walking (at least
/// 2 m in the 30 s after the switch, no fall), and a foot switch that dies afterwards changes
/// nothing (the previous test), so the walk survives it.
#[test]
fn combined_control_keeps_walking_after_the_switch() {
    let (v, r) = sim(
        COMBINED,
        "50",
        &["--set", "use_cpg=1", "--sensor-fault", "piezo_l=4095@35"],
    );
    assert!(!v["fell"].as_bool().unwrap(), "{v}");
    let walked = x_at(&r, 50.0) - x_at(&r, 20.0);
    assert!(
        walked >= 2.0,
        "{walked} m in the 30 s after the switch: {v}"
    );
    assert!(
        x_at(&r, 50.0) - x_at(&r, 35.0) >= 1.0,
        "stopped after the foot switch died: {v}"
    );
}

/// The report's `idle_share` is the record's share of ticks in the second half of the run with
/// every bound, limited output (the four voltages, limit ±5 V) within 1 % of 5 V of zero: the
/// passive share of claim S2-5, counted the same way from outside.
#[test]
fn the_idle_share_is_the_records_share_of_zero_commands() {
    let (v, r) = sim(REFLEX, "10", &[]);
    let n = r["t"].len();
    let half: Vec<usize> = (0..n).filter(|&k| r["t"][k] >= 5.0 - 1e-9).collect();
    let zero = half
        .iter()
        .filter(|&&k| {
            ["v_hl", "v_hr", "v_kl", "v_kr"]
                .iter()
                .all(|c| r[*c][k].abs() <= 0.05)
        })
        .count();
    let share = zero as f64 / half.len() as f64;
    assert_eq!(num(&v, "idle_share"), share, "{v}");
    assert!(share > 0.0 && share < 1.0, "{share}");
}

/// Claim S2-4, the gait's side: on the treadmill, with the boom holding the robot in place, a
/// faster belt makes the reflexive gait step faster (cycles per step rise from 0.09 through 0.15
/// to 0.23 m/s; paper ≈ 0.020 / 0.023 / 0.027).
#[test]
fn a_faster_treadmill_makes_the_gait_step_faster() {
    let robot = crate::support::root()
        .join("robots/dacbot/treadmill.toml")
        .display()
        .to_string();
    let rate = |belt: &str| {
        let fixed = format!("actuator/belt={belt}");
        let (code, out, err) = cli(&[
            "sim",
            REFLEX,
            "--robot",
            robot.as_str(),
            "--duration",
            "40",
            "--json",
            "--fixed",
            fixed.as_str(),
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
        assert!(!v["fell"].as_bool().unwrap(), "{v}");
        assert!(
            num(&v, "distance_m").abs() < 0.2,
            "the boom did not hold the robot: {v}"
        );
        0.01 / num(&v, "period_s")
    };
    let (slow, mid, fast) = (rate("-0.09"), rate("-0.15"), rate("-0.23"));
    assert!(
        slow < mid && mid < fast,
        "cycles per step {slow:.4} / {mid:.4} / {fast:.4}"
    );
}

// Not reproduced on this robot (robots/dacbot/README.md "Claims as rates", issue 29), bounds
// the paper's, no test until the robot meets them:
// * S2-4's values (≈ 6 / 7 / 8 cycles per 300 steps at 0.09 / 0.15 / 0.23 m/s): held over the
//   belt the gait steps 2.2 / 2.8 / 3.5 times per 300 steps, medians over the family
//   (`dacbot_family.rs` asserts the rise and the CPG's tracking of it).
// * S2-5 (all four voltages zero for ≈ 32 % of the cycle; the rigid-sole body was tuned to 28 %
//   and tested against 22–42 %): the ankle-and-foot body that walks is passive for 53 % of the
//   second half of a 30 s walk on ideal sensors, 42–53 % over the family (median 48 %, README);
//   `the_idle_share_is_the_records_share_of_zero_commands` checks how the report counts it.

/// `--fixed` overrides the robot file's `[fixed]` for the same actuator under either of its
/// names (`actuator/belt` in the file, `belt/velocity` on the command line).
#[test]
fn a_fixed_command_on_the_command_line_overrides_the_robot_file() {
    let robot = crate::support::root()
        .join("robots/dacbot/treadmill.toml")
        .display()
        .to_string();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "sim",
            REFLEX,
            "--robot",
            robot.as_str(),
            "--duration",
            "3",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
        out.lines().last().unwrap().to_string()
    };
    let file = run(&[]);
    let by_joint = run(&["--fixed", "belt/velocity=0"]);
    let by_actuator = run(&["--fixed", "actuator/belt=0"]);
    let strip = |s: &str| {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        v["timing"] = serde_json::Value::Null;
        v
    };
    assert_eq!(strip(&by_joint), strip(&by_actuator));
    assert_ne!(
        strip(&file),
        strip(&by_joint),
        "the override changed nothing"
    );
}
