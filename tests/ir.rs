//! IR dumps of every library circuit (ring1000 as a summary: its full dump is 1,000 copies of
//! the Matsuoka oscillator).

use spinal_compiler::ir::display::dump;

use crate::support::{compile, rel};

#[test]
fn library_ir() {
    insta::glob!("../circuits", "**/*.circuit", |path| {
        let c = compile(rel(path).to_str().expect("utf8 path"));
        let text = dump(&c.checked);
        if text.lines().count() > 2000 {
            let ir = c.checked.ir();
            let keep: Vec<&str> = text
                .lines()
                .filter(|l| {
                    !l.contains('[')
                        || l.contains("[0]")
                        || l.contains("[999]")
                        || l.starts_with("  out")
                })
                .collect();
            let summary = format!(
                "{} states, {} values, {} params, {} outputs; lines for element 0 and 999 only:\n{}",
                ir.states.len(),
                ir.values.len(),
                ir.params.len(),
                ir.outputs.len(),
                keep.join("\n")
            );
            insta::assert_snapshot!(summary);
        } else {
            insta::assert_snapshot!(text);
        }
    });
}
