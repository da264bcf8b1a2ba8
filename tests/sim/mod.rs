//! Simulated robots: the MuJoCo backend (`backend`) and `spinal sim` with the seed robots and
//! their closed-loop claims (`quadruped`, `dacbot`).

mod amos;
mod backend;
mod crab;
mod dacbot;
mod gait;
mod quadruped;

use std::collections::BTreeMap;

/// A `spinal sim --record` file as named columns (empty fields read as NaN).
pub fn columns(text: &str) -> BTreeMap<String, Vec<f64>> {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: BTreeMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for l in lines {
        for (h, x) in header.iter().zip(l.split(',')) {
            cols.get_mut(h).unwrap().push(x.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}
