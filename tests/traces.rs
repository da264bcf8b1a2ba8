//! Trace snapshots of every library circuit: the first steps, exactly as `spinal run` prints
//! them, plus every 100th of the next 2,000 steps.

use crate::support::{compile, csv_trace, interp, rel};

#[test]
fn library_traces() {
    insta::glob!("../circuits", "**/*.circuit", |path| {
        let mut c = interp(compile(rel(path).to_str().expect("utf8")), &[]);
        let full = csv_trace(&mut c, 2000);
        let kept: Vec<&str> = full
            .lines()
            .enumerate()
            .filter(|(i, _)| *i <= 20 || i % 100 == 0)
            .map(|(_, l)| l)
            .collect();
        insta::assert_snapshot!(kept.join("\n"));
    });
}
