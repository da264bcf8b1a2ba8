//! Node arrays compiled as vector loops, and specialised code: both bit-identical to the
//! interpreter (the determinism contract of `tests/jit.rs`, for the loop and folding paths).

use proptest::prelude::*;
use spinal_compiler::codegen::{JitOptions, OptLevel};
use spinal_compiler::differential;
use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::{Options, compile_str};

use crate::jit::{Gen, diff_cases};
use crate::support::compile;

impl Gen {
    /// A node array the JIT compiles as a loop (two instances per `f64x2` iteration in the
    /// interior, the wrap-around instances one at a time): a random cell (random equations of
    /// every kind of operator, random update kinds) in a ring of random length, wired to
    /// random neighbours, with a parameter that is uniform or differs per instance.
    pub(crate) fn ring_circuit(&mut self) -> (String, u64) {
        let atoms: Vec<String> = ["a", "b", "g", "h", "u", "w", "t"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut src = String::from("circuit Cell {\n  param g = 0.9\n  param h = -0.4\n");
        src.push_str("  input u = 0\n  input w = 0\n  state a = 0.1\n  state b = -0.2\n");
        for s in ["a", "b"] {
            let e = self.expr(&atoms, 3);
            src.push_str(&match self.below(3) {
                0 => format!("  d({s})/dt = tanh({e}) - {s}\n"),
                1 => format!("  (0.5 + abs(g)) * d({s})/dt = tanh({e}) - {s}\n"),
                _ => format!("  {s}(t+1) = tanh({e})\n"),
            });
        }
        // Outputs read no input (an input wired from a neighbour's output would be a loop).
        let out_atoms: Vec<String> = atoms
            .iter()
            .filter(|a| *a != "u" && *a != "w")
            .cloned()
            .collect();
        for o in ["y", "z"] {
            let e = self.expr(&out_atoms, 2);
            src.push_str(&format!("  output {o} = tanh({e})\n"));
        }
        src.push_str("}\n");
        // Short even arrays (straight-line pairs) one time in four, else 8..=24 (8 is pairs too).
        let n = if self.below(4) == 0 {
            2 + 2 * self.below(3)
        } else {
            8 + self.below(17)
        };
        let (d1, d2) = (self.below(n), self.below(n));
        let g = self.pick(&["0.9", "0.5 + 0.01 * i", "p0"]);
        let c = self.num();
        src.push_str(&format!(
            "circuit L {{\n  dt = 0.01\n  param p0 = {}\n  input in0 = {}\n",
            self.num(),
            self.num()
        ));
        src.push_str(&format!("  node cell[i in 0..{n}] = Cell(g = {g})\n"));
        src.push_str(&format!(
            "  for i in 0..{n} {{\n    cell[i].u = {c} * cell[(i + {d1}) % {n}].y\n    cell[i].w = cell[(i + {d2}) % {n}].z + in0\n  }}\n"
        ));
        src.push_str(&format!(
            "  output o0 = cell[0].y\n  output o1 = cell[{}].z + cell[{}].y\n}}\n",
            n - 1,
            n / 2
        ));
        (src, n)
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: diff_cases() / 3, .. ProptestConfig::default() })]

    /// Random node arrays compiled as vector loops, plain and specialised, at both optimisation
    /// levels: bit-identical to the interpreter over 200 steps (outputs and every state slot).
    #[test]
    fn random_node_array_loops_are_bit_identical(seed in 1u64..u64::MAX) {
        let (src, n) = Gen { s: seed, events: false }.ring_circuit();
        let c = compile_str("ring.circuit", &src, &Options::default())
            .unwrap_or_else(|f| panic!("generator produced an invalid circuit:\n{src}\n{}", spinal_compiler::render::render_all(&f.diags, &f.sources)));
        let layout = spinal_compiler::layout::Layout::new(&c.checked, &[]);
        let code = spinal_compiler::codegen::compile(&c.checked, &layout, &JitOptions::default()).unwrap();
        prop_assert_eq!(code.loops.clone(), vec![("cell".to_string(), n as u32)], "not a loop:\n{}", src);
        for opt in [OptLevel::None, OptLevel::Speed] {
            for specialize in [false, true] {
                let opts = JitOptions { opt_level: opt, specialize, ..JitOptions::default() };
                if let Err(e) = differential::compare(&c.checked, 200, &opts, &[0.3]) {
                    panic!("{opt:?}, specialised {specialize}: {e}\n{src}");
                }
            }
        }
    }
}

