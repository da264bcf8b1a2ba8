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
    assert!(csv.starts_with(
        "generation,candidate,k_tsr,score,rate,ci_low,ci_high,successes,trials,q1_distance_m,median_distance_m"
    ));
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

/// `--out` is written after every generation and `--resume` goes on from it: one generation,
/// then resumed to three, is the three-generation search row for row; a file from another
/// search is refused.
#[test]
fn a_resumed_search_ends_where_an_uninterrupted_one_does() {
    let dir = scratch_dir("tune-resume");
    let robot = robot();
    let path = |n: &str| dir.join(n).display().to_string();
    let run = |generations: &str, out: &str, extra: &[&str]| {
        let mut args = vec![
            "tune",
            "circuits/robots/kimura_quadruped.circuit",
            "--robot",
            &robot,
            "--param",
            "k_tsr=0.5..1.5",
            "--param",
            "w_c=0.5..1.0",
            "--objective",
            "rate + median_distance_m",
            "--trials",
            "2",
            "--duration",
            "1",
            "--population",
            "3",
            "--generations",
            generations,
            "--out",
            out,
        ];
        args.extend_from_slice(extra);
        cli(&args)
    };
    let whole = path("whole.csv");
    let (code, _, err) = run("3", &whole, &[]);
    assert_eq!(code, 0, "{err}");
    let part = path("part.csv");
    let (code, _, err) = run("1", &part, &[]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(&part).unwrap().lines().count(),
        1 + 3
    );
    let (code, text, err) = run("3", &part, &["--resume", &part]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("resumed      3 candidates"), "{text}");
    assert_eq!(
        std::fs::read_to_string(&part).unwrap(),
        std::fs::read_to_string(&whole).unwrap()
    );
    // Another search (another tuning seed) asks for other candidates.
    let (code, _, err) = run(
        "3",
        &path("other.csv"),
        &["--resume", &whole, "--tune-seed", "5"],
    );
    assert_eq!(code, 1);
    assert!(err.contains("is not what this search asks for"), "{err}");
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
