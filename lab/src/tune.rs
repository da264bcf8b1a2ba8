//! `spinal tune`: CMA-ES ([`crate::cmaes`]) over circuit parameters and the robot file's model
//! values (`[values]`), each candidate scored by a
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
    /// The first step, as a fraction of each range ([`DEFAULT_STEP`]; smaller refines a
    /// controller that already works).
    pub step: f64,
}

/// The first step of the search when none is given: 0.3 of each range.
pub const DEFAULT_STEP: f64 = 0.3;

/// Why `step` cannot be a search's first step, if it cannot.
pub fn check_step(step: f64) -> Result<(), String> {
    if step.is_finite() && step > 0.0 && step <= 1.0 {
        Ok(())
    } else {
        Err(format!(
            "the first step must be in (0, 1] of each range, not {step}"
        ))
    }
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

/// Scores the parameter values `x` (parameter units): their campaign's summary and objective;
/// `progress` gets the number of trials done.
pub fn score(t: &Tuning<'_>, x: &[f64], progress: &mut dyn FnMut(usize)) -> (f64, ArmSummary) {
    let mut sets: Vec<(String, f64)> = t
        .campaign
        .sets
        .iter()
        .filter(|(n, _)| !t.params.iter().any(|p| &p.name == n))
        .cloned()
        .collect();
    let mut model = t.campaign.model.clone();
    for (p, &v) in t.params.iter().zip(x) {
        if trials::is_model_key(t.campaign.robot, &p.name) {
            model.push(format!("{}={v:?}", p.name));
        } else {
            sets.push((p.name.clone(), v));
        }
    }
    let c = Campaign {
        sets,
        model,
        compare: None,
        ..t.campaign.clone()
    };
    let keep_going = &mut |done| {
        progress(done);
        crate::work_queue::Keep::Continue(())
    };
    let Ok(results) = trials::run(&c, keep_going) else {
        unreachable!("a progress that always continues never stops the trials")
    };
    let summary = trials::summarise(&results, |r| &r.base);
    (t.objective.value(&summary_fields(&summary)), summary)
}

/// The CMA-ES over parameter ranges: candidates in parameter units, searched on the unit box.
pub struct Search {
    params: Vec<Tuned>,
    es: Cmaes,
    asked: Vec<Vec<f64>>,
}

impl Search {
    /// Starts at `start` (parameter units, clamped into the ranges; `None`: the middle of each).
    pub fn new(
        params: &[Tuned],
        start: Option<&[f64]>,
        population: Option<usize>,
        seed: u64,
        step: f64,
    ) -> Search {
        let mean = match start {
            Some(s) => params
                .iter()
                .zip(s)
                .map(|(p, &v)| ((v - p.lo) / (p.hi - p.lo)).clamp(0.0, 1.0))
                .collect(),
            None => vec![0.5; params.len()],
        };
        Search {
            params: params.to_vec(),
            es: Cmaes::new(mean, step, population, seed),
            asked: Vec::new(),
        }
    }

    /// The next generation's candidates, in parameter units.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        self.asked = self.es.ask();
        self.asked
            .iter()
            .map(|u| {
                self.params
                    .iter()
                    .zip(u)
                    .map(|(p, &v)| p.lo + v * (p.hi - p.lo))
                    .collect()
            })
            .collect()
    }

    /// The scores of the candidates `ask` gave (maximised; NaN is the worst).
    pub fn tell(&mut self, scores: &[f64]) -> Result<(), String> {
        if scores.len() != self.asked.len() {
            return Err(format!(
                "{} scores for {} candidates",
                scores.len(),
                self.asked.len()
            ));
        }
        self.es.tell(&self.asked, scores);
        Ok(())
    }
}

/// Where the search is: generation and candidate (from 0) and the trials of that candidate done.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    pub generation: usize,
    pub candidate: usize,
    pub population: usize,
    pub trials_done: usize,
}

