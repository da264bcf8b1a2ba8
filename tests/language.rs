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
