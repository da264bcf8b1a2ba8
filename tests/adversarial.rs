//! Malformed and hostile input: every stage must answer with diagnostics, never a panic or a
//! stack overflow. Runs on the test harness's small (2 MiB) thread stacks on purpose.

use proptest::prelude::*;
use spinal_compiler::pipeline::{Options, compile_str};

fn must_fail(src: &str) -> Vec<String> {
    match compile_str("bad.circuit", src, &Options::default()) {
        Ok(_) => panic!("accepted: {:.200}", src),
        Err(f) => {
            assert!(!f.diags.is_empty());
            f.diags
                .iter()
                .map(|d| d.code.as_str().to_string())
                .collect()
        }
    }
}

#[test]
fn empty_and_blank_files() {
    assert_eq!(must_fail(""), vec!["E0212"]);
    assert_eq!(must_fail("   \n// only a comment\n"), vec!["E0212"]);
}

#[test]
fn binary_garbage() {
    let bytes: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let mut loader = spinal_compiler::sources::MemLoader::default();
    loader.files.insert("bin.circuit".into(), bytes);
    let r = spinal_compiler::pipeline::compile(
        std::path::Path::new("bin.circuit"),
        &mut loader,
        &Options::default(),
    );
    let f = r.expect_err("binary input accepted");
    assert_eq!(f.diags[0].code.as_str(), "E0104");
    // Valid UTF-8 with control characters is a syntax error.
    assert_eq!(must_fail("circuit \u{1}\u{2} {}"), vec!["E0101"]);
}

