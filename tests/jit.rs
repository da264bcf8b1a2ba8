//! The determinism contract: the JIT and the interpreter produce bit-identical traces (outputs
//! and every state slot) on every library circuit, every fixture, and on random circuits.

use proptest::prelude::*;
use spinal_compiler::codegen::{JitOptions, OptLevel};
use spinal_compiler::differential::{self, Agreed, same_value};
use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::{Compiled, Options, compile_str};
use spinal_runtime::Circuit;

use crate::support::compile;

/// A JIT instance with default options.
fn jit_instance(c: &Compiled) -> Box<dyn Circuit> {
    instantiate(
        &c.sources,
        &c.checked,
        &[],
        Backend::Jit(JitOptions::default()),
    )
    .expect("jit")
}

/// Both backends side by side under the exact contract of `spinal_compiler::differential`;
/// inputs at their defaults plus 0.25 per input index.
fn compare(c: &Compiled, steps: u64, opt: OptLevel) -> Result<Agreed, String> {
    let inputs: Vec<f64> = c
        .checked
        .ir()
        .inputs
        .values()
        .enumerate()
        .map(|(k, p)| p.default + 0.25 * k as f64)
        .collect();
    let opts = JitOptions {
        opt_level: opt,
        ..JitOptions::default()
    };
    differential::compare(&c.checked, steps, &opts, &inputs)
}

/// [`compare`] with inputs that change: input `k` steps between its default and that plus 1
/// every 3 + k steps, so edges, pulses and slopes of inputs fire (and outputs' event twins run).
fn compare_varying(c: &Compiled, steps: u64, opt: OptLevel) -> Result<Agreed, String> {
    let defaults: Vec<f64> = c.checked.ir().inputs.values().map(|p| p.default).collect();
    let opts = JitOptions {
        opt_level: opt,
        ..JitOptions::default()
    };
    differential::compare_driven(&c.checked, steps, &opts, &mut |step, ins| {
        for (k, (slot, d)) in ins.iter_mut().zip(&defaults).enumerate() {
            let on = (step / (3 + k as u64)) % 2 == 1;
            *slot = d + if on { 1.0 } else { 0.0 };
        }
    })
}

