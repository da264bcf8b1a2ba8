//! Per-node rates and integrators (docs/language.md, "Per-node rates and integrators"): a
//! sub-stepped node is the node run standalone at its own step, an imported RK4 circuit runs
//! with RK4, and both backends agree bit for bit.

use spinal_compiler::codegen::{JitOptions, OptLevel};
use spinal_compiler::differential::{self, Agreed};
use spinal_compiler::pipeline::{Compiled, Options, compile_str};

use crate::support::{compile, compile_src, interp, run_rows};

/// A node with everything that counts steps: an RK4 pair, a delay line, an edge, a pulse, a
/// `deriv`, the time, and a second phase.
const NODE: &str = "circuit Node {
    dt = 0.00025
    integrator = rk4
    param w = 3
    input u = 0
    input v = 0
    state x = 0.4
    state y = 0
    state n = 0
    state t_last = 0
    state late = 0
    d(x)/dt = -w * y + u
    d(y)/dt = w * x - 0.3 * y + v * sin(7 * t)
    n(t+1) = if rising(x > 0) or pulse(y > 0.1, 0.002) then n + 1 else n
    t_last(t+1) = t + deriv(x)
    delay h[7] = x init -1
    then {
        late(t+1) = h[6] + n
    }
    output ox = x
    output oy = y
    output on = n
    output ot = t_last
    output ol = late
}
";

fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| r.iter().map(|v| v.to_bits()).collect())
        .collect()
}

fn agree(c: &Compiled, steps: u64, inputs: &[f64]) {
    for opt in [OptLevel::None, OptLevel::Speed] {
        let opts = JitOptions {
            opt_level: opt,
            ..JitOptions::default()
        };
        assert_eq!(
            differential::compare(&c.checked, steps, &opts, inputs),
            Ok(Agreed::Finite),
            "{opt:?}"
        );
    }
}

/// k = 0.001 / 0.00025 = 4 inner steps per outer step, inputs held: outer step m shows exactly
/// what the node alone shows after 4m of its own steps.
#[test]
fn a_substepped_node_equals_the_node_run_standalone() {
    let (u, v) = (0.3, -0.2);
    let mut alone = interp(compile_src(NODE).unwrap(), &[]);
    let inputs = [u, v];
    let mut out = vec![0.0; 5];
    let mut standalone = Vec::new();
    for _ in 0..4 * 600 {
        spinal_runtime::Circuit::step(&mut alone, &inputs, &mut out);
        standalone.push(out.clone());
    }
    let root = format!(
        "{NODE}
        circuit Root {{
            dt = 0.001
            node k = Node()
            k.u = {u}
            k.v = {v}
            output ox = k.ox  output oy = k.oy  output on = k.on  output ot = k.ot  output ol = k.ol
        }}"
    );
    let c = compile_src(&root).unwrap();
    let dump = spinal_compiler::ir::display::dump(&c.checked);
    assert!(dump.contains("rate k: $k.dt x4 rk4, phases 2"), "{dump}");
    agree(&c, 600, &[]);
    let mut sub = interp(c, &[]);
    let outer = run_rows(&mut sub, 600);
    let matching: Vec<Vec<f64>> = standalone.iter().skip(3).step_by(4).cloned().collect();
    assert_eq!(bits(&outer), bits(&matching));
    // Events and delay lines count inner steps: the edge counter moved and the 6-step memory
    // is 1.5 outer steps deep, not 6.
    assert!(outer.last().unwrap()[2] > 0.0);
}

/// The same node with `{ dt = dt }` runs at the root's step: one inner step, its own RK4.
#[test]
fn a_declaration_can_give_the_node_the_parents_step_or_another() {
    let run = |settings: &str| {
        let src = format!(
            "{NODE}
            circuit Root {{ dt = 0.001  node k = Node() {settings}  k.u = 0.3  output ox = k.ox }}"
        );
        let c = compile_src(&src).unwrap();
        let dump = spinal_compiler::ir::display::dump(&c.checked);
        let mut i = interp(c, &[]);
        (dump, run_rows(&mut i, 200))
    };
    let (dump, same) = run("{ dt = dt }");
    assert!(dump.contains("rate k: $dt x1 rk4"), "{dump}");
    let (dump, euler) = run("{ dt = dt, integrator = euler }");
    assert!(
        !dump.contains("rate "),
        "same step and integrator: no block\n{dump}"
    );
    let (dump, fine) = run("{ dt = 0.0001 }");
    assert!(dump.contains("rate k: $k.dt x10 rk4"), "{dump}");
    assert_ne!(bits(&same), bits(&euler));
    assert_ne!(bits(&same), bits(&fine));
    // 0.003 / 0.001 is 2.9999999999999996 in f64, exactly 3 in decimal.
    let c = compile_src(&format!(
        "{NODE} circuit Root {{ dt = 0.003  node k = Node() {{ dt = 0.001 }}  output ox = k.ox }}"
    ))
    .unwrap();
    let dump = spinal_compiler::ir::display::dump(&c.checked);
    assert!(dump.contains("rate k: $k.dt x3 rk4"), "{dump}");
}

