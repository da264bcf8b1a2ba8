//! Hot reload in the simulator (`spinal sim --swap-to FILE@T`, the scripted form of `--watch`):
//! a swap to an identical circuit changes nothing, bit for bit (every state carried across, no
//! tick skipped or doubled); a changed gain takes effect from the swap tick on; an edit that
//! changes a port or does not compile leaves the running circuit alone and says why.

use crate::support::root;

const CIRCUIT: &str = "circuits/robots/kimura_quadruped.circuit";
const ROBOT: &str = "robots/quadruped/robot.toml";

fn scratch(name: &str, text: &str) -> String {
    let p = std::env::temp_dir().join(format!(
        "spinal-reload-{}-{name}.circuit",
        std::process::id()
    ));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn run(extra: &[&str]) -> (String, Vec<String>) {
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let rec = std::env::temp_dir().join(format!("spinal-reload-{}-{n}.csv", std::process::id()));
    let robot = root().join(ROBOT).display().to_string();
    let r = rec.display().to_string();
    let mut args = vec![
        "sim",
        CIRCUIT,
        "--robot",
        robot.as_str(),
        "--duration",
        "3",
        "--record",
        r.as_str(),
    ];
    args.extend_from_slice(extra);
    let (code, out, err) = crate::support::cli(&args);
    assert_eq!(code, 0, "{out}\n{err}");
    let lines = std::fs::read_to_string(&rec)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    let _ = std::fs::remove_file(&rec);
    (out, lines)
}

#[test]
fn hot_swaps_keep_state_and_take_effect_at_the_tick() {
    let src = std::fs::read_to_string(root().join(CIRCUIT)).unwrap();
    let (plain_out, plain) = run(&[]);
    assert!(!plain_out.contains("reload"));

    // The same circuit from another file: every state kept, the run bit-identical.
    let same = scratch("same", &src);
    let (out, rec) = run(&["--swap-to", &format!("{same}@1000")]);
    assert!(
        out.contains("tick 1000: reloaded") && out.contains("0 new") && out.contains("0 gone"),
        "{out}"
    );
    assert_eq!(rec, plain, "a swap to the same circuit changed the run");

    // A gain changed (same length, so every event's state keeps its name): identical up to the
    // swap, different after it, the same number of ticks.
    let old = src
        .lines()
        .find_map(|l| l.trim().strip_prefix("param k_tsr = "))
        .and_then(|rest| rest.split_whitespace().next())
        .expect("k_tsr's default");
    let new = format!("{:.*}", old.len() - 2, 0.4);
    assert_eq!(new.len(), old.len());
    let softer = scratch(
        "gain",
        &src.replace(
            &format!("param k_tsr = {old}"),
            &format!("param k_tsr = {new}"),
        ),
    );
    let (out, rec) = run(&["--swap-to", &format!("{softer}@1500")]);
    let old: f64 = old.parse().unwrap();
    assert!(
        out.contains(&format!("parameters: k_tsr {old} -> 0.4")),
        "{out}"
    );
    assert_eq!(rec.len(), plain.len(), "ticks skipped or doubled");
    // Record line k (after the header) is tick k - 1; the swap happens at the start of tick 1500.
    assert_eq!(rec[..1501], plain[..1501], "changed before the swap");
    assert_ne!(rec[1600..], plain[1600..], "the new gain had no effect");

    // A changed port, then a file that does not compile: both refused, the run goes on as is.
    let ports = scratch("ports", &src.replace("limit -5..5", "limit -4..4"));
    let broken = scratch("broken", "circuit Broken {\n    output x = nope\n}\n");
    let (out, rec) = run(&[
        "--swap-to",
        &format!("{ports}@500"),
        "--swap-to",
        &format!("{broken}@900"),
    ]);
    assert!(
        out.contains("tick 500:")
            && out.contains("changed its ports: output `torque[0]` limit -5..5 -> -4..4"),
        "{out}"
    );
    assert!(
        out.contains("tick 900:") && out.contains("does not compile"),
        "{out}"
    );
    assert_eq!(rec, plain, "a refused reload changed the run");
    for f in [same, softer, ports, broken] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn a_swap_needs_file_at_tick() {
    let robot = root().join(ROBOT).display().to_string();
    let (code, _, err) = crate::support::cli(&[
        "sim",
        CIRCUIT,
        "--robot",
        robot.as_str(),
        "--swap-to",
        "x.circuit",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("FILE@TICK"), "{err}");
    let circuit = root().join(CIRCUIT).display().to_string();
    let at0 = format!("{circuit}@0");
    let (code, _, err) =
        crate::support::cli(&["sim", CIRCUIT, "--robot", robot.as_str(), "--swap-to", &at0]);
    assert_eq!(code, 2);
    assert!(err.contains("tick 1 or later"), "{err}");
    let (code, _, err) = crate::support::cli(&[
        "sim",
        CIRCUIT,
        "--robot",
        robot.as_str(),
        "--swap-to",
        "nope.circuit@5",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no file nope.circuit"), "{err}");
    let late = format!("{circuit}@999999");
    let (code, out, err) = crate::support::cli(&[
        "sim",
        CIRCUIT,
        "--robot",
        robot.as_str(),
        "--duration",
        "1",
        "--swap-to",
        &late,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("not reached (the run ended after 1000 ticks)"),
        "{out}"
    );
}

/// The same on the mock robot (`spinal drive --lockstep --swap-to`): a swap to the same circuit
/// leaves the run bit-identical; a changed gain shows from the swap on.
#[test]
fn hot_swaps_on_the_mock_robot() {
    // The copies live in the temporary folder: import the Matsuoka neuron by its std name.
    let src = std::fs::read_to_string(root().join("examples/quad.circuit"))
        .unwrap()
        .replace(
            "\"../circuits/neurons/matsuoka.circuit\"",
            "\"std/neurons/matsuoka\"",
        );
    let drive = |extra: &[&str]| {
        static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let rec =
            std::env::temp_dir().join(format!("spinal-reload-mock-{}-{n}.csv", std::process::id()));
        let r = rec.display().to_string();
        let binding = root().join("examples/quad.toml").display().to_string();
        let circuit = root().join("examples/quad.circuit").display().to_string();
        let mut args = vec![
            "drive",
            circuit.as_str(),
            "--binding",
            binding.as_str(),
            "--lockstep",
            "--duration",
            "2",
            "--record",
            r.as_str(),
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = crate::support::cli(&args);
        assert_eq!(code, 0, "{out}\n{err}");
        let lines: Vec<String> = std::fs::read_to_string(&rec)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect();
        let _ = std::fs::remove_file(&rec);
        (out, lines)
    };
    let (_, plain) = drive(&[]);
    let same = scratch("mock-same", &src);
    let (out, rec) = drive(&["--swap-to", &format!("{same}@300")]);
    assert!(out.contains("tick 300: reloaded"), "{out}");
    assert_eq!(rec, plain);
    let changed = scratch(
        "mock-gain",
        &src.replace("param k_tsr = 1.0", "param k_tsr = 0.2"),
    );
    let (out, rec) = drive(&["--swap-to", &format!("{changed}@300")]);
    assert!(out.contains("k_tsr 1 -> 0.2"), "{out}");
    assert_eq!(rec.len(), plain.len());
    assert_eq!(rec[..301], plain[..301]);
    assert_ne!(rec[400..], plain[400..]);
    for f in [same, changed] {
        let _ = std::fs::remove_file(f);
    }
}