/// Cases of the random differential test: `SPINAL_DIFF_CASES` (default 300).
pub(crate) fn diff_cases() -> u32 {
    std::env::var("SPINAL_DIFF_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300)
}

#[test]
fn the_differential_stops_at_the_first_non_finite_value() {
    // x overflows to inf at step 1 and y = x - x is NaN from step 2 on.
    let c = compile_str(
        "nf.circuit",
        "circuit Nf { state x = 1e200  x(t+1) = x * 1e200  state y = 0  y(t+1) = x - x  output o = y }",
        &Options::default(),
    )
    .unwrap();
    assert_eq!(
        compare(&c, 10, OptLevel::None),
        Ok(Agreed::NonFinite { step: 1 })
    );
    assert!(same_value(f64::NAN, -f64::NAN));
    assert!(!same_value(f64::INFINITY, f64::NEG_INFINITY));
    assert!(!same_value(0.0, -0.0));
}

#[test]
fn library_and_fixtures_are_bit_identical() {
    let files = crate::support::library_and_fixtures();
    for f in &files {
        let c = compile(f.to_str().expect("utf8"));
        let steps = if c.checked.ir().states.len() > 1000 {
            300
        } else {
            3000
        };
        for opt in [OptLevel::None, OptLevel::Speed] {
            if let Err(e) = compare(&c, steps, opt) {
                panic!("{} ({opt:?}): {e}", f.display());
            }
        }
        // The other integrator too.
        let other = match c.checked.ir().integrator {
            spinal_compiler::ir::Integrator::Euler => spinal_compiler::ir::Integrator::Rk4,
            spinal_compiler::ir::Integrator::Rk4 => spinal_compiler::ir::Integrator::Euler,
        };
        let c2 = Compiled {
            sources: c.sources.clone(),
            checked: std::sync::Arc::new((*c.checked).clone().with_integrator(other)),
            times: c.times,
        };
        if let Err(e) = compare(&c2, steps.min(1000), OptLevel::None) {
            panic!("{} ({other:?}): {e}", f.display());
        }
    }
}

#[test]
fn benchmark_circuits_reproduce_the_checkpoints_through_the_jit() {
    let text =
        std::fs::read_to_string(crate::support::root().join("tests/data/bench_checkpoints.json"))
            .unwrap();
    let ck: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (name, file, steps) in [
        ("quad4", "circuits/bench/quad4.circuit", 10_000),
        ("ring1000", "circuits/bench/ring1000.circuit", 10_000),
        ("so2", "circuits/bench/so2.circuit", 1_000_000),
    ] {
        let c = compile(file);
        let mut j = jit_instance(&c);
        let mut out = vec![0.0; j.outputs().len()];
        let points = ck[name].as_object().unwrap();
        for step in 1..=steps {
            j.step(&[], &mut out);
            if let Some(vals) = points.get(&step.to_string()) {
                for (k, v) in vals.as_array().unwrap().iter().enumerate() {
                    let want: f64 = v.as_str().unwrap().parse().unwrap();
                    assert!(
                        (out[k] - want).abs() <= 1e-9,
                        "{name} step {step}: {} vs {want}",
                        out[k]
                    );
                }
            }
        }
    }
}

#[test]
fn compile_cache_reuses_code_for_an_identical_circuit_only() {
    use spinal_compiler::codegen::compile_cached;
    use spinal_compiler::layout::Layout;
    let src = "circuit CacheMe { state x = 0.5  x(t+1) = tanh(1.1 * x + 0.01)  output o = x }";
    let opts = JitOptions::default();
    let c = compile_str("cache.circuit", src, &Options::default()).unwrap();
    let layout = std::sync::Arc::new(Layout::new(&c.checked, &[]));
    let (a, hit_a) = compile_cached(&c.checked, &layout, &opts).unwrap();
    // The same text compiled again is a different `Checked` with equal contents: a hit.
    let again = compile_str("cache.circuit", src, &Options::default()).unwrap();
    let (b, hit_b) = compile_cached(&again.checked, &layout, &opts).unwrap();
    assert!(!hit_a && hit_b);
    assert!(std::sync::Arc::ptr_eq(&a, &b));
    // Same name, same file name, another constant: another circuit, another compilation.
    let other = compile_str(
        "cache.circuit",
        &src.replace("0.01", "0.02"),
        &Options::default(),
    )
    .unwrap();
    let (d, hit_d) = compile_cached(
        &other.checked,
        &std::sync::Arc::new(Layout::new(&other.checked, &[])),
        &opts,
    )
    .unwrap();
    assert!(!hit_d && !std::sync::Arc::ptr_eq(&a, &d));
    // 0.0 and -0.0 compare equal as numbers but are different constants.
    let z = "circuit Zero { state x = 1  x(t+1) = x * 0.0  output o = 1 / x }";
    let pz = compile_str("z.circuit", z, &Options::default()).unwrap();
    let nz = compile_str("z.circuit", &z.replace("0.0", "-0.0"), &Options::default()).unwrap();
    let (cp, _) = compile_cached(
        &pz.checked,
        &std::sync::Arc::new(Layout::new(&pz.checked, &[])),
        &opts,
    )
    .unwrap();
    let (cn, hit) = compile_cached(
        &nz.checked,
        &std::sync::Arc::new(Layout::new(&nz.checked, &[])),
        &opts,
    )
    .unwrap();
    assert!(!hit && !std::sync::Arc::ptr_eq(&cp, &cn));
}

/// Regression (review A1): the cache keyed code by circuit name and sources, so a test harness
/// named like a circuit of its file ran the circuit's code: 100/200/300 instead of 1/2/3, and a
/// segfault when the two layouts differed in size.
#[test]
fn a_test_named_like_its_circuit_runs_its_own_code() {
    use spinal_compiler::pipeline::compile_test;
    use spinal_compiler::sources::MemLoader;
    let mut states = String::new();
    for k in 0..300 {
        states.push_str(&format!("state s{k} = {k}  s{k}(t+1) = s{k} + 100\n"));
    }
    let src = format!(
        "circuit Big {{\n{states} output o = s1\n}}\n\
         test Big {{\n state c = 0  c(t+1) = c + 1\n output o = c\n steps = 3\n snapshot none\n}}\n"
    );
    let path = std::path::Path::new("big.circuit");
    let circuit = compile_str("big.circuit", &src, &Options::default()).unwrap();
    let mut loader = MemLoader::default().with("big.circuit", &src);
    let harness = compile_test(path, "Big", &mut loader).unwrap();
    let mut ci = jit_instance(&circuit);
    let mut hi = jit_instance(&harness.compiled);
    let mut o = [0.0];
    let mut seen = Vec::new();
    for _ in 0..3 {
        ci.step(&[], &mut o);
        hi.step(&[], &mut o);
        seen.push(o[0]);
    }
    assert_eq!(seen, [1.0, 2.0, 3.0]);
}

/// Code compiled for one layout cannot be paired with another: the constructor refuses.
#[test]
fn jit_code_refuses_a_layout_it_was_not_compiled_for() {
    use spinal_compiler::codegen::{JitCircuit, compile};
    use spinal_compiler::layout::Layout;
    use std::sync::Arc;
    let small = compile_str(
        "a.circuit",
        "circuit A { state x = 0  x(t+1) = x + 1  output o = x }",
        &Options::default(),
    )
    .unwrap();
    let big = compile_str(
        "b.circuit",
        "circuit B { state x[k in 0..500] = k  for k in 0..500 { x[k](t+1) = x[k] + 1 }  output o = x[499] }",
        &Options::default(),
    )
    .unwrap();
    let code = Arc::new(
        compile(
            &small.checked,
            &Layout::new(&small.checked, &[]),
            &JitOptions::default(),
        )
        .unwrap(),
    );
    let wrong = JitCircuit::new(
        Arc::clone(&code),
        Arc::clone(&big.checked),
        Arc::new(Layout::new(&big.checked, &[])),
    );
    assert!(
        wrong.is_err(),
        "code for 1 state accepted a 500-state layout"
    );
    // Nor can code be generated for a layout of another circuit (review: a delay line's head
    // would default to the tick slot and its store would leave the buffer).
    let delayed = compile_str(
        "d.circuit",
        "circuit D { input u = 0  delay h[1] = u  output o = h[1] }",
        &Options::default(),
    )
    .unwrap();
    let foreign = Layout::new(&small.checked, &[]);
    assert!(compile(&delayed.checked, &foreign, &JitOptions::default()).is_err());
    let mut probed = Layout::new(&small.checked, &[]);
    probed.probes.push(spinal_compiler::layout::Probe::Param(
        spinal_compiler::ir::ParamId::from_u32(0),
    ));
    assert!(compile(&small.checked, &probed, &JitOptions::default()).is_err());
    // Code review 2, R12: nor can it run another circuit whose buffers have the same shapes
    // (`x + 2` for `x + 1`); an equal circuit compiled again is the same circuit.
    let other = compile_str(
        "a2.circuit",
        "circuit A { state x = 0  x(t+1) = x + 2  output o = x }",
        &Options::default(),
    )
    .unwrap();
    let foreign = JitCircuit::new(
        Arc::clone(&code),
        Arc::clone(&other.checked),
        Arc::new(Layout::new(&other.checked, &[])),
    );
    let e = foreign
        .err()
        .expect("code of `x + 1` ran the equations of `x + 2`");
    assert!(
        e.to_string().contains("same buffers, another circuit"),
        "{e}"
    );
    let again = compile_str(
        "a.circuit",
        "circuit A { state x = 0  x(t+1) = x + 1  output o = x }",
        &Options::default(),
    )
    .unwrap();
    assert!(
        JitCircuit::new(
            Arc::clone(&code),
            Arc::clone(&again.checked),
            Arc::new(Layout::new(&again.checked, &[])),
        )
        .is_ok()
    );
    let right = JitCircuit::new(
        code,
        Arc::clone(&small.checked),
        Arc::new(Layout::new(&small.checked, &[])),
    );
    assert!(right.is_ok());
}

/// The process-wide cache keeps at most `CACHE_CAPACITY` compilations.
#[test]
fn compile_cache_is_bounded() {
    use spinal_compiler::codegen::{CACHE_CAPACITY, cache_len, compile_cached};
    use spinal_compiler::layout::Layout;
    for k in 0..CACHE_CAPACITY + 8 {
        let src = format!("circuit Evict {{ state x = 0  x(t+1) = x + {k}.5  output o = x }}");
        let c = compile_str("evict.circuit", &src, &Options::default()).unwrap();
        compile_cached(
            &c.checked,
            &std::sync::Arc::new(Layout::new(&c.checked, &[])),
            &JitOptions::default(),
        )
        .unwrap();
        assert!(cache_len() <= CACHE_CAPACITY);
    }
}

#[test]
fn parameters_change_without_recompiling() {
    use spinal_compiler::codegen::compilations_on_this_thread;
    let c = compile("circuits/neurons/matsuoka.circuit");
    let mut j = jit_instance(&c);
    let mut i = instantiate(&c.sources, &c.checked, &[], Backend::Interp).unwrap();
    let compiled = compilations_on_this_thread();
    let tau = j.params().iter().position(|p| p.name == "tau").unwrap();
    for v in [0.02, 0.08] {
        j.set_param(tau, v);
        i.set_param(tau, v);
        j.reset();
        i.reset();
        let (mut a, mut b) = (vec![0.0; 3], vec![0.0; 3]);
        for _ in 0..500 {
            j.step(&[0.0, 0.0], &mut a);
            i.step(&[0.0, 0.0], &mut b);
        }
        assert_eq!(a, b);
    }
    assert_eq!(
        compilations_on_this_thread(),
        compiled,
        "a parameter change recompiled"
    );
}

// ---------------------------------------------------------------- random circuits

pub(crate) struct Gen {
    pub(crate) s: u64,
    /// Event functions and `deriv` are run-time, and may only be read in first-phase updates
    /// and outputs (E0331 in a `then` phase): on only while generating those.
    pub(crate) events: bool,
}

impl Gen {
    fn next(&mut self) -> u64 {
        self.s ^= self.s << 13;
        self.s ^= self.s >> 7;
        self.s ^= self.s << 17;
        self.s
    }
    pub(crate) fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
    pub(crate) fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len() as u64) as usize]
    }
    pub(crate) fn num(&mut self) -> String {
        let v = (self.below(2001) as f64 - 1000.0) / 400.0;
        format!("{v}")
    }
    /// A numeric expression over `atoms`.
    pub(crate) fn expr(&mut self, atoms: &[String], depth: u32) -> String {
        if depth == 0 || self.below(4) == 0 {
            return if self.below(5) == 0 {
                self.num()
            } else {
                atoms[self.below(atoms.len() as u64) as usize].clone()
            };
        }
        let d = depth - 1;
        let kinds = if self.events { 14 } else { 12 };
        match self.below(kinds) {
            // `deriv` is per second: times `dt`, a change per step (any function takes it).
            12 => format!("(deriv({}) * dt)", self.expr(atoms, d)),
            13 => {
                let e = self.expr(atoms, d);
                match self.below(4) {
                    0 => format!("(if rising({e} > 0) then 1 else 0)"),
                    // `since` is in seconds: divided by `dt`, a pure number for any function.
                    1 => format!("(since({e} > 0.2) / dt)"),
                    2 => format!("(if pulse({e} > 0.1, 0.02) then 1 else -1)"),
                    _ => format!("(if latch({e} > 0.5, {e} < -0.5) then 1 else 0)"),
                }
            }
            0..=3 => {
                let op = self.pick(&["+", "-", "*", "/", "%"]);
                format!("({} {op} {})", self.expr(atoms, d), self.expr(atoms, d))
            }
            4 => format!(
                "{}({})",
                self.pick(&[
                    "tanh", "sin", "cos", "abs", "sigmoid", "floor", "round", "sign"
                ]),
                self.expr(atoms, d)
            ),
            5 => format!("exp(-abs({}))", self.expr(atoms, d)),
            6 => format!(
                "sqrt(abs({})) + log(1 + abs({}))",
                self.expr(atoms, d),
                self.expr(atoms, d)
            ),
            7 => format!(
                "{}({}, {})",
                self.pick(&["max", "min", "atan2"]),
                self.expr(atoms, d),
                self.expr(atoms, d)
            ),
            8 => format!(
                "clamp({}, -1, 1) + {}(clamp({}, -5, 5))",
                self.expr(atoms, d),
                self.pick(&["sinh", "cosh"]),
                self.expr(atoms, d)
            ),
            9 => {
                let cmp = self.pick(&["<", "<=", ">", ">=", "==", "!="]);
                let logic = self.pick(&["and", "or"]);
                format!(
                    "(if {} {cmp} {} {logic} not ({} > 0) then {} else {})",
                    self.expr(atoms, d),
                    self.expr(atoms, d),
                    self.expr(atoms, d),
                    self.expr(atoms, d),
                    self.expr(atoms, d)
                )
            }
            10 => format!(
                "pow(abs({}), {})",
                self.expr(atoms, d),
                self.pick(&["0.5", "2", "1.5"])
            ),
            _ => format!("-{}", self.expr(atoms, d)),
        }
    }

    pub(crate) fn circuit(&mut self) -> String {
        let n_states = 1 + self.below(5) as usize;
        let n_params = 1 + self.below(3) as usize;
        let n_lets = self.below(4) as usize;
        let n_sub = self.below(3) as usize;
        let delay_len = 1 + self.below(6);
        let mut src = String::from(
            "circuit Sub { param g = 0.9  input u = 0  state s = 0.1  state c = 0\n  s(t+1) = tanh(g * s + u)\n  c(t+1) = (c + 1) % 3\n  output y = s * g + c }\n",
        );
        src.push_str("circuit R {\n");
        src.push_str(&format!(
            "  dt = {}\n  integrator = {}\n",
            self.pick(&["0.01", "0.05", "0.001"]),
            self.pick(&["euler", "rk4"])
        ));
        let mut atoms: Vec<String> = vec!["t".into(), "in0".into()];
        src.push_str(&format!("  input in0 = {}\n", self.num()));
        for p in 0..n_params {
            src.push_str(&format!("  param p{p} = {}\n", self.num()));
            atoms.push(format!("p{p}"));
        }
        for s in 0..n_states {
            src.push_str(&format!("  state x{s} = {}\n", self.num()));
            atoms.push(format!("x{s}"));
        }
        src.push_str(&format!(
            "  delay h[{delay_len}] = x0 init {}\n",
            self.num()
        ));
        atoms.push(format!("h[{}]", self.below(delay_len + 1)));
        if n_sub > 0 {
            let g = self.expr(&atoms[2..2 + n_params], 1);
            src.push_str(&format!("  node sub[i in 0..{n_sub}] = Sub(g = {g} + i)\n"));
            for k in 0..n_sub {
                atoms.push(format!("sub[{k}].y"));
            }
        }
        // A ring of 8..12 identical nodes: compiled as a loop by the JIT when the trees match.
        let ring = 8 + self.below(5);
        let coupling = self.pick(&["0.3", "-0.7", "p0"]);
        src.push_str(&format!(
            "  node ring[i in 0..{ring}] = Sub(g = 0.5 + 0.01 * p0)\n"
        ));
        src.push_str(&format!(
            "  for i in 0..{ring} {{ ring[i].u = {coupling} * ring[(i + 1) % {ring}].y - ring[(i + {ring} - 1) % {ring}].y * {} }}\n",
            atoms[2]
        ));
        atoms.push("ring[0].y".into());
        let state_atoms = atoms.clone();
        atoms.push(format!(
            "h[abs(floor({})) % {}]",
            state_atoms[2 + n_params],
            delay_len + 2
        ));
        for l in 0..n_lets {
            let e = self.expr(&atoms, 3);
            src.push_str(&format!("  let l{l} = {e}\n"));
            atoms.push(format!("l{l}"));
        }
        for k in 0..n_sub {
            let e = self.expr(&atoms, 2);
            src.push_str(&format!("  sub[{k}].u = {e}\n"));
        }
        let mut later = Vec::new();
        for s in 0..n_states {
            let first_phase = self.below(4) != 0;
            self.events = first_phase;
            let e = self.expr(&atoms, 3);
            self.events = false;
            let line = match self.below(3) {
                0 => format!("  d(x{s})/dt = tanh({e}) - x{s}\n"),
                1 => format!("  (0.5 + abs(p0)) * d(x{s})/dt = tanh({e}) - x{s}\n"),
                _ => format!("  x{s}(t+1) = tanh({e})\n"),
            };
            // Some states also get an `on` reset (read, like the equation, at the phase's start).
            let reset = if self.below(3) == 0 {
                self.events = first_phase;
                let v = self.expr(&atoms, 2);
                self.events = false;
                format!("  on x{s} > {} {{ x{s} = tanh({v}) }}\n", self.num())
            } else {
                String::new()
            };
            if first_phase {
                src.push_str(&line);
                src.push_str(&reset);
            } else {
                later.push(line);
                later.push(reset);
            }
        }
        if !later.is_empty() {
            src.push_str("  then {\n");
            for l in later {
                src.push_str(&l);
            }
            src.push_str("  }\n");
        }
        // Outputs read events too (of the input, through lets): their output twins.
        for o in 0..2 {
            self.events = true;
            let e = self.expr(&atoms, 3);
            self.events = false;
            src.push_str(&format!("  output o{o} = {e}\n"));
        }
        src.push_str("}\n");
        src
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: diff_cases(), .. ProptestConfig::default() })]

    /// Random valid circuits: at both optimisation levels the JIT matches the interpreter under
    /// the contract of `differential::same_value` over 200 steps (outputs and every state slot).
    #[test]
    fn random_circuits_are_bit_identical(seed in 1u64..u64::MAX) {
        let src = Gen { s: seed, events: false }.circuit();
        let c = compile_str("random.circuit", &src, &Options::default())
            .unwrap_or_else(|f| panic!("generator produced an invalid circuit:\n{src}\n{}", spinal_compiler::render::render_all(&f.diags, &f.sources)));
        for opt in [OptLevel::None, OptLevel::Speed] {
            if let Err(e) = compare_varying(&c, 200, opt) {
                panic!("{opt:?}: {e}\n{src}");
            }
        }
    }
}

