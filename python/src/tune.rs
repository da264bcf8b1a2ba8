//! `spinal.Tuner`: the search of `spinal tune` (`spinal_lab::tune::Search`, CMA-ES over
//! parameter ranges) and its objective over a campaign summary, driven from Python: `ask()` the
//! candidates of a generation, run their campaigns anywhere (`spinal.trials` here,
//! `spinal.ray.trials` on a cluster), `tell()` their tables. `spinal.tune` and
//! `spinal.ray.tune` are that loop.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spinal_lab::success::Condition;
use spinal_lab::tune::{self, Search, Tuned};

/// Tuner(params, objective, population=None, seed=0, start=None)
///
/// `params` maps each tuned circuit parameter to its range `(lo, hi)`; `objective` is
/// `spinal tune --objective`'s expression over a campaign summary (`rate`, `ci_low`,
/// `median_distance_m`, ...), maximised; `start` maps parameters to where the search starts
/// (default: the middle of each range). The same arguments and the same scores give the same
/// candidates.
#[pyclass(module = "spinal")]
pub struct Tuner {
    names: Vec<String>,
    search: Search,
    objective: Condition,
    asked: Option<Vec<Vec<f64>>>,
    generation: usize,
    /// (generation, candidate, values, score, summary fields)
    history: Vec<(usize, usize, Vec<f64>, f64, serde_json::Value)>,
}

#[pymethods]
impl Tuner {
    #[new]
    #[pyo3(signature = (params, objective, population = None, seed = 0, start = None, step = spinal_lab::tune::DEFAULT_STEP))]
    fn new(
        params: Vec<(String, (f64, f64))>,
        objective: &str,
        population: Option<usize>,
        seed: u64,
        start: Option<std::collections::HashMap<String, f64>>,
        step: f64,
    ) -> PyResult<Tuner> {
        spinal_lab::tune::check_step(step)
            .map_err(|e| PyValueError::new_err(format!("`step`: {e}")))?;
        if params.is_empty() {
            return Err(PyValueError::new_err("`params`: nothing to tune"));
        }
        let tuned: Vec<Tuned> = params
            .iter()
            .map(|(name, (lo, hi))| {
                if lo.is_finite() && hi.is_finite() && lo < hi {
                    Ok(Tuned {
                        name: name.clone(),
                        lo: *lo,
                        hi: *hi,
                    })
                } else {
                    Err(PyValueError::new_err(format!(
                        "`params` of `{name}`: expected (lo, hi) with lo < hi"
                    )))
                }
            })
            .collect::<PyResult<_>>()?;
        if population.is_some_and(|p| !(2..=1000).contains(&p)) {
            return Err(PyValueError::new_err("`population` must be 2..1000"));
        }
        let objective = Condition::objective(objective).map_err(PyValueError::new_err)?;
        let start = match start {
            None => None,
            Some(m) => {
                if let Some(k) = m.keys().find(|k| !tuned.iter().any(|t| &t.name == *k)) {
                    return Err(PyValueError::new_err(format!(
                        "`start` names `{k}`, which is not tuned"
                    )));
                }
                Some(
                    tuned
                        .iter()
                        .map(|t| m.get(&t.name).copied().unwrap_or(0.5 * (t.lo + t.hi)))
                        .collect::<Vec<f64>>(),
                )
            }
        };
        Ok(Tuner {
            names: tuned.iter().map(|t| t.name.clone()).collect(),
            search: Search::new(&tuned, start.as_deref(), population, seed, step),
            objective,
            asked: None,
            generation: 0,
            history: Vec::new(),
        })
    }

    /// The next generation's candidates: a list of `{name: value}`.
    fn ask(&mut self) -> PyResult<Vec<std::collections::BTreeMap<String, f64>>> {
        if self.asked.is_some() {
            return Err(PyValueError::new_err(
                "`ask()` twice: `tell()` the scores of the candidates first",
            ));
        }
        let xs = self.search.ask();
        let out = xs
            .iter()
            .map(|x| self.names.iter().cloned().zip(x.iter().copied()).collect())
            .collect();
        self.asked = Some(xs);
        Ok(out)
    }