/// The library Hopf oscillator declares `integrator = rk4`; imported into an Euler root it runs
/// with RK4 (bit-identical to Hopf run alone), where it used to be refused or run with Euler.
#[test]
fn an_imported_rk4_oscillator_runs_with_rk4() {
    let hopf = |name: &str| {
        let c = crate::support::compile_with("circuits/neurons/hopf.circuit", name);
        let mut i = interp(c, &[]);
        run_rows(&mut i, 3000)
    };
    let alone = hopf("Hopf");
    let src = std::fs::read_to_string(crate::support::root().join("circuits/neurons/hopf.circuit"))
        .unwrap();
    let a = src.find("circuit Hopf").unwrap();
    let b = src[a..].find("\n}\n").unwrap() + a + 3;
    let hopf_src = &src[a..b];
    let inside = |integrator: &str| {
        let c = compile_src(&format!(
            "{hopf_src}
            circuit Root {{ dt = 0.001  integrator = euler  node h = Hopf() {integrator}
                            output x = h.x  output y = h.y }}"
        ))
        .unwrap();
        let mut i = interp(c, &[]);
        run_rows(&mut i, 3000)
    };
    assert_eq!(bits(&inside("")), bits(&alone));
    assert_ne!(bits(&inside("{ integrator = euler }")), bits(&alone));
}

/// The fixture mixes a same-step RK4 node, a sub-stepped Matsuoka and an array of eight
/// sub-stepped nodes with delays, events and phases (long enough for the JIT's array loops,
/// which must not take these).
#[test]
fn the_jit_agrees_with_the_interpreter_on_sub_stepped_nodes() {
    let c = compile("tests/fixtures/ok/rates.circuit");
    assert_eq!(c.checked.ir().rates.len(), 10);
    agree(&c, 3000, &[0.7]);
    // An RK4 root with a sub-stepped Euler node and a sub-stepped RK4 one.
    let c = compile_str(
        "r.circuit",
        "circuit Leak { dt = 0.0005  integrator = euler  input u = 0  state v = 0  d(v)/dt = -v + u  output o = v }
         circuit Osc { dt = 0.0002  integrator = rk4  input f = 0  state x = 1  state y = 0
                       d(x)/dt = -y  d(y)/dt = x + f  output o = x }
         circuit Root { dt = 0.001  integrator = rk4  input drive = 1  state z = 0
                        d(z)/dt = -z + l.o * o.o
                        node l = Leak()  l.u = drive + z
                        node o = Osc()   o.f = 0.1 * l.o
                        output oz = z  output ol = l.o  output oo = o.o }",
        &Options::default(),
    )
    .unwrap();
    let dump = spinal_compiler::ir::display::dump(&c.checked);
    assert!(dump.contains("rate l: $l.dt x2 euler") && dump.contains("rate o: $o.dt x5 rk4"));
    agree(&c, 3000, &[0.9]);
}