#[test]
fn node_arrays_compile_to_loops() {
    let c = compile("circuits/bench/ring1000.circuit");
    let layout = spinal_compiler::layout::Layout::new(&c.checked, &[]);
    let code =
        spinal_compiler::codegen::compile(&c.checked, &layout, &JitOptions::default()).unwrap();
    assert_eq!(code.loops, vec![("osc".to_string(), 1000)]);
    assert!(
        code.times.n_clif_insts < 1000,
        "{} CLIF instructions: the array was unrolled",
        code.times.n_clif_insts
    );
    // quad4's four legs are one group too, compiled straight-line as two `f64x2` pairs: no
    // loop, and no neighbour read through memory (a shuffle of the pairs).
    let q = compile("circuits/bench/quad4.circuit");
    let ql = spinal_compiler::layout::Layout::new(&q.checked, &[]);
    let qc = spinal_compiler::codegen::compile(&q.checked, &ql, &JitOptions::default()).unwrap();
    assert_eq!(qc.loops, vec![("legs".to_string(), 4)]);
    let step = qc.clif.split("; spinal_step").nth(1).unwrap();
    let step = step.split("; spinal_").next().unwrap();
    assert!(!step.contains("block1"), "quad4's step has a loop:\n{step}");
    assert_eq!(step.matches("shuffle").count(), 4, "{step}");
    // The random generator's rings take the loop path too.
    let src = "circuit Sub { param g = 0.9  input u = 0  state s = 0.1  s(t+1) = tanh(g * s + u)  output y = s * g }
               circuit R { param p0 = 0.3  node ring[i in 0..9] = Sub(g = 0.5 + 0.01 * p0)
                 for i in 0..9 { ring[i].u = p0 * ring[(i + 1) % 9].y - ring[(i + 8) % 9].y }
                 output o = ring[0].y }";
    let r = compile_str("ring.circuit", src, &Options::default()).unwrap();
    let rl = spinal_compiler::layout::Layout::new(&r.checked, &[]);
    assert_eq!(
        spinal_compiler::codegen::compile(&r.checked, &rl, &JitOptions::default())
            .unwrap()
            .loops
            .len(),
        1
    );
    compare(&r, 500, OptLevel::None).unwrap();
}

