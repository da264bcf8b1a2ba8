//! Issue 28, item 1: model values a robot file marks tunable (`[values.NAME]`): set with
//! `--model NAME=V`, varied with `--vary`, tuned with `spinal tune --param`; their defaults are
//! the MJCF's (a run at the defaults is the run without them, bit for bit), and every mistake is
//! an error that says what is valid.

use super::sim_run;
use crate::support::{cli, root, scratch_dir};

const CIRCUIT: &str = "circuits/robots/kimura_quadruped.circuit";
const ROBOT: &str = "robots/quadruped/robot.toml";

/// The quadruped's robot file with its `[values]` tables replaced by `values` (TOML text), its
/// paths made absolute, written to a scratch folder.
fn robot_with(name: &str, values: &str) -> String {
    let dir = root().join("robots/quadruped");
    let text = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
    let start = text.find("[values.knee_kp]").expect("the knee values");
    let end = text.find("[terrains]").unwrap();
    let mut out = format!("{}{values}\n{}", &text[..start], &text[end..]);
    out = out.replace(
        "mjcf = \"quadruped.xml\"",
        &format!(
            "mjcf = {:?}",
            dir.join("quadruped.xml").display().to_string()
        ),
    );
    out = out.replace("= \"terrain/", &format!("= \"{}/terrain/", dir.display()));
    let path = scratch_dir(&format!("values-{name}")).join("robot.toml");
    std::fs::write(&path, out).unwrap();
    path.display().to_string()
}

#[test]
fn a_model_value_changes_the_run_and_its_default_is_the_mjcf() {
    let duration = ["--duration", "2"];
    let (_, with_values) = sim_run(CIRCUIT, ROBOT, &duration, true);
    let bare = robot_with("bare", "");
    let (_, without) = sim_run(CIRCUIT, &bare, &duration, true);
    assert_eq!(
        with_values, without,
        "the defaults are the MJCF's: the same trajectory"
    );
    let stiff: Vec<&str> = duration
        .iter()
        .copied()
        .chain(["--model", "knee_kp=20"])
        .collect();
    let (report, rec) = sim_run(CIRCUIT, ROBOT, &stiff, true);
    assert_ne!(rec, with_values, "knee_kp=20 changes the run");
    assert!(report["distance_m"].as_f64().unwrap().is_finite());
    // Set explicitly to its default, the value changes nothing.
    let same: Vec<&str> = duration
        .iter()
        .copied()
        .chain(["--model", "knee_kp=5", "--model", "knee_kv=0.3"])
        .collect();
    let (_, rec) = sim_run(CIRCUIT, ROBOT, &same, true);
    assert_eq!(rec, with_values);
}

#[test]
fn model_value_mistakes_are_errors_that_say_what_is_valid() {
    let robot = root().join(ROBOT).display().to_string();
    let sim = |extra: &[&str]| {
        let mut a = vec![
            "sim",
            CIRCUIT,
            "--robot",
            robot.as_str(),
            "--duration",
            "0.01",
        ];
        a.extend_from_slice(extra);
        cli(&a)
    };
    let (code, _, err) = sim(&["--model", "knee_kp=40"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("`knee_kp` = 40 is outside the robot file's range 1..30"),
        "{err}"
    );
    let (code, _, err) = sim(&["--model", "knee_kpp=4"]);
    assert_ne!(code, 0);
    assert!(err.contains("did you mean `knee_kp`?"), "{err}");
    // Robot files whose `[values]` are wrong: a target the element cannot take (the hips are
    // motors, not servos), an attribute the kind has not, a default outside the range.
    let value = |name: &str, target: &str, default: f64| {
        format!(
            "[values.{name}]\nset = [\"{target}\"]\ndefault = {default:?}\nrange = [1.0, 9.0]\n"
        )
    };
    for (name, values, said) in [
        (
            "hip",
            value("hip_kp", "actuator/LF_hip/kp", 5.0),
            "actuator `LF_hip` has no fixed gain and affine bias",
        ),
        (
            "bad",
            value("knee", "joint/LF_knee/kp", 5.0),
            "no such model value; targets: actuator/NAME/kp",
        ),
        (
            "outside",
            value("knee", "actuator/LF_knee/kp", 50.0),
            "`range` must be finite, low to high, and hold `default`",
        ),
    ] {
        let file = robot_with(name, &values);
        let (code, _, err) = cli(&["sim", CIRCUIT, "--robot", &file, "--duration", "0.01"]);
        assert_ne!(code, 0, "{name}");
        assert!(err.contains(said), "{name}: {err}");
    }
}

#[test]
fn model_values_are_varied_and_tuned_beside_circuit_parameters() {
    let robot = root().join(ROBOT).display().to_string();
    let dir = scratch_dir("values-tune");
    let table = dir.join("trials.csv").display().to_string();
    let (code, text, err) = cli(&[
        "trials",
        CIRCUIT,
        "--robot",
        &robot,
        "--trials",
        "2",
        "--duration",
        "0.5",
        "--vary",
        "knee_kp=3..12",
        "--out",
        &table,
    ]);
    assert_eq!(code, 0, "{text}{err}");
    let csv = std::fs::read_to_string(&table).unwrap();
    assert!(csv.starts_with("trial,seed,arm,knee_kp,"), "{csv}");
    assert!(
        csv.contains("--model knee_kp="),
        "the replay line sets it: {csv}"
    );
    let best = dir.join("best.toml").display().to_string();
    let (code, text, err) = cli(&[
        "tune",
        CIRCUIT,
        "--robot",
        &robot,
        "--param",
        "k_tsr=0.5..1.5",
        "--param",
        "knee_kp=3..12",
        "--objective",
        "median_distance_m",
        "--trials",
        "2",
        "--duration",
        "1",
        "--generations",
        "1",
        "--population",
        "3",
        "--best",
        &best,
    ]);
    assert_eq!(code, 0, "{text}{err}");
    let best = std::fs::read_to_string(&best).unwrap();
    assert!(best.contains("[params]\nk_tsr = "), "{best}");
    assert!(best.contains("[model]\nknee_kp = "), "{best}");
    assert!(text.contains("--model knee_kp="), "{text}");
    // A tuned range outside the robot file's range is refused before anything runs.
    let (code, _, err) = cli(&[
        "tune",
        CIRCUIT,
        "--robot",
        &robot,
        "--param",
        "knee_kp=0.5..12",
        "--objective",
        "rate",
        "--trials",
        "1",
        "--generations",
        "1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("gives model value `knee_kp` the range 1..30"),
        "{err}"
    );
}
