//! One `spinal trials` campaign in-process, as a claim test over a family reads it: the summary
//! (`--json`) and the table (`--out`) by column.

use std::collections::BTreeMap;

use crate::support::{cli, csv_fields, root, scratch_dir};

pub struct Campaign {
    pub summary: serde_json::Value,
    pub rows: Vec<BTreeMap<String, String>>,
}

impl Campaign {
    pub fn rate(&self) -> f64 {
        self.summary["base"]["rate"].as_f64().unwrap()
    }

    /// A numeric cell (NaN when empty).
    pub fn num(row: &BTreeMap<String, String>, k: &str) -> f64 {
        row.get(k)
            .unwrap_or_else(|| panic!("no column `{k}` in {row:?}"))
            .parse()
            .unwrap_or(f64::NAN)
    }

    /// The rows of one arm (`base` or `compare`).
    pub fn arm(&self, arm: &str) -> impl Iterator<Item = &BTreeMap<String, String>> {
        self.rows.iter().filter(move |r| r["arm"] == arm)
    }

    /// The base arm's successes.
    pub fn successes(&self) -> usize {
        self.arm("base").filter(|r| r["success"] == "1").count()
    }

    /// One column of the base arm, in trial order.
    pub fn column(&self, k: &str) -> Vec<f64> {
        self.arm("base").map(|r| Campaign::num(r, k)).collect()
    }
}

/// `spinal trials CIRCUIT --robot ROBOT --trials N --seed SEED --json --out … ARGS…` (the robot
/// path from the repository's root); `name` names its scratch folder.
pub fn campaign(
    name: &str,
    circuit: &str,
    robot: &str,
    trials: usize,
    seed: &str,
    args: &[&str],
) -> Campaign {
    let robot = root().join(robot);
    let out = scratch_dir(&format!("campaign-{name}")).join("trials.csv");
    let trials = trials.to_string();
    let mut argv = vec![
        "trials",
        circuit,
        "--robot",
        robot.to_str().unwrap(),
        "--trials",
        &trials,
        "--seed",
        seed,
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    argv.extend_from_slice(args);
    let (code, text, err) = cli(&argv);
    assert_eq!(code, 0, "{text}{err}");
    let summary: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines();
    let header = csv_fields(lines.next().unwrap());
    let rows = lines
        .map(|l| header.iter().cloned().zip(csv_fields(l)).collect())
        .collect();
    println!("{name}:\n{text}");
    Campaign { summary, rows }
}