#[test]
fn megabytes_of_nested_brackets() {
    let deep = format!(
        "circuit A {{ output o = {}1{} }}",
        "(".repeat(1 << 20),
        ")".repeat(1 << 20)
    );
    assert_eq!(must_fail(&deep), vec!["E0102"]);
    let braces = "{".repeat(3 << 20);
    assert_eq!(must_fail(&braces), vec!["E0102"]);
    let arrays = format!(
        "circuit A {{ param w[1] = {}1{} }}",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    assert_eq!(must_fail(&arrays), vec!["E0102"]);
}

#[test]
fn deep_nesting_without_brackets() {
    let ifs = format!(
        "circuit A {{ output o = {} 1 {} }}",
        "if true then ".repeat(50_000),
        "else 0 ".repeat(50_000)
    );
    assert_eq!(must_fail(&ifs), vec!["E0102"]);
    let negs = format!("circuit A {{ output o = {}1 }}", "- ".repeat(500_000));
    assert_eq!(must_fail(&negs), vec!["E0102"]);
    let nots = format!("circuit A {{ output o = {}true }}", "not ".repeat(200_000));
    assert_eq!(must_fail(&nots), vec!["E0102"]);
    let pows = format!("circuit A {{ output o = 1{} }}", "^1".repeat(200_000));
    assert_eq!(must_fail(&pows), vec!["E0102"]);
    let chain = format!("circuit A {{ output o = 1{} }}", " + 1".repeat(300_000));
    assert_eq!(must_fail(&chain), vec!["E0102"]);
}

#[test]
fn huge_files() {
    let big = "// padding\n".repeat(600_000);
    assert_eq!(must_fail(&big), vec!["E0103"]);
    // Just under the limit: many valid statements still compile.
    let mut src = String::from("circuit A {\n");
    for i in 0..20_000 {
        src.push_str(&format!("  param p{i} = {i}\n"));
    }
    src.push_str("  output o = p19999\n}\n");
    assert!(compile_str("big.circuit", &src, &Options::default()).is_ok());
}

#[test]
fn huge_arrays_and_loops_are_bounded() {
    assert!(must_fail("circuit A { param w[100000][100000] = 0 }").contains(&"E0313".to_string()));
    assert!(
        must_fail("circuit A { state x = 0  for i in 0..1000000000 { x(t+1) = i } }")
            .contains(&"E0305".to_string())
    );
    assert!(
        must_fail("circuit G { output y = 1 } circuit A { node g[2000000] = G() }")
            .contains(&"E0305".to_string())
    );
    assert!(must_fail("circuit A { delay h[1e12] = 0 }").contains(&"E0305".to_string()));
}

#[test]
fn long_sums_do_not_overflow_later_stages() {
    // sum() unrolls into a long chain; lowering, checking, printing and running are iterative.
    let src = "circuit A { param w[20000] = 1  output o = sum(j in 0..20000: w[j]) }";
    let c = compile_str("s.circuit", src, &Options::default()).expect("compiles");
    let dump = spinal_compiler::ir::display::dump(&c.checked);
    assert!(
        dump.contains("<e"),
        "deep expressions are printed up to a depth limit"
    );
    let mut i = crate::support::interp(c, &[]);
    assert_eq!(crate::support::run_rows(&mut i, 1)[0], vec![20000.0]);
}

const TOKENS: &[&str] = &[
    "circuit",
    "A",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    "param",
    "state",
    "let",
    "node",
    "input",
    "output",
    "delay",
    "for",
    "in",
    "then",
    "if",
    "else",
    "and",
    "or",
    "not",
    "x",
    "y",
    "=",
    "==",
    "+",
    "-",
    "*",
    "/",
    "%",
    "^",
    "1",
    "0.5",
    "1e3",
    "..",
    ",",
    ":",
    ";",
    ".",
    "d",
    "dt",
    "t",
    "(t+1)",
    "tanh",
    "sum",
    "true",
    "import",
    "\"f.circuit\"",
    "///",
    "//",
    "\n",
    "0..3",
    "x(t+1)",
    "d(x)/dt",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(s in "\\PC{0,300}") {
        let _ = compile_str("r.circuit", &s, &Options::default());
    }

    #[test]
    fn random_token_soup_never_panics(toks in proptest::collection::vec(0..TOKENS.len(), 0..80)) {
        let src: Vec<&str> = toks.iter().map(|&i| TOKENS[i]).collect();
        let _ = compile_str("r.circuit", &src.join(" "), &Options::default());
    }

    #[test]
    fn mutated_valid_circuits_never_panic(pos in 0usize..1000, del in 0usize..8, ins in 0..TOKENS.len()) {
        let base = include_str!("../circuits/bench/quad4.circuit").replace("import \"../neurons/matsuoka.circuit\"", "")
            + include_str!("../circuits/neurons/matsuoka.circuit");
        let p = pos.min(base.len());
        let p = (0..=p).rev().find(|&i| base.is_char_boundary(i)).unwrap_or(0);
        let e = (p + del).min(base.len());
        let e = (e..=base.len()).find(|&i| base.is_char_boundary(i)).unwrap_or(base.len());
        let src = format!("{}{}{}", &base[..p], TOKENS[ins], &base[e..]);
        if let Ok(c) = compile_str("m.circuit", &src, &Options::default()) {
            // Whatever compiles also runs a few steps without panicking.
            let mut i = crate::support::interp(c, &[]);
            let _ = crate::support::run_rows(&mut i, 3);
        }
    }
}

#[test]
fn deepest_accepted_inputs_compile_and_run_on_a_small_stack() {
    // Runs on the test harness's 2 MiB stack: every recursive stage must fit.
    let depth = spinal_grammar::MAX_EXPR_DEPTH as usize - 2;
    let chain = format!(
        "circuit A {{ state x = 0  x(t+1) = x{}  output o = x }}",
        " + 1".repeat(depth)
    );
    let c = compile_str("chain.circuit", &chain, &Options::default())
        .expect("a chain just under the limit compiles");
    let mut i = crate::support::interp(c, &[]);
    assert_eq!(
        crate::support::run_rows(&mut i, 2)[1],
        vec![2.0 * depth as f64]
    );
    let b = spinal_grammar::MAX_BRACKET_DEPTH - 2;
    let parens = format!(
        "circuit A {{ output o = {}tanh(1){} }}",
        "(-".repeat(b / 2),
        ")".repeat(b / 2)
    );
    assert!(compile_str("p.circuit", &parens, &Options::default()).is_ok());
    let ifs = format!(
        "circuit A {{ input c: bool = true  output o = {} 1 {} }}",
        "if c then ".repeat(60),
        "else 0 ".repeat(60)
    );
    assert!(compile_str("i.circuit", &ifs, &Options::default()).is_ok());
}

/// `f()` on its own thread, or a failure naming `what` if it has not finished within `secs`
/// (these inputs used to take exponential time: a hang, not a panic).
fn within<T: Send + 'static>(secs: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let _ = tx.send(f());
        })
        .expect("a thread");
    rx.recv_timeout(std::time::Duration::from_secs(secs))
        .unwrap_or_else(|_| panic!("{what}: not finished after {secs} s"))
}