#[test]
fn array_ports_inside_a_node_array_take_the_loop_path_bit_identically() {
    // Each ring member has array ports of its own (wired per element from its neighbours): the
    // instances are still isomorphic, so the ring compiles to one loop. The root's array input
    // feeds two members by constant index and the output array reads every member.
    let src = "circuit Cell { param g = 0.9  input u[2] = 0  state s = 0.1
                 s(t+1) = tanh(g * s + u[0] - 0.5 * u[1])
                 output y[k in 0..2] = s * (g + k) }
               circuit R { input kick[2] = 0  node ring[i in 0..10] = Cell(g = 0.5 + 0.02 * i)
                 for i in 0..10 {
                   ring[i].u[0] = ring[(i + 1) % 10].y[0]
                   ring[i].u[1] = ring[(i + 9) % 10].y[1]
                 }
                 output o[i in 0..10] = ring[i].y[1] + kick[0] - kick[1] }";
    let r = compile_str("ring.circuit", src, &Options::default()).unwrap();
    let rl = spinal_compiler::layout::Layout::new(&r.checked, &[]);
    let code = spinal_compiler::codegen::compile(&r.checked, &rl, &JitOptions::default()).unwrap();
    assert_eq!(code.loops, vec![("ring".to_string(), 10)]);
    for opt in [OptLevel::None, OptLevel::Speed] {
        assert_eq!(compare(&r, 500, opt), Ok(Agreed::Finite), "{opt:?}");
    }
    // Inputs other than the defaults reach the outputs identically too.
    let opts = JitOptions::default();
    assert_eq!(
        differential::compare(&r.checked, 200, &opts, &[0.75, -1.5]),
        Ok(Agreed::Finite)
    );
}

