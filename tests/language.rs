//! The language a controller author expects (issue 33): file-level constants, user functions,
//! two-dimensional `let` arrays. Each feature on both backends, bit for bit.

use crate::events::driven;
use crate::support::{cli, compile_src, scratch_dir};

#[test]
fn file_level_constants_are_seen_by_every_circuit_and_test_of_the_file() {
    let src = "/// the chain's length, shared by the circuit and its test
const NB = 4
const W = 2 * NB

circuit Chain {
    state x[i in 0..NB] = i
    output y = W * sum(i in 0..NB: x[i])
}

test the_test_sees_nb {
    node c = Chain()
    output y = c.y
    steps = 3
    expect final(y) in 48..48
    expect value(y) at 1 in 48..48
    snapshot none
}
";
    let r = driven(src, 2, |_| vec![]);
    assert_eq!(r[1][0], 48.0, "W * (0 + 1 + 2 + 3)");
    let dir = scratch_dir("file-consts");
    let f = dir.join("chain.circuit");
    std::fs::write(&f, src).unwrap();
    let (code, out, err) = cli(&["test", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("1 passed"), "{out}");
    // `spinal fmt` keeps them, and its output parses to the same file.
    let (code, out, err) = cli(&["fmt", "--check", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
}

#[test]
fn functions_are_inlined_with_their_arguments() {
    let src = "fn sq(x) = x * x
/// the x component of (x, y) turned by dphi
fn rot_x(dphi, x, y) = cos(dphi) * x - sin(dphi) * y
fn is_stance(phase) = sin(phase) < 0
const PHI = pi / 2
fn quarter(x, y) = rot_x(PHI, x, y)

circuit C {
    input a = 0
    output y = sq(a) + rot_x(0, 1, 2)
    output r = quarter(1, 2)
    output st = if is_stance(a) then 1 else 0
}";
    let a = [0.0, 1.5, -2.0, 4.0];
    let r = driven(src, a.len(), |s| vec![a[s]]);
    for (row, &x) in r.iter().zip(&a) {
        assert_eq!(row[0], x * x + 1.0);
        let turned = (std::f64::consts::PI / 2.0).cos() - 2.0 * (std::f64::consts::PI / 2.0).sin();
        assert_eq!(row[1].to_bits(), turned.to_bits());
        assert_eq!(row[2], if x.sin() < 0.0 { 1.0 } else { 0.0 });
    }
    // The IR has no trace of the function: the same as writing it out.
    let inlined =
        compile_src("circuit C { input a = 0  output y = a * a + (cos(0) * 1 - sin(0) * 2) }")
            .unwrap();
    let called = compile_src("fn sq(x) = x * x\nfn rot_x(dphi, x, y) = cos(dphi) * x - sin(dphi) * y\ncircuit C { input a = 0  output y = sq(a) + rot_x(0, 1, 2) }").unwrap();
    let dump =
        |c: &spinal_compiler::pipeline::Compiled| spinal_compiler::ir::display::dump(&c.checked);
    assert_eq!(dump(&called), dump(&inlined));
}

#[test]
fn functions_check_units_at_each_call() {
    let err = compile_src(
        "fn add(a, b) = a + b
circuit U {
    input f = 0 { unit \"N\" }
    input q = 0 { unit \"rad\" }
    output ok = add(q, q) { unit \"rad\" }
    output bad = add(f, q)
}",
    )
    .unwrap_err();
    assert!(err.contains("E0330"), "{err}");
    assert_eq!(err.matches("error[").count(), 1, "only the bad call: {err}");
}

/// Integrate-and-fire (language-trial-2 F5): the reset keeps the node's integrator. The
/// condition is read at the start of a step, as every right-hand side, so the crossing shows
/// in one tick of the outputs and the next step sets the state.
#[test]
fn a_reset_keeps_the_integrator_and_answers_the_next_step() {
    let src = "circuit Lif {
        dt = 0.001
        integrator = rk4
        param tau = 0.01 { unit \"s\" }
        input drive = 1.5
        state v = 0
        tau * d(v)/dt = -v + drive
        on v > 1 { v = 0 }
        // A state with no equation holds its value; this one counts the resets.
        state spikes = 0
        on v > 1 { spikes = spikes + 1 }
        // Two blocks on one state: the first that holds wins.
        state mode = 0
        mode(t+1) = mode
        on spikes >= 2 { mode = 2 }
        on spikes >= 1 { mode = 1 }
        output vo = v
        output n = spikes
        output m = mode
    }";
    let r = driven(src, 40, |_| vec![1.5]);
    // v = 1.5 (1 - exp(-t / tau)) crosses 1 at t = tau ln 3 = 10.99 ms: above after 11 steps,
    // set to 0 by the 12th. RK4's global error after 11 steps at h / tau = 0.1 is about
    // 11 * (h / tau)^5 / 120 * 0.5 = 4.6e-7 (Euler would be 2.9e-2 off: 1.5 (1 - 0.9^11)).
    let exact = 1.5 * (1.0 - (-1.1f64).exp());
    assert!((r[10][0] - exact).abs() < 1e-6, "{} vs {exact}", r[10][0]);
    assert!(r[10][0] > 1.0 && r[9][0] < 1.0);
    assert_eq!(r[11][0], 0.0);
    assert_eq!(r[23][0], 0.0, "the same period again");
    let n: Vec<f64> = r.iter().map(|x| x[1]).collect();
    assert_eq!(n[10], 0.0);
    assert_eq!(n[11], 1.0);
    assert_eq!(n[23], 2.0);
    // mode follows spikes one step later; `spikes >= 2` is written first, so it wins.
    assert_eq!(r[12][2], 1.0);
    assert_eq!(r[24][2], 2.0);
}

/// Resets inside a node array (compiled unrolled, not as a loop) and in a sub-stepped node.
#[test]
fn resets_work_in_node_arrays_and_sub_stepped_nodes() {
    let src = "circuit If {
        param tau = 0.01 { unit \"s\" }
        input drive = 1.5
        state v = 0
        tau * d(v)/dt = -v + drive
        on v > 1 { v = 0 }
        output y = v
    }
    circuit Pool {
        dt = 0.001
        node n[i in 0..12] = If(tau = 0.01 + 0.001 * i)
        for i in 0..12 { n[i].drive = 1.5 }
        node fine = If() { dt = 0.00025 }
        fine.drive = 1.5
        output y[i in 0..12] = n[i].y
        output f = fine.y
    }";
    let r = driven(src, 200, |_| vec![]);
    // Instance i (Euler, the root's integrator) is above 1 after the first k steps with
    // 1.5 (1 - (1 - dt / tau)^k) > 1; the next step sets it to 0.
    for i in 0..12 {
        let tau = 0.01 + 0.001 * i as f64;
        let cross = (1..)
            .find(|&k| 1.5 * (1.0 - (1.0 - 0.001 / tau).powi(k)) > 1.0)
            .unwrap() as usize;
        let first_zero = r.iter().position(|row| row[i] == 0.0).unwrap();
        assert_eq!(first_zero, cross, "instance {i}");
    }
    assert!(
        r.iter().any(|row| row[12] == 0.0),
        "the sub-stepped node resets too"
    );
}

#[test]
fn reset_mistakes_are_diagnostics() {
    for (src, code, words) in [
        (
            "circuit A { state v = 0  d(v)/dt = 1  on v { v = 0 } }",
            "E0301",
            "condition of `on`",
        ),
        (
            "circuit A { state v = 0  d(v)/dt = 1  on v > 1 { v = 0  v = 1 } }",
            "E0307",
            "set twice",
        ),
        (
            "circuit A { param k = 1  state v = 0  d(v)/dt = 1  on v > 1 { k = 0 } }",
            "E0308",
            "only states",
        ),
        (
            "circuit A { state v = 0  d(v)/dt = 1  on v > 1 { let z = 0 } }",
            "E0308",
            "only assignments",
        ),
        (
            "circuit A { state v = 0 { unit \"V\" }  param r = 0 { unit \"A\" }  param k = 1 { unit \"V/s\" }  d(v)/dt = k  on v > 1 { v = r }  output o = v }",
            "E0330",
            "its reset sets",
        ),
    ] {
        let err = compile_src(src).unwrap_err();
        assert!(err.contains(code) && err.contains(words), "{src}\n{err}");
    }
    // `on` is a keyword only where a reset can start: it is still a name.
    let ok = compile_src("circuit A { state on = 0  on(t+1) = on + 1  output o = on }");
    assert!(ok.is_ok(), "{:?}", ok.err());
}

/// Test measures in the units people use (language-trial-2 F8): periods in s and ms,
/// frequencies in Hz, a lag on the circle in (−0.5, 0.5], comparisons between measures.
#[test]
fn measures_take_seconds_hertz_circular_lags_and_comparisons() {
    let dir = scratch_dir("measures");
    let f = dir.join("pair.circuit");
    std::fs::write(
        &f,
        "circuit Pair {
    dt = 0.001
    output a = sin(2 * pi * t)
    output b = sin(2 * pi * (t + 0.01))
    output c = sin(2 * pi * 2 * t)
}

test units_and_comparisons {
    node p = Pair()
    output a = p.a
    output b = p.b
    output c = p.c
    steps = 5000
    expect period(a) in 0.99s..1.01s
    expect period(a) in 990ms..1010ms
    expect frequency(a) in 0.99Hz..1.01Hz
    expect period(a) in 999..1001
    expect period(a) == period(b) within 1%
    expect frequency(c) == 2Hz within 0.5%
    expect lag(a, b) in -0.05..0.05
    expect lag(a, b) == 0 within 0.02
    expect lag(a, b) ≈ -0.01 within 0.002
    snapshot none
}

test a_comparison_that_fails {
    node p = Pair()
    output a = p.a
    output c = p.c
    steps = 5000
    expect period(c) == period(a) within 1%
    snapshot none
}
",
    )
    .unwrap();
    let (code, out, err) = cli(&["test", f.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(out.contains("1 passed, 1 failed"), "{out}");
    // b is 0.01 cycle ahead of a: its lag reads -0.00996, not 0.99.
    assert!(out.contains("lag(a, b) in -0.05..0.05 = -0.0099"), "{out}");
    assert!(
        out.contains("expect period(c) == period(a) within 1.0%: measured 500 against 999.99"),
        "{out}"
    );
    // A unit a measure cannot take is a diagnostic.
    let g = dir.join("bad.circuit");
    std::fs::write(
        &g,
        "circuit P { output a = sin(t) }\ntest t1 {\n    node p = P()\n    output a = p.a\n    expect mean(a) in 1s..2s\n}\n",
    )
    .unwrap();
    let (code, out, err) = cli(&["test", g.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        err.contains("E0330") && err.contains("`mean` cannot be measured in `s`"),
        "{out}{err}"
    );
    // Tiny numbers read with an exponent.
    assert_eq!(spinal_compiler::expectation::show(3.757e-43), "3.757e-43");
    assert_eq!(spinal_compiler::expectation::show(0.25), "0.25");
}

/// Units that catch mistakes (language-trial-2 F6): a unitless term no longer hides the
/// others, `since` is in seconds, `deriv(x)` in x's unit per second, a pulse length in seconds.
#[test]
fn units_catch_what_a_unitless_term_used_to_hide() {
    let head = "circuit U {
    input a = 0 { unit \"N\" }
    input b = 0 { unit \"rad\" }
    input u = 0
    input th = 0 { unit \"rad\" }
    input c: bool = false
    param t_n = 0.1 { unit \"N\" }
";
    for (body, words) in [
        ("output o = a + u - b { unit \"rad\" }", ["`N`", "`rad`"]),
        (
            "let s = since(c) { unit \"N\" }\n    output o = s",
            ["`N`", "`s`"],
        ),
        (
            "let w = deriv(th) { unit \"rad\" }\n    output o = w",
            ["`rad`", "`rad/s`"],
        ),
        ("output o = pulse(c, t_n)", ["`s`", "`N`"]),
    ] {
        let src = format!("{head}    {body}\n}}\n");
        let err = compile_src(&src).expect_err(&src);
        assert!(err.contains("E0330"), "{src}\n{err}");
        for w in words {
            assert!(err.contains(w), "{src}\n{err}");
        }
    }
    for body in [
        "output o = a + u { unit \"N\" }",
        "let s = since(c) { unit \"s\" }\n    output o = s",
        "let w = deriv(th) { unit \"rad/s\" }\n    output o = w",
        "output o = pulse(c, 0.2)",
        "output o = u + 2",
    ] {
        let src = format!("{head}    {body}\n}}\n");
        assert!(
            compile_src(&src).is_ok(),
            "{src}\n{:?}",
            compile_src(&src).err()
        );
    }
}

/// Two-dimensional `let` tables (language-trial-2 F3): a coupling matrix computed once.
#[test]
fn a_two_dimensional_let_is_a_table_read_by_two_indices() {
    let r = driven(
        "circuit H {
    param ph[3] = [0, 0.25, 0.5]
    let dphi[i in 0..3][j in 0..3] = 2 * pi * (ph[j] - ph[i])
    let ones[2][3] = 1
    output a = dphi[0][2]
    output b = dphi[2][1]
    output c = sum(i in 0..2: sum(j in 0..3: ones[i][j]))
}",
        1,
        |_| vec![],
    );
    assert_eq!(r[0][0], 2.0 * std::f64::consts::PI * 0.5);
    assert_eq!(r[0][1], 2.0 * std::f64::consts::PI * (0.25 - 0.5));
    assert_eq!(r[0][2], 6.0);
    let err = compile_src("circuit H { let c[i in 0..3][j in 0..3] = i * j  output a = c[1] }")
        .unwrap_err();
    assert!(
        err.contains("E0306") && err.contains("table of 3 x 3"),
        "{err}"
    );
    let err = compile_src("circuit H { let c[i in 0..3][j in 0..3] = i * j  output a = c[0][3] }")
        .unwrap_err();
    assert!(err.contains("E0305"), "{err}");
}

/// `if` blocks over compile-time conditions (language-trial-2 F1): an open chain's ends
/// written as what they are.
#[test]
fn an_if_block_chooses_equations_at_compile_time() {
    let r = driven(
        "circuit Chain {
    state x[i in 0..4] = i
    for i in 0..4 {
        if i > 0 {
            x[i](t+1) = x[i - 1]
        } else {
            x[i](t+1) = 10
        }
    }
    output o[i in 0..4] = x[i]
}",
        2,
        |_| vec![],
    );
    assert_eq!(r[0], [10.0, 0.0, 1.0, 2.0]);
    assert_eq!(r[1], [10.0, 10.0, 0.0, 1.0]);
    // A neighbour set: a sum whose compile-time condition keeps the two neighbours.
    let r = driven(
        "circuit Ring {
    state x[i in 0..5] = i
    let near[i in 0..5] = sum(j in 0..5: if abs(i - j) == 1 then x[j] else 0)
    output o[i in 0..5] = near[i]
}",
        1,
        |_| vec![],
    );
    assert_eq!(r[0], [1.0, 2.0, 4.0, 6.0, 3.0]);
    for (src, code) in [
        (
            "circuit A { input u = 0  state x = 0  if u > 0 { x(t+1) = 1 } }",
            "E0303",
        ),
        (
            "circuit A { state x[i in 0..2] = 0  for i in 0..2 { if i > 0 { let y = 1 } } }",
            "E0214",
        ),
    ] {
        let err = compile_src(src).unwrap_err();
        assert!(err.contains(code), "{src}\n{err}");
    }
}

/// Review findings, each pinned: a reset that reads a rerolled node array's state sees the
/// step's start on both backends; a huge table is a diagnostic; a reset in another phase than
/// its equation is refused; a unit is only ever glued to a number.
#[test]
fn resets_tables_and_units_at_their_edges() {
    let r = driven(
        "circuit Cell { param g = 0.9  input u = 0  state v = 0.5  v(t+1) = tanh(g * v + u)  output y = v }
         circuit Ring {
             node c[i in 0..10] = Cell()
             for i in 0..10 { c[i].u = 0.3 * c[(i + 1) % 10].y }
             state y = 0
             d(y)/dt = 1
             on c[0].y > 0.6 { y = c[3].y }
             output o = y
         }",
        50,
        |_| vec![],
    );
    assert!(r.iter().any(|row| row[0] != 0.0));
    let err =
        compile_src("circuit T { let c[i in 0..100000][j in 0..100000] = i  output o = c[0][0] }")
            .unwrap_err();
    assert!(err.contains("limit is 1000000"), "{err}");
    let err = compile_src(
        "circuit P { state x = 0  then { d(x)/dt = 1 }  on x > 1 { x = 0 }  output o = x }",
    )
    .unwrap_err();
    assert!(err.contains("another phase"), "{err}");
    // `in 999..1001` followed by a statement that starts with `s`: no unit there.
    let dir = scratch_dir("unit-glue");
    let f = dir.join("s.circuit");
    std::fs::write(
        &f,
        "circuit P { dt = 0.001  output a = sin(2 * pi * t) }
test t1 {
    node p = P()
    node s = S()
    output a = p.a
    steps = 5000
    expect period(a) in 999..1001
    s.x = 1
    snapshot none
}
circuit S { input x = 0  output y = x }
",
    )
    .unwrap();
    let (code, out, err) = cli(&["test", f.to_str().unwrap()]);
    assert!(!err.contains("E0101"), "{out}{err}");
    assert!(out.contains("1 passed"), "{code} {out}{err}");
}

/// Run-time node parameters (E0304 since the first trial): a parameter set from an input or a
/// parent's state at the node's declaration becomes a value of the instance, where its math
/// allows it.
#[test]
fn a_node_parameter_may_follow_a_run_time_value() {
    let osc = "circuit Osc {
    param omega = 6.28 { unit \"rad/s\" }
    state x = 1
    state y = 0
    d(x)/dt = -omega * y
    d(y)/dt = omega * x
    output o = x
}
";
    let src = format!(
        "{osc}circuit Top {{
    dt = 0.001
    integrator = rk4
    input f_in[2] = 1 {{ unit \"Hz\" }}
    state gain = 1
    gain(t+1) = gain
    node osc[i in 0..2] = Osc(omega = 2 * pi * f_in[i] * gain)
    output o[i in 0..2] = osc[i].o
}}"
    );
    let r = driven(&src, 4000, |_| vec![2.0, 0.5]);
    // Upward crossings of x every 1 / f seconds: 500 and 2000 steps.
    let ups = |k: usize| -> Vec<usize> {
        (1..r.len())
            .filter(|&s| r[s - 1][k] < 0.0 && r[s][k] >= 0.0)
            .collect()
    };
    let (a, b) = (ups(0), ups(1));
    assert!(a.windows(2).all(|w| w[1] - w[0] == 500), "{a:?}");
    assert!(b.windows(2).all(|w| w[1] - w[0] == 2000), "{b:?}");
    // Where the node's math needs a constant, the error says where the value came from.
    let err = compile_src(
        "circuit C { param omega = 1  state z = omega  d(z)/dt = -z  output o = z }\ncircuit T { input f = 1  node c = C(omega = f)  output o = c.o }",
    )
    .unwrap_err();
    assert!(
        err.contains("E0304") && err.contains("`omega` of `C` is set from a run-time value"),
        "{err}"
    );
    // A node with its own step reads its parent through inputs.
    let err = compile_src(&format!(
        "{osc}circuit T {{ dt = 0.001  input f = 1  node c = Osc(omega = f) {{ dt = 0.0005 }}  output o = c.o }}"
    ))
    .unwrap_err();
    assert!(err.contains("E0304") && err.contains("own `dt`"), "{err}");
}

/// Delay lengths in time (trial F7's `delay h[20 ms]`): whole steps of the instance's `dt`,
/// the same line as its length in steps; a duration that is not whole steps is an error with
/// the two nearest that are.
#[test]
fn delay_lengths_may_be_durations() {
    let src = "const T = 5\ncircuit Inner {\n    dt = 0.0005\n    input x = 0\n    delay h[1 ms] = x\n    output y = h[2]\n}\ncircuit D {\n    dt = 0.001\n    input x = 0\n    delay h[20 ms] = x\n    delay g[20] = x\n    delay k[T ms] = x\n    delay s[0.003 s] = x\n    delay g5[5] = x\n    delay g3[3] = x\n    node n = Inner()\n    n.x = x\n    output a = h[20]\n    output b = g[20]\n    output c = k[5]\n    output d = s[3]\n    output e = n.y\n    output c_steps = g5[5]\n    output d_steps = g3[3]\n}\n";
    let rows = driven(src, 60, |step| vec![((step * 7919) % 13) as f64]);
    for (step, r) in rows.iter().enumerate() {
        assert_eq!(r[0], r[1], "step {step}: 20 ms and 20 steps differ");
        assert_eq!(r[2], r[5], "step {step}: `T ms` and 5 steps differ");
        assert_eq!(r[3], r[6], "step {step}: 0.003 s and 3 steps differ");
    }
    assert!(rows.iter().any(|r| r[0] != 0.0));
    // Inside the sub-stepped node, 1 ms is two of its 0.5 ms steps: `h[2]` is in range.
    for (src, code, words) in [
        (
            "circuit A { dt = 0.001  input x = 0  delay h[20.5 ms] = x  output o = h[20] }",
            "E0309",
            "write `20 ms` (20 steps) or `21 ms` (21 steps), or the steps themselves: `[20]`, `[21]`",
        ),
        (
            "circuit A { dt = 0.001  input x = 0  delay h[0 ms] = x  output o = h[1] }",
            "E0309",
            "duration above zero",
        ),
        (
            "circuit A { dt = 0.001  param p = 3  input x = 0  delay h[p ms] = x  output o = h[1] }",
            "E0303",
            "compile time",
        ),
        (
            "circuit A { dt = 0.001  input x = 0  delay h[2 ms] = x  output o = h[3] }",
            "E0309",
            "outside 0..=2",
        ),
    ] {
        let err = compile_src(src).unwrap_err();
        assert!(err.contains(code) && err.contains(words), "{src}\n{err}");
        assert_eq!(
            err.matches("error[").count(),
            1,
            "one error, not a cascade:\n{err}"
        );
    }
    // The formatter keeps the unit.
    let f = spinal_grammar::format::format(
        "circuit A {\n    input x = 0\n    delay h[20  ms] = x\n    output o = h[1]\n}\n",
    )
    .unwrap();
    assert!(f.contains("delay h[20 ms] = x"), "{f}");
}

/// A unit whose scale underflows to 0 (mm^128 is 1e-384 m^128) matches itself however it was
/// reached, with or without an angle (radians are a pure number): the unit table's shortcut
/// for one unit and the full comparison of two agree.
#[test]
fn a_unit_whose_scale_underflows_still_matches_itself() {
    let src = "circuit U {
    input x = 1 { unit \"mm\" }
    input b = 1 { unit \"rad\" }
    let y = (x ^ 64) ^ 2
    let z = (x ^ 2) ^ 64
    let w = y * b
    output o = y + z + y + w
}
";
    compile_src(src).expect(src);
}