/// The example of "Per-node rates and integrators" in docs/language.md checks, and opens the
/// blocks its comments say.
#[test]
fn the_language_reference_example_works() {
    let doc = std::fs::read_to_string(crate::support::root().join("docs/language.md")).unwrap();
    let at = doc
        .find("## Per-node rates and integrators")
        .expect("the section");
    let block = doc[at..].split("```").nth(1).unwrap();
    let dir = crate::support::scratch_dir("doc-rates");
    let f = dir.join("walker.circuit");
    std::fs::write(&f, block).unwrap();
    let c = compile(f.to_str().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
    let rates: Vec<(String, u32, &str)> = c
        .checked
        .ir()
        .rates
        .iter()
        .map(|r| (r.path.clone(), r.substeps, r.integrator.name()))
        .collect();
    let want = [
        ("cpg", 1, "rk4"),
        ("fast", 2, "euler"),
        ("fine", 4, "euler"),
    ];
    let want: Vec<(String, u32, &str)> = want
        .iter()
        .map(|(p, k, m)| (p.to_string(), *k, *m))
        .collect();
    assert_eq!(rates, want);
}

/// Code review 2, R7: `k` is fixed at compile time, so a run-time `dt` or `node.dt` that would
/// change it is refused (it used to run the node at half or double speed, silently); a change
/// that keeps the ratio runs.
#[test]
fn dt_changes_that_change_a_nodes_step_count_are_refused() {
    let dir = crate::support::scratch_dir("rates-refused");
    let file = dir.join("rate.circuit");
    std::fs::write(
        &file,
        "circuit Clock { dt = 0.0005  state x = 0  d(x)/dt = 1  output o = x }\n\
         circuit R { dt = 0.001  node c = Clock() { dt = 0.0005 }  output tt = c.o  output now = t }\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut a = vec!["run", f, "--steps", "1000"];
        a.extend_from_slice(extra);
        crate::support::cli(&a)
    };
    let (code, out, err) = run(&["--dt", "0.002"]);
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains("would give node `c` 4 inner steps per step, but it was compiled for 2")
            && err.contains("keep dt / c.dt = 2 (e.g. `c.dt` = 0.001)"),
        "{err}"
    );
    let (code, _, err) = run(&["--set", "c.dt=0.001"]);
    assert_eq!(code, 2);
    assert!(err.contains("1 inner step per step"), "{err}");
    let (code, _, err) = run(&["--set", "c.dt=0.0003"]);
    assert_eq!(code, 2);
    assert!(err.contains("not a whole number"), "{err}");
    // Both steps scaled together keep k = 2: the node's clock follows the root's.
    let (code, out, err) = run(&["--dt", "0.002", "--set", "c.dt=0.001"]);
    assert_eq!(code, 0, "{err}");
    let last: Vec<f64> = out
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(
        (last[2] - last[3]).abs() < 1e-9 && (last[3] - 2.0).abs() < 1e-9,
        "{last:?}"
    );
    // A swept step is refused before anything runs.
    let (code, _, err) = crate::support::cli(&[
        "sweep",
        f,
        "--set",
        "dt=0.001,0.002",
        "--steps",
        "10",
        "--metric",
        "final(tt)",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("parameter set 1:") && err.contains("4 inner steps"),
        "{err}"
    );
}

/// A delay line declared as a duration is sized in steps when the circuit compiles: a run-time
/// `dt` that would change its length is refused wherever it is set (the CLI here, the FMU in
/// `export::fmu`), naming the line, both lengths and the step that keeps it; a length in steps
/// keeps its steps at any `dt`. Inside a sub-stepped node the node's `dt` counts.
#[test]
fn dt_changes_that_change_a_timed_delay_are_refused() {
    let dir = crate::support::scratch_dir("rates-timed-delay");
    let file = dir.join("timed.circuit");
    std::fs::write(
        &file,
        "circuit Inner { dt = 0.0005  state x = 0  x(t+1) = x + 1  delay h[2 ms] = x  output o = h[4] }\n\
         circuit Timed {\n    dt = 0.001\n    state x = 0\n    x(t+1) = x + 1\n    delay h[20 ms] = x\n    delay k[20] = x\n    \
         node n = Inner() { dt = 0.0005 }\n    output y = h[20] + k[20] + n.o\n}\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut a = vec!["run", f, "--steps", "30"];
        a.extend_from_slice(extra);
        crate::support::cli(&a)
    };
    let (code, out, err) = run(&[]);
    assert_eq!(code, 0, "{out}{err}");
    let (code, out, err) = run(&["--dt", "0.002", "--set", "n.dt=0.001"]);
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains(
            "`dt` = 0.002 s would make delay line `h` (0.02 s) 10 steps long, but it holds 20"
        ) && err.contains("keep `dt` = 0.001 s, or write the length in steps"),
        "{err}"
    );
    // A node's line counts the node's own step: k = 2 kept, but `n.h` would be 2 steps.
    let nested = dir.join("nested.circuit");
    std::fs::write(
        &nested,
        "circuit Inner { dt = 0.0005  state x = 0  x(t+1) = x + 1  delay h[2 ms] = x  output o = h[4] }\n\
         circuit Nested { dt = 0.001  node n = Inner() { dt = 0.0005 }  output y = n.o }\n",
    )
    .unwrap();
    let (code, out, err) = crate::support::cli(&[
        "run",
        nested.to_str().unwrap(),
        "--steps",
        "5",
        "--dt",
        "0.002",
        "--set",
        "n.dt=0.001",
    ]);
    assert_eq!(code, 2, "{out}");
    assert!(
        err.contains(
            "`n.dt` = 0.001 s would make delay line `n.h` (0.002 s) 2 steps long, but it holds 4"
        ),
        "{err}"
    );
}