#[test]
fn an_argument_read_twice_in_nested_calls_is_walked_once() {
    // `sq(sq(...sq(u)...))`: the argument is one expression read twice by each body, so the
    // IR is a DAG of 2 × 45 nodes whose tree would have 2^45 leaves. The value order walked
    // the tree (review of the third speed pass), and `--emit ir` printed it.
    let depth = spinal_grammar::MAX_BRACKET_DEPTH - 3;
    let src = format!(
        "fn sq(x) = x * x\ncircuit Deep {{ input u = 1.0  output o = {}u{} }}",
        "sq(".repeat(depth),
        ")".repeat(depth)
    );
    let rows = within(60, "45 nested calls", move || {
        let c = compile_str("deep.circuit", &src, &Options::default()).expect("compiles");
        assert!(
            c.checked.ir().exprs.len() < 10 * depth,
            "the IR stays linear"
        );
        let dump = spinal_compiler::ir::display::dump(&c.checked);
        assert!(
            dump.len() < 100_000 && dump.contains("<e"),
            "the dump is bounded"
        );
        let mut i = crate::support::interp(c, &[]);
        crate::support::run_rows(&mut i, 1)
    });
    assert_eq!(rows[0], vec![1.0]);
}

#[test]
fn calls_that_double_at_every_level_stop_at_the_size_limit() {
    // f39 inlines f38 twice, ... : 2^40 bodies. Lowering stops inlining once the IR is full.
    let mut src = String::from("fn f0(x) = x * 1.5\n");
    for k in 1..40 {
        src.push_str(&format!("fn f{k}(x) = f{}(x) + f{}(x)\n", k - 1, k - 1));
    }
    src.push_str("circuit Chain { input u = 0.5  output o = f39(u) }\n");
    let codes = within(300, "a doubling call chain", move || must_fail(&src));
    assert!(codes.contains(&"E0313".to_string()), "{codes:?}");
}

#[test]
fn a_parameter_default_of_nested_calls_is_evaluated_in_linear_time() {
    // The same DAG in a static expression: the static evaluator's order, the specialiser's
    // "reads a free parameter" walk and the C generator each visited the tree.
    use spinal_compiler::codegen::JitOptions;
    use spinal_compiler::instance::{Backend, instantiate};
    let depth = spinal_grammar::MAX_BRACKET_DEPTH - 3;
    let src = format!(
        "fn sq(x) = x * x\ncircuit PDeep {{ param q = 1.0  param p = {}q{}
           state s = 0  s(t+1) = s + p  output o = s }}",
        "sq(".repeat(depth),
        ")".repeat(depth)
    );
    let outs = within(60, "a parameter default of 45 nested calls", move || {
        let c = compile_str("pdeep.circuit", &src, &Options::default()).expect("compiles");
        let specialised = JitOptions {
            specialize: true,
            ..JitOptions::default()
        };
        let c_text = spinal_compiler::export::portable_c(&c.checked, "pdeep", "pdeep.circuit")
            .expect("portable C");
        assert!(c_text.c.len() < 1_000_000, "the C source stays linear");
        [
            Backend::Interp,
            Backend::Jit(JitOptions::default()),
            Backend::Jit(specialised),
        ]
        .map(|b| {
            let mut k = instantiate(&c.sources, &c.checked, &[], b).expect("instantiates");
            let mut o = [0.0];
            for _ in 0..2 {
                k.step(&[], &mut o);
            }
            o[0]
        })
    });
    assert_eq!(outs, [2.0, 2.0, 2.0]);
}

#[test]
fn sums_and_output_arrays_stay_linear_in_what_they_build() {
    // Nested sums of a million terms each: 10^12 iterations, unless lowering stops at the size
    // limit. An array of 200,000 outputs: each declaration scanned every output (4·10^10), and
    // the output-event planner walked the shared value once per output.
    let nested =
        "circuit N { input u = 1  output o = sum(i in 0..1000000: sum(j in 0..1000000: u)) }";
    let codes = within(120, "nested sums", move || must_fail(nested));
    assert!(codes.contains(&"E0313".to_string()), "{codes:?}");
    let wide = "circuit W { input u = 1  let big = sum(j in 0..20000: u * j)
                 output o[i in 0..200000] = big + i { unit \"m\" } }";
    let n = within(120, "200,000 outputs of one shared value", move || {
        let c = compile_str("w.circuit", wide, &Options::default()).expect("compiles");
        let ir = c.checked.ir();
        assert!(
            ir.outputs
                .values()
                .all(|o| o.meta.unit.as_deref() == Some("m"))
        );
        ir.outputs.len()
    });
    assert_eq!(n, 200_000);
}
