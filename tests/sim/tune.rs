//! Issue 28, item 1: `spinal tune`, CMA-ES over circuit parameters, each candidate scored by a
//! trials campaign on the training seeds. Deterministic, every candidate written, the best
//! written as a `[params]` table, and the flags checked before anything runs.

use crate::support::{cli, root, scratch_dir};

fn robot() -> String {
    root()
        .join("robots/quadruped/robot.toml")
        .display()
        .to_string()
}

#[test]
fn tune_is_deterministic_and_writes_every_candidate_and_the_best() {
    let dir = scratch_dir("tune");
    let run = |name: &str| {
        let out = dir.join(format!("{name}.csv")).display().to_string();
        let best = dir.join(format!("{name}.toml")).display().to_string();
        let robot = robot();
        let (code, text, err) = cli(&[
            "tune",
            "circuits/robots/kimura_quadruped.circuit",
            "--robot",
            &robot,
            "--param",
            "k_tsr=0.5..1.5",
            "--objective",
            "rate + median_distance_m / 10",
            "--trials",
            "2",
            "--duration",
            "2",
            "--vary",
            "mass=0.9..1.1",
            "--generations",
            "2",
            "--population",
            "4",
            "--out",
            &out,
            "--best",
            &best,
        ]);
        assert_eq!(code, 0, "{text}{err}");
        (
            text,
            std::fs::read_to_string(&out).unwrap(),
            std::fs::read_to_string(&best).unwrap(),
        )
    };
    let (text, csv, best) = run("a");
    assert!(text.contains("generation   2/2: best"), "{text}");
    assert!(
        text.contains("check        on seeds the tuning never saw: spinal trials"),
        "{text}"
    );
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 8, "{csv}");
    assert!(csv.starts_with("generation,candidate,k_tsr,score,rate,ci_low,median_distance_m"));
    // Every candidate inside its range; the best is the highest score of them.
    let scores: Vec<f64> = rows.iter().map(|r| r[3].parse().unwrap()).collect();
    for r in &rows {
        let k: f64 = r[2].parse().unwrap();
        assert!((0.5..=1.5).contains(&k), "{k}");
    }
    let top = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(best.contains("[params]\nk_tsr = "), "{best}");
    assert!(best.contains(&format!("= {top:?}")), "{best} vs {top}");
    // The same seeds give the same search.
    let (_, csv2, best2) = run("b");
    assert_eq!(csv, csv2);
    assert_eq!(best, best2);
}

#[test]
fn bad_tune_flags_are_usage_errors() {
    let robot = robot();
    let base = [
        "tune",
        "circuits/robots/kimura_quadruped.circuit",
        "--robot",
        robot.as_str(),
        "--trials",
        "2",
        "--duration",
        "1",
    ];
    let cases: [(&[&str], &str); 4] = [
        (&["--param", "nosuch=0..1", "--objective", "rate"], "nosuch"),
        (
            &["--param", "k_tsr=0.5..1.5", "--objective", "rat"],
            "no summary field `rat`",
        ),
        (
            &["--param", "mass=0.9..1.1", "--objective", "rate"],
            "not tunable",
        ),
        (&["--param", "k_tsr=2..1", "--objective", "rate"], "k_tsr"),
    ];
    for (extra, said) in cases {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        let (code, out, err) = cli(&args);
        assert_eq!(code, 2, "{extra:?}: {out}{err}");
        assert!(err.contains(said), "{extra:?}: {err}");
    }
}