/// The loads of a CLIF function whose address is computed from its fourth argument (the
/// step's parameter buffer): the argument itself, or an integer `iadd` of a value so computed.
fn loads_from_the_fourth_argument(clif: &str) -> Vec<String> {
    let mut lines = clif.lines().map(str::trim);
    let entry = lines
        .find(|l| l.starts_with("block0("))
        .expect("an entry block");
    let args: Vec<&str> = entry["block0(".len()..]
        .split(',')
        .map(|a| a.trim().split(':').next().unwrap_or(""))
        .collect();
    let mut derived = std::collections::HashSet::from([args[3].to_string()]);
    let mut loads = Vec::new();
    for l in clif.lines().map(str::trim) {
        let Some((lhs, rhs)) = l.split_once(" = ") else {
            continue;
        };
        let rhs = rhs.split(';').next().unwrap_or("");
        let mut words = rhs.split_whitespace();
        let op = words.next().unwrap_or("");
        let operands: Vec<&str> = rhs
            .split([' ', ',', '+', '-'])
            .filter(|w| {
                w.starts_with('v') && w[1..].chars().all(|c| c.is_ascii_digit()) && w.len() > 1
            })
            .collect();
        if op.starts_with("load") {
            if operands.iter().any(|v| derived.contains(*v)) {
                loads.push(l.to_string());
            }
        } else if op.starts_with("iadd") && operands.iter().any(|v| derived.contains(*v)) {
            derived.insert(lhs.trim().to_string());
        }
    }
    loads
}

/// Specialised code reads no parameter: every parameter and hoisted value is a constant, and
/// it steps exactly as the interpreter does — also after a parameter change, which compiles
/// the instance's code again for the new value.
#[test]
fn specialised_code_folds_parameters_in_and_recompiles_on_a_change() {
    use spinal_compiler::codegen::compilations_on_this_thread;
    let opts = JitOptions {
        specialize: true,
        ..JitOptions::default()
    };
    // Inside node-array loops values are folded only with Cranelift's mid-end on (it hoists
    // them out of the loop); quad4 has no loop.
    for (path, opt_level) in [
        ("circuits/bench/ring1000.circuit", OptLevel::Speed),
        ("circuits/bench/quad4.circuit", OptLevel::None),
    ] {
        let opts = JitOptions { opt_level, ..opts };
        let c = compile(path);
        let layout = spinal_compiler::layout::Layout::new(&c.checked, &[]);
        let code = spinal_compiler::codegen::compile(&c.checked, &layout, &opts).unwrap();
        let step = code.clif.split("; spinal_step").nth(1).unwrap();
        let step = step.split("; spinal_").next().unwrap();
        let param_loads = loads_from_the_fourth_argument(step);
        assert!(
            param_loads.is_empty(),
            "{path}: the specialised step still loads a parameter ({param_loads:?}):\n{step}"
        );
        differential::compare(&c.checked, 300, &opts, &[]).unwrap();
    }
    let c = compile("circuits/neurons/matsuoka.circuit");
    let mut j = instantiate(&c.sources, &c.checked, &[], Backend::Jit(opts)).unwrap();
    let mut i = instantiate(&c.sources, &c.checked, &[], Backend::Interp).unwrap();
    let tau = j.params().iter().position(|p| p.name == "tau").unwrap();
    for v in [0.02, 0.08] {
        let before = compilations_on_this_thread();
        j.set_param(tau, v);
        i.set_param(tau, v);
        assert_eq!(
            compilations_on_this_thread(),
            before + 1,
            "no recompilation"
        );
        j.reset();
        i.reset();
        assert_eq!(
            compilations_on_this_thread(),
            before + 1,
            "reset recompiled"
        );
        let (mut a, mut b) = (vec![0.0; 3], vec![0.0; 3]);
        for _ in 0..500 {
            j.step(&[0.0, 0.0], &mut a);
            i.step(&[0.0, 0.0], &mut b);
            assert_eq!(a, b);
        }
    }
}

