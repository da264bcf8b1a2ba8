//! `spinal sim --circuit NAME` (which circuit of the file runs, as `spinal run --circuit`) and
//! `--input NAME=VALUE` (an input held for the whole run: an unbound one from a constant
//! resource, a bound one instead of its sensor).

use super::sim_run_ideal;

const KIMURA: &str = "circuits/robots/kimura_quadruped.circuit";
const ROBOT: &str = "robots/quadruped/robot.toml";

/// The quadruped's file with a second circuit after it (so `KimuraQuadruped` is no longer the
/// default): one unbound input `gain` and the bound `gyro`, shown through two outputs.
fn two_circuits() -> String {
    let text = std::fs::read_to_string(crate::support::root().join(KIMURA)).unwrap();
    // The robot's ports as the controller declares them (a binding names every one), the
    // joints commanded to stand still.
    let ports: Vec<&str> = text
        .lines()
        .filter(|l| l.trim_start().starts_with("input "))
        .collect();
    let probe = format!(
        "\ncircuit Probe {{\n    dt = 0.001\n{}\n    input gain = 0\n    output shown = 2 * gain\n    \
         output g = gyro\n    output torque[i in 0..4] = 0 {{ unit \"N*m\", limit -5..5, mode effort, safe limp }}\n    \
         output knee[i in 0..4] = 0.5 {{ unit \"rad\", limit -0.05..1.8, mode position, safe hold }}\n}}\n",
        ports.join("\n")
    );
    let dir = crate::support::scratch_dir("sim-inputs");
    let path = dir.join("two.circuit");
    std::fs::write(&path, text.clone() + &probe).unwrap();
    path.display().to_string()
}

fn without_timing(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn sim_picks_a_circuit_and_holds_inputs() {
    let file = two_circuits();
    // `--circuit KimuraQuadruped` of the two-circuit file walks exactly as the library's file.
    let args = ["--duration", "1"];
    let (named, _) = sim_run_ideal(
        &file,
        ROBOT,
        &["--duration", "1", "--circuit", "KimuraQuadruped"],
        false,
    );
    let (plain, _) = sim_run_ideal(KIMURA, ROBOT, &args, false);
    assert!(plain["distance_m"].as_f64().unwrap().abs() > 0.0, "{plain}");
    assert_eq!(without_timing(named), without_timing(plain));

    // The default (last) circuit has an unbound input: refused, with the way out.
    let robot = crate::support::root().join(ROBOT).display().to_string();
    let (code, _, err) =
        crate::support::cli(&["sim", &file, "--robot", &robot, "--duration", "0.1"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("`gain` is not bound") && err.contains("--input NAME=VALUE"),
        "{err}"
    );
    // Held: the unbound input from a constant, the bound gyro instead of its sensor.
    let (report, rec) = sim_run_ideal(
        &file,
        ROBOT,
        &[
            "--duration",
            "0.2",
            "--input",
            "gain=0.25",
            "--input",
            "gyro=0.1",
        ],
        true,
    );
    let rec = rec.unwrap();
    assert_eq!(report["fault"], serde_json::Value::Null, "{report}");
    assert!(rec["shown"].len() >= 199, "{:?}", rec.keys());
    assert!(
        rec["shown"].iter().all(|&x| x == 0.5),
        "{:?}",
        &rec["shown"][..5]
    );
    assert!(rec["g"].iter().all(|&x| x == 0.1), "{:?}", &rec["g"][..5]);
    // Mistakes are usage errors naming what is wrong.
    for (arg, says) in [
        ("nope=1", "nope"),
        ("gain=x", "not a number"),
        ("gain=1,2", "one value"),
        ("gyro=100", "outside its range -50..50"),
    ] {
        let (code, _, err) =
            crate::support::cli(&["sim", &file, "--robot", &robot, "--input", arg]);
        assert_eq!(code, 2, "{arg}: {err}");
        assert!(err.contains(says), "{arg}: {err}");
    }
    let (code, _, err) =
        crate::support::cli(&["sim", &file, "--robot", &robot, "--circuit", "Nope"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("Nope"), "{err}");
}