    /// Scores the candidates `ask()` gave from their campaigns' tables (`spinal.trials`'s
    /// first value, one per candidate, in order) and moves the search on; returns the scores.
    fn tell(&mut self, tables: Vec<Bound<'_, PyDict>>) -> PyResult<Vec<f64>> {
        let Some(xs) = self.asked.take() else {
            return Err(PyValueError::new_err("`tell()` before `ask()`"));
        };
        if tables.len() != xs.len() {
            let n = xs.len();
            self.asked = Some(xs);
            return Err(PyValueError::new_err(format!(
                "{} tables for {n} candidates",
                tables.len()
            )));
        }
        let mut scores = Vec::with_capacity(xs.len());
        let mut fields = Vec::with_capacity(xs.len());
        for t in &tables {
            let column = |name: &str| -> PyResult<Bound<'_, PyAny>> {
                t.get_item(name)?.ok_or_else(|| {
                    PyValueError::new_err(format!("a table without `{name}` (not a trials table)"))
                })
            };
            let list = |name: &str| -> PyResult<Bound<'_, PyAny>> {
                let c = column(name)?;
                if c.hasattr("tolist")? {
                    c.call_method0("tolist")
                } else {
                    Ok(c)
                }
            };
            // Only the given arm's rows: a table with a `compare` arm has both.
            let arm: Vec<String> = column("arm")?.extract()?;
            let keep = |v: Vec<f64>| -> Vec<f64> {
                v.into_iter()
                    .zip(&arm)
                    .filter(|(_, a)| a.as_str() == "base")
                    .map(|(x, _)| x)
                    .collect()
            };
            let success: Vec<bool> = list("success")?
                .extract::<Vec<bool>>()?
                .into_iter()
                .zip(&arm)
                .filter(|(_, a)| a.as_str() == "base")
                .map(|(x, _)| x)
                .collect();
            let dist = keep(list("distance_m")?.extract()?);
            let speed = keep(list("mean_speed_mps")?.extract()?);
            let summary = spinal_lab::trials::summarise_columns(&success, &dist, &speed);
            let f = tune::summary_fields(&summary);
            scores.push(self.objective.value(&f));
            fields.push(f);
        }
        self.search.tell(&scores).map_err(PyValueError::new_err)?;
        for (k, ((x, s), f)) in xs.into_iter().zip(&scores).zip(fields).enumerate() {
            self.history.push((self.generation, k, x, *s, f));
        }
        self.generation += 1;
        Ok(scores)
    }

    /// Generations told so far.
    #[getter]
    fn generation(&self) -> usize {
        self.generation
    }

    /// The best candidate so far as `{"params": {...}, "score": s, "summary": {...}}`, or None
    /// (a NaN score never wins; the first of equals does).
    #[getter]
    fn best<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let best = self.history.iter().filter(|h| !h.3.is_nan()).fold(
            None,
            |b: Option<&(_, _, _, f64, _)>, h| match b {
                Some(b) if b.3 >= h.3 => Some(b),
                _ => Some(h),
            },
        );
        best.map(|h| self.row(py, h)).transpose()
    }

    /// Every candidate told, in order: `{"generation", "candidate", "params", "score",
    /// "summary"}`.
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.history.iter().map(|h| self.row(py, h)).collect()
    }
}

impl Tuner {
    fn row<'py>(
        &self,
        py: Python<'py>,
        h: &(usize, usize, Vec<f64>, f64, serde_json::Value),
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("generation", h.0)?;
        d.set_item("candidate", h.1)?;
        let p = PyDict::new(py);
        for (n, v) in self.names.iter().zip(&h.2) {
            p.set_item(n, v)?;
        }
        d.set_item("params", p)?;
        d.set_item("score", h.3)?;
        let json = py.import("json")?;
        d.set_item("summary", json.call_method1("loads", (h.4.to_string(),))?)?;
        Ok(d)
    }
}