/// Runs the search. `resume` holds the candidates of an earlier run of the same search (its
/// CSV, [`parse_csv`]): the search asks for the same candidates again and takes their scores
/// instead of running them, so a resumed search ends exactly where an uninterrupted one does.
/// `progress` hears of every trial; `generation(g, every candidate so far)` runs after every
/// generation. Returns every candidate, in order, or why `resume` is not this search's.
pub fn run(
    t: &Tuning<'_>,
    resume: &[Candidate],
    progress: &mut dyn FnMut(Progress),
    generation: &mut dyn FnMut(usize, &[Candidate]),
) -> Result<Vec<Candidate>, String> {
    let mut search = Search::new(&t.params, t.start.as_deref(), t.population, t.seed, t.step);
    let mut all: Vec<Candidate> = Vec::new();
    for g in 0..t.generations {
        let xs = search.ask();
        let population = xs.len();
        let mut scores = Vec::with_capacity(population);
        for (k, values) in xs.into_iter().enumerate() {
            let done = resume.get(all.len());
            let (s, summary) = match done {
                Some(c) if c.generation == g && c.index == k && c.values == values => {
                    (c.score, c.summary.clone())
                }
                Some(c) => {
                    let asked: Vec<String> = t
                        .params
                        .iter()
                        .zip(&values)
                        .map(|(p, v)| format!("{}={v:?}", p.name))
                        .collect();
                    return Err(format!(
                        "row {} of the file (generation {}, candidate {}) is not what this \
                         search asks for there (generation {g}, candidate {k}: {}): the file is \
                         another search's (other `--param` ranges, `--population`, \
                         `--tune-seed`, `--step`, start values or flags)",
                        all.len() + 1,
                        c.generation + 1,
                        c.index + 1,
                        asked.join(" ")
                    ));
                }
                None => score(t, &values, &mut |trials_done| {
                    progress(Progress {
                        generation: g,
                        candidate: k,
                        population,
                        trials_done,
                    })
                }),
            };
            scores.push(s);
            all.push(Candidate {
                generation: g,
                index: k,
                values,
                score: s,
                summary,
            });
        }
        search.tell(&scores)?;
        generation(g, &all);
    }
    Ok(all)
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

/// The CSV columns after the parameters.
const CSV_COLUMNS: [&str; 12] = [
    "score",
    "rate",
    "ci_low",
    "ci_high",
    "successes",
    "trials",
    "q1_distance_m",
    "median_distance_m",
    "q3_distance_m",
    "q1_speed_mps",
    "median_speed_mps",
    "q3_speed_mps",
];

/// Every candidate as CSV: generation, index, the parameters, the score and the summary.
pub fn csv(t: &Tuning<'_>, all: &[Candidate]) -> String {
    let mut out = String::new();
    let mut header = vec!["generation".to_string(), "candidate".into()];
    header.extend(t.params.iter().map(|p| p.name.clone()));
    header.extend(CSV_COLUMNS.iter().map(|s| s.to_string()));
    spinal_runtime::csv::push_line(&mut out, header);
    let f = trials::csv_cell;
    for c in all {
        let s = &c.summary;
        let q = |x: Option<[f64; 3]>| x.unwrap_or([f64::NAN; 3]);
        let mut row = vec![c.generation.to_string(), c.index.to_string()];
        row.extend(c.values.iter().map(|&v| f(v)));
        row.extend([c.score, s.rate, s.wilson.0, s.wilson.1].map(f));
        row.push(s.successes.to_string());
        row.push(s.n.to_string());
        row.extend(q(s.distance).map(f));
        row.extend(q(s.speed).map(f));
        spinal_runtime::csv::push_line(&mut out, row);
    }
    out
}

/// The candidates of a CSV that [`csv`] wrote for a search over the same parameters (to resume
/// it with [`run`]).
pub fn parse_csv(t: &Tuning<'_>, text: &str) -> Result<Vec<Candidate>, String> {
    let mut lines = text.lines();
    let mut expected = vec!["generation".to_string(), "candidate".into()];
    expected.extend(t.params.iter().map(|p| p.name.clone()));
    expected.extend(CSV_COLUMNS.iter().map(|s| s.to_string()));
    let header = lines.next().unwrap_or("");
    if header != expected.join(",") {
        return Err(format!(
            "its header is `{header}`, and this search's would be `{}` (the same `--param` \
             names in the same order)",
            expected.join(",")
        ));
    }
    let n = t.params.len();
    let mut out = Vec::new();
    for (row, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let bad = |what: &str| format!("row {}: {what}: `{line}`", row + 1);
        if cells.len() != expected.len() {
            return Err(bad(&format!(
                "{} fields, not {}",
                cells.len(),
                expected.len()
            )));
        }
        let int = |k: usize| {
            cells[k]
                .parse::<usize>()
                .map_err(|_| bad("not a whole number"))
        };
        let num = |k: usize| {
            if cells[k].is_empty() {
                Ok(f64::NAN)
            } else {
                cells[k].parse::<f64>().map_err(|_| bad("not a number"))
            }
        };
        let at = 2 + n;
        let triple = |k: usize| -> Result<Option<[f64; 3]>, String> {
            let v = [num(k)?, num(k + 1)?, num(k + 2)?];
            Ok((!v.iter().all(|x| x.is_nan())).then_some(v))
        };
        out.push(Candidate {
            generation: int(0)?,
            index: int(1)?,
            values: (0..n).map(|k| num(2 + k)).collect::<Result<_, _>>()?,
            score: num(at)?,
            summary: ArmSummary {
                rate: num(at + 1)?,
                wilson: (num(at + 2)?, num(at + 3)?),
                successes: int(at + 4)?,
                n: int(at + 5)?,
                distance: triple(at + 6)?,
                speed: triple(at + 9)?,
                worst: Vec::new(),
            },
        });
    }
    Ok(out)
}
