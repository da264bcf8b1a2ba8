//! `spinal fmt`'s layout (`spinal_grammar::format`): over every circuit of the library, the
//! examples and the valid fixtures, the formatted file parses to the same syntax tree (spans
//! aside), keeps every comment, and formatting it again changes nothing.

use crate::support::root;

fn without_spans(f: &spinal_grammar::ast::File) -> String {
    let dbg = format!("{f:?}");
    // Spans print as `12..34` (or `#1:12..34`).
    let mut out = String::with_capacity(dbg.len());
    let b = dbg.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit()
            && (i == 0
                || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'.' || b[i - 1] == b'_'))
        {
            let mut j = i;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            if dbg[j..].starts_with("..") && b.get(j + 2).is_some_and(u8::is_ascii_digit) {
                let mut k = j + 2;
                while k < b.len() && b[k].is_ascii_digit() {
                    k += 1;
                }
                out.push('S');
                i = k;
                continue;
            }
        }
        out.push(b[i] as char);
        i += 1;
    }
    out
}

fn comment_texts(src: &str) -> Vec<String> {
    src.lines()
        .filter_map(|l| l.find("//").map(|k| l[k..].trim_end().to_string()))
        .collect()
}

pub fn corpus() -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for dir in ["circuits", "examples", "tests/fixtures/ok"] {
        let mut stack = vec![root().join(dir)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "circuit") {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

#[test]
fn formatting_keeps_the_tree_and_the_comments_and_is_idempotent() {
    let files = corpus();
    assert!(files.len() > 20, "{files:?}");
    for path in files {
        let src = std::fs::read_to_string(&path).unwrap();
        let Ok(before) = spinal_grammar::parse(0, &src) else {
            continue;
        };
        let once = spinal_grammar::format::format(&src)
            .unwrap_or_else(|d| panic!("{}: {d:?}", path.display()));
        let after = spinal_grammar::parse(0, &once).unwrap_or_else(|d| {
            panic!(
                "{} does not parse after formatting: {d:?}\n{once}",
                path.display()
            )
        });
        assert_eq!(
            without_spans(&before),
            without_spans(&after),
            "{}: the tree changed:\n{once}",
            path.display()
        );
        let mut want = comment_texts(&src);
        let mut got = comment_texts(&once);
        want.sort();
        got.sort();
        assert_eq!(want, got, "{}: comments changed", path.display());
        let twice = spinal_grammar::format::format(&once).unwrap();
        assert_eq!(once, twice, "{}: not idempotent", path.display());
    }
}

/// The library is kept in the canonical layout (`.ci/run` checks it with `spinal fmt --check`).
#[test]
fn the_library_is_formatted() {
    let (code, out, err) =
        crate::support::cli(&["fmt", "--check", root().join("circuits").to_str().unwrap()]);
    assert_eq!(code, 0, "run `spinal fmt circuits/`:\n{out}{err}");
}

/// `spinal fmt` rewrites in place and `--check` reports without writing; a file that does not
/// parse is its diagnostic, and is left alone.
#[test]
fn fmt_rewrites_checks_and_reports_errors() {
    let dir = crate::support::scratch_dir("fmt");
    let f = dir.join("a.circuit");
    let messy = "circuit A {\n  param k=2 // gain\n      output o=k*( 1+2 )\n}\n";
    std::fs::write(&f, messy).unwrap();
    let p = f.to_str().unwrap();
    let (code, out, _) = crate::support::cli(&["fmt", "--check", p]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("not formatted"), "{out}");
    assert_eq!(
        std::fs::read_to_string(&f).unwrap(),
        messy,
        "--check wrote the file"
    );
    let (code, _, err) = crate::support::cli(&["fmt", p]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(&f).unwrap(),
        "circuit A {\n    param k = 2 // gain\n    output o = k * (1 + 2)\n}\n"
    );
    let bad = dir.join("b.circuit");
    std::fs::write(&bad, "circuit B { output o = }\n").unwrap();
    let (code, _, err) = crate::support::cli(&["fmt", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("error[E0101]"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&bad).unwrap(),
        "circuit B { output o = }\n"
    );
    std::fs::remove_dir_all(&dir).ok();
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 200, .. Default::default() })]

    /// Generated circuits (the JIT-vs-interpreter generator, with events): formatting keeps the
    /// tree and is idempotent.
    #[test]
    fn generated_circuits_keep_their_tree(seed in 1u64..u64::MAX, events: bool) {
        let src = crate::jit::Gen { s: seed, events }.circuit();
        let before = spinal_grammar::parse(0, &src).unwrap();
        let once = spinal_grammar::format::format(&src).unwrap();
        let after = spinal_grammar::parse(0, &once).unwrap_or_else(|d| panic!("{d:?}\n{once}"));
        proptest::prop_assert_eq!(without_spans(&before), without_spans(&after), "{}", once);
        proptest::prop_assert_eq!(spinal_grammar::format::format(&once).unwrap(), once.clone());
    }
}

/// Cases the parser's grammar makes delicate: an ODE coefficient must stay a primary, and a
/// range starting with `1.` keeps the space before `..` (`1...2` reads as `1 .. .2`).
#[test]
fn delicate_spellings_survive() {
    let src = "circuit B {\n    param k = 2\n    state x = 1\n    (k ^ 2) * d(x)/dt = -x\n    output o = x { range 0. .. 3 }\n}\n";
    let before = spinal_grammar::parse(0, src).unwrap();
    let once = spinal_grammar::format::format(src).unwrap();
    let after = spinal_grammar::parse(0, &once).unwrap_or_else(|d| panic!("{d:?}\n{once}"));
    assert_eq!(without_spans(&before), without_spans(&after), "{once}");
    assert!(once.contains("(k ^ 2) * d(x)/dt"), "{once}");
    assert_eq!(spinal_grammar::format::format(&once).unwrap(), once);
}

/// Trailing comments set apart in a column stay a column (padded after the run's longest
/// code); a lone one gets one space. A comment at the top of an `else` block stays there.
#[test]
fn aligned_trailing_comments_and_else_comments_stay_put() {
    let src = "circuit C {\n    param a = 1.0     // the first\n    param bb = 2.0    // the second\n    param c = 3 // alone\n\n    param d = 4       // lone but apart\n    for i in 0..2 {\n        if i > 0 {\n            // then\n            let p = 1\n            // then's last\n        } else {\n            // else\n            let q = 2\n        }\n    }\n    output o = a\n}\n";
    let out = spinal_grammar::format::format(src).unwrap();
    let want = "circuit C {\n    param a = 1.0  // the first\n    param bb = 2.0 // the second\n    param c = 3    // alone\n\n    param d = 4 // lone but apart\n    for i in 0..2 {\n        if i > 0 {\n            // then\n            let p = 1\n            // then's last\n        } else {\n            // else\n            let q = 2\n        }\n    }\n    output o = a\n}\n";
    assert_eq!(out, want, "\n{out}");
    assert_eq!(
        spinal_grammar::format::format(&out).unwrap(),
        out,
        "idempotent"
    );
    // Comments one space after their code, on consecutive lines: left as they are.
    let plain =
        "circuit D {\n    param a = 1.0 // one\n    param bb = 2.0 // two\n    output o = a\n}\n";
    assert_eq!(spinal_grammar::format::format(plain).unwrap(), plain);
}
