//! `spinal tune`: CMA-ES ([`crate::cmaes`]) over circuit parameters, each candidate scored by a
//! trials campaign ([`crate::trials`]) on the *training* seeds (the campaign's seed) with its
//! family (`--vary`), and its objective an expression over that campaign's summary
//! (`rate`, `ci_low`, `median_distance_m`, ...; [`crate::success::SUMMARY_FIELDS`]).
//!
//! Every candidate of a generation runs its campaign on the same seeds, so the comparison
//! between candidates is paired. The result is a function of the campaign and the tuning seed
//! only. Claims should then be checked on seeds the tuning never saw (another `--seed`).

use crate::cmaes::Cmaes;
use crate::success::Condition;
use crate::trials::{self, ArmSummary, Campaign};

/// A tuned parameter and its range.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuned {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
}

/// `NAME=LO..HI`.
pub fn tuned(s: &str) -> Result<Tuned, String> {
    let v = trials::vary(s).map_err(|e| e.replace("--vary", "--param"))?;
    Ok(Tuned {
        name: v.key,
        lo: v.lo,
        hi: v.hi,
    })
}

/// What to tune, and how long.
pub struct Tuning<'a> {
    /// The campaign each candidate runs (its `sets` are the fixed parameters).
    pub campaign: Campaign<'a>,
    pub params: Vec<Tuned>,
    /// Maximised.
    pub objective: Condition,
    pub generations: usize,
    /// Candidates per generation (`None`: CMA-ES's default, `4 + 3 ln n`).
    pub population: Option<usize>,
    /// The search's own seed (the campaign's is the training seed set).
    pub seed: u64,
    /// Where the search starts (in parameter units; `None`: the middle of each range).
    pub start: Option<Vec<f64>>,
}

/// One scored candidate.
#[derive(Clone, Debug)]
pub struct Candidate {
    pub generation: usize,
    pub index: usize,
    pub values: Vec<f64>,
    pub score: f64,
    pub summary: ArmSummary,
}

/// The summary fields an objective reads.
pub fn summary_fields(s: &ArmSummary) -> serde_json::Value {
    let q = |x: Option<[f64; 3]>, k: usize| x.map_or(f64::NAN, |v| v[k]);
    let num = |x: f64| {
        serde_json::Number::from_f64(x).map_or(serde_json::Value::Null, serde_json::Value::Number)
    };
    serde_json::json!({
        "rate": num(s.rate),
        "ci_low": num(s.wilson.0),
        "ci_high": num(s.wilson.1),
        "successes": s.successes,
        "trials": s.n,
        "median_distance_m": num(q(s.distance, 1)),
        "q1_distance_m": num(q(s.distance, 0)),
        "q3_distance_m": num(q(s.distance, 2)),
        "median_speed_mps": num(q(s.speed, 1)),
        "q1_speed_mps": num(q(s.speed, 0)),
        "q3_speed_mps": num(q(s.speed, 2)),
    })
}

/// Scores the parameter values `x` (parameter units): their campaign's summary and objective.
pub fn score(t: &Tuning<'_>, x: &[f64]) -> (f64, ArmSummary) {
    let mut sets: Vec<(String, f64)> = t
        .campaign
        .sets
        .iter()
        .filter(|(n, _)| !t.params.iter().any(|p| &p.name == n))
        .cloned()
        .collect();
    sets.extend(t.params.iter().zip(x).map(|(p, &v)| (p.name.clone(), v)));
    let c = Campaign {
        sets,
        compare: None,
        ..t.campaign.clone()
    };
    let results = trials::run(&c, &mut |_| {});
    let summary = trials::summarise(&results, |r| &r.base);
    (t.objective.value(&summary_fields(&summary)), summary)
}

/// Runs the search; `progress(generation, best so far)` after every generation. Returns every
/// candidate, in order.
pub fn run(t: &Tuning<'_>, progress: &mut dyn FnMut(usize, &Candidate)) -> Vec<Candidate> {
    let unit = |p: &Tuned, v: f64| ((v - p.lo) / (p.hi - p.lo)).clamp(0.0, 1.0);
    let from_unit = |p: &Tuned, u: f64| p.lo + u * (p.hi - p.lo);
    let mean = match &t.start {
        Some(s) => t.params.iter().zip(s).map(|(p, &v)| unit(p, v)).collect(),
        None => vec![0.5; t.params.len()],
    };
    let mut es = Cmaes::new(mean, 0.3, t.population, t.seed);
    let mut all: Vec<Candidate> = Vec::new();
    for g in 0..t.generations {
        let xs = es.ask();
        let mut scores = Vec::with_capacity(xs.len());
        for (k, u) in xs.iter().enumerate() {
            let values: Vec<f64> = t
                .params
                .iter()
                .zip(u)
                .map(|(p, &v)| from_unit(p, v))
                .collect();
            let (s, summary) = score(t, &values);
            scores.push(s);
            all.push(Candidate {
                generation: g,
                index: k,
                values,
                score: s,
                summary,
            });
        }
        es.tell(&xs, &scores);
        if let Some(best) = best(&all) {
            progress(g, best);
        }
    }
    all
}

/// The best candidate (the first of equals; a NaN score never wins).
pub fn best(all: &[Candidate]) -> Option<&Candidate> {
    all.iter()
        .filter(|c| !c.score.is_nan())
        .fold(None, |b: Option<&Candidate>, c| match b {
            Some(b) if b.score >= c.score => Some(b),
            _ => Some(c),
        })
}

/// Every candidate as CSV: generation, index, the parameters, the score and the summary.
pub fn csv(t: &Tuning<'_>, all: &[Candidate]) -> String {
    let mut out = String::new();
    let mut header = vec!["generation".to_string(), "candidate".into()];
    header.extend(t.params.iter().map(|p| p.name.clone()));
    header.extend(
        ["score", "rate", "ci_low", "median_distance_m"]
            .iter()
            .map(|s| s.to_string()),
    );
    spinal_runtime::csv::push_line(&mut out, header);
    for c in all {
        let f = |x: f64| {
            if x.is_nan() {
                String::new()
            } else {
                format!("{x:?}")
            }
        };
        let mut row = vec![c.generation.to_string(), c.index.to_string()];
        row.extend(c.values.iter().map(|&v| f(v)));
        row.push(f(c.score));
        row.push(f(c.summary.rate));
        row.push(f(c.summary.wilson.0));
        row.push(f(c.summary.distance.map_or(f64::NAN, |d| d[1])));
        spinal_runtime::csv::push_line(&mut out, row);
    }
    out
}