#[test]
fn hand_written_baselines_compute_the_same_circuits() {
    use spinal_cli::bench::native;
    let jit = |file: &str| jit_instance(&compile(file));
    let mut q = jit("circuits/bench/quad4.circuit");
    let mut nq = native::Quad4::new();
    let (mut a, mut b) = ([0.0; 4], vec![0.0; 4]);
    for _ in 0..2000 {
        nq.step(&mut a);
        q.step(&[], &mut b);
        assert_eq!(a.to_vec(), b);
    }
    let mut r = jit("circuits/bench/ring1000.circuit");
    let mut nr = native::Ring::new(1000);
    let mut o = vec![0.0];
    for _ in 0..500 {
        let x = nr.step();
        r.step(&[], &mut o);
        assert_eq!(x.to_bits(), o[0].to_bits());
    }
    let mut s = jit("circuits/bench/so2.circuit");
    let mut ns = native::So2::new();
    for _ in 0..5000 {
        let x = ns.step();
        s.step(&[], &mut o);
        assert_eq!(x.to_bits(), o[0].to_bits());
    }
}

/// The host-CPU baselines (constants folded, ring edges peeled) compute the same numbers as the
/// portable ones, bit for bit.
#[test]
fn host_cpu_baselines_compute_what_the_portable_ones_do() {
    use spinal_cli::bench::{Baseline, native};
    use spinal_cli::bench_host::final_output;
    let mut q = native::Quad4::new();
    let mut out = [0.0; 4];
    (0..2000).for_each(|_| q.step(&mut out));
    assert_eq!(
        final_output(Baseline::Quad4, 2000).to_bits(),
        out[0].to_bits()
    );
    // The batched kernel's last lane is quad4's first leg.
    assert_eq!(
        final_output(Baseline::Quad4Lanes, 2000).to_bits(),
        out[0].to_bits()
    );
    let mut r = native::Ring::new(1000);
    let x = (0..500).map(|_| r.step()).last().unwrap();
    assert_eq!(
        final_output(Baseline::Ring(1000), 500).to_bits(),
        x.to_bits()
    );
    let mut s = native::So2::new();
    let x = (0..5000).map(|_| s.step()).last().unwrap();
    assert_eq!(final_output(Baseline::So2, 5000).to_bits(), x.to_bits());
}