fn compile_src(name: &str, src: &str) -> spinal_compiler::pipeline::Compiled {
    compile_str(name, src, &Options::default()).unwrap_or_else(|f| {
        panic!(
            "{name}:\n{}",
            spinal_compiler::render::render_all(&f.diags, &f.sources)
        )
    })
}

/// Short even arrays compiled as straight-line pairs, in the cases the random rings do not
/// reach: a state of the array read outside it in the same phase (by a root state and by a
/// delay line's source: those go through scratch and the commit), discrete updates under
/// Runge–Kutta, per-instance parameters (folded as vector constants when specialised), and a
/// short outer array around long inner rings (the inner rings keep their loops). Each is
/// bit-identical to the interpreter, plain and specialised, at both optimisation levels.
#[test]
fn short_even_arrays_as_pairs_agree_with_the_interpreter() {
    let cell = "circuit Cell { param g = 0.9  input u = 0  state s = 0.1  state c = 0.2
                  s(t+1) = tanh(g * s + u)  d(c)/dt = s - c  output y = s * g + c
                  output w = s }";
    let cases = [
        (
            "read_outside",
            format!(
                "{cell}
                 circuit R {{ node x[i in 0..4] = Cell(g = 0.5 + 0.1 * i)
                   for i in 0..4 {{ x[i].u = x[(i + 1) % 4].y - x[(i + 3) % 4].y }}
                   state m = 0
                   m(t+1) = m * 0.5 + x[1].w
                   delay h[3] = x[2].w
                   output o = x[0].y + m + h[2] }}"
            ),
            Some(("x", 4)),
        ),
        (
            "rk4_discrete",
            "circuit Cell { param g = 0.9  input u = 0  state s = 0.1
                   s(t+1) = tanh(g * s + u)  output y = s * g }
                 circuit R { integrator = rk4  state z = 1  d(z)/dt = -z
                   node x[i in 0..6] = Cell(g = 0.3 + 0.1 * i)
                   for i in 0..6 { x[i].u = x[(i + 5) % 6].y + 0.1 * z }
                   output o = x[0].y + x[5].y }"
                .to_string(),
            Some(("x", 6)),
        ),
        (
            "two_rings",
            format!(
                "{cell}
                 circuit Ring {{ node r[i in 0..10] = Cell(g = 0.7)
                   for i in 0..10 {{ r[i].u = r[(i + 1) % 10].y }}
                   output y = r[0].y }}
                 circuit R {{ node legs[i in 0..2] = Ring()
                   output o = legs[0].y - legs[1].y }}"
            ),
            None,
        ),
    ];
    for (name, src, group) in &cases {
        let c = compile_src(name, src);
        let layout = spinal_compiler::layout::Layout::new(&c.checked, &[]);
        let code =
            spinal_compiler::codegen::compile(&c.checked, &layout, &JitOptions::default()).unwrap();
        match group {
            Some((path, n)) => {
                assert_eq!(code.loops, vec![(path.to_string(), *n)], "{name}")
            }
            // The inner rings, not the outer pair of them.
            None => assert_eq!(
                code.loops,
                vec![("legs[0].r".to_string(), 10), ("legs[1].r".to_string(), 10)],
                "{name}"
            ),
        }
        for opt_level in [OptLevel::None, OptLevel::Speed] {
            for specialize in [false, true] {
                let opts = JitOptions {
                    opt_level,
                    specialize,
                    ..JitOptions::default()
                };
                if let Err(e) = differential::compare(&c.checked, 300, &opts, &[]) {
                    panic!("{name}, {opt_level:?}, specialised {specialize}: {e}");
                }
            }
        }
    }
    // Specialised, the per-instance `g` of `read_outside` is a vector constant, not a load.
    let c = compile_src("read_outside", &cases[0].1);
    let layout = spinal_compiler::layout::Layout::new(&c.checked, &[]);
    let opts = JitOptions {
        specialize: true,
        ..JitOptions::default()
    };
    let code = spinal_compiler::codegen::compile(&c.checked, &layout, &opts).unwrap();
    let step = code.clif.split("; spinal_step").nth(1).unwrap();
    let step = step.split("; spinal_").next().unwrap();
    let loads = loads_from_the_fourth_argument(step);
    assert!(loads.is_empty(), "{loads:?}\n{step}");
    assert!(step.contains("vconst.f64x2"), "{step}");
}