#[test]
fn events_and_timers_are_bit_identical() {
    let c = compile_str(
        "ev.circuit",
        "circuit Ev { dt = 0.003  input u = 0.3  state x = 0.2  state n = 0  n(t+1) = n + 1
           x(t+1) = tanh(1.7 * x + u - 0.4 * deriv(x) + (if pulse(x > 0.1, 0.02) then 0.3 else -0.2))
           let c = sin(0.37 * n) > 0.2
           output a = rising(c)  output b = falling(c)  output l = latch(rising(c), x < 0)
           output s = since(c)  output dx = deriv(x * x) }",
        &Options::default(),
    )
    .unwrap();
    for opt in [OptLevel::None, OptLevel::Speed] {
        assert_eq!(compare(&c, 3000, opt), Ok(Agreed::Finite), "{opt:?}");
    }
}

/// The examples (array ports, units, events, the standard library, and the language examples:
/// open chains, functions, resets in a sub-stepped RK4 node) run bit-identically, and
/// their scenarios pass.
#[test]
fn examples_are_bit_identical_and_their_scenarios_pass() {
    let examples = crate::support::root().join("examples");
    let mut paths: Vec<std::path::PathBuf> = Vec::new();
    for dir in [examples.clone(), examples.join("language")] {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            paths.push(e.path());
        }
    }
    assert!(
        paths
            .iter()
            .any(|p| p.ends_with("language/half_centre.circuit"))
    );
    for path in paths {
        if path.extension().is_none_or(|x| x != "circuit") {
            continue;
        }
        let rel = crate::support::rel(&path);
        let c = compile(rel.to_str().unwrap());
        for opt in [OptLevel::None, OptLevel::Speed] {
            if let Err(err) = compare(&c, 2000, opt) {
                panic!("{} ({opt:?}): {err}", rel.display());
            }
        }
    }
    let dir = crate::support::root().join("examples");
    let (code, out, err) = crate::support::cli(&["test", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
}
