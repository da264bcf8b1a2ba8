//! The language's run-time semantics, one property per test: update order, phases, integrators,
//! delays, parameters, composition, types.

use spinal_runtime::Circuit;

use crate::support::{compile_src, interp, run_rows};

fn rows(src: &str, steps: usize) -> Vec<Vec<f64>> {
    let c = compile_src(src).unwrap_or_else(|e| panic!("{e}"));
    let mut i = interp(c, &[]);
    run_rows(&mut i, steps)
}

#[test]
fn updates_are_synchronous_by_default() {
    // a and b swap every step: both right-hand sides read step-t values.
    let r = rows(
        "circuit A { state a = 1  state b = 0  a(t+1) = b  b(t+1) = a  output oa = a  output ob = b }",
        3,
    );
    assert_eq!(r, vec![vec![0.0, 1.0], vec![1.0, 0.0], vec![0.0, 1.0]]);
}

#[test]
fn then_blocks_see_earlier_phases() {
    // Phase 1 reads the a committed by phase 0; a synchronous copy would lag one step.
    let r = rows(
        "circuit A { state a = 0  state lag = 0  state seq = 0
           a(t+1) = a + 1  lag(t+1) = a
           then { seq(t+1) = a }
           output l = lag  output s = seq }",
        3,
    );
    assert_eq!(r, vec![vec![0.0, 1.0], vec![1.0, 2.0], vec![2.0, 3.0]]);
}

#[test]
fn euler_follows_the_reference_operation_order() {
    // x + (dt/tau) * rhs, exactly.
    let r = rows(
        "circuit A { dt = 0.1  param tau = 0.3  state x = 1  tau * d(x)/dt = -x + 2  output o = x }",
        2,
    );
    let k = 0.1f64 / 0.3;
    let x1 = 1.0 + k * (-1.0 + 2.0);
    let x2 = x1 + k * (-x1 + 2.0);
    assert_eq!(r[0][0].to_bits(), x1.to_bits());
    assert_eq!(r[1][0].to_bits(), x2.to_bits());
}

#[test]
fn rk4_is_fourth_order() {
    // dx/dt = -x, x(0) = 1, integrated to t = 1: error shrinks ~16x when dt halves.
    let err = |dt: f64, steps: usize| {
        let src = format!(
            "circuit A {{ dt = {dt}  integrator = rk4  state x = 1  d(x)/dt = -x  output o = x }}"
        );
        let r = rows(&src, steps);
        (r[steps - 1][0] - (-1.0f64).exp()).abs()
    };
    let (e1, e2) = (err(0.1, 10), err(0.05, 20));
    assert!(e1 < 1e-6, "rk4 error {e1}");
    let ratio = e1 / e2;
    assert!((14.0..18.0).contains(&ratio), "convergence ratio {ratio}");
    // Euler is first order.
    let src =
        |dt: f64| format!("circuit A {{ dt = {dt}  state x = 1  d(x)/dt = -x  output o = x }}");
    let eu1 = (rows(&src(0.01), 100)[99][0] - (-1.0f64).exp()).abs();
    let eu2 = (rows(&src(0.005), 200)[199][0] - (-1.0f64).exp()).abs();
    assert!(
        (1.8..2.2).contains(&(eu1 / eu2)),
        "euler ratio {}",
        eu1 / eu2
    );
}

#[test]
fn rk4_stages_see_time_and_held_inputs() {
    // dx/dt = t integrates exactly with RK4: x(1) = 1/2.
    let r = rows(
        "circuit A { dt = 0.25  integrator = rk4  state x = 0  d(x)/dt = t  output o = x }",
        4,
    );
    assert!((r[3][0] - 0.5).abs() < 1e-15, "{}", r[3][0]);
}

#[test]
fn delay_lines_read_past_values() {
    // x counts 0,1,2,...; h[k] is x k steps ago; h[0] is x now; reads before the start give init.
    let r = rows(
        "circuit A { state x = 0  x(t+1) = x + 1
           delay h[3] = x init -1
           output now = h[0]  output one = h[1]  output three = h[3]  output rt = h[x % 2 + 1] }",
        5,
    );
    // After step n, x = n.
    assert_eq!(r[0], vec![1.0, 0.0, -1.0, -1.0]);
    assert_eq!(r[3], vec![4.0, 3.0, 1.0, 3.0]);
    assert_eq!(r[4], vec![5.0, 4.0, 2.0, 3.0]);
}

#[test]
fn run_time_delay_position_is_clamped() {
    let r = rows(
        "circuit A { state x = 0  x(t+1) = x + 1  delay h[2] = x
           output big = h[x + 10]  output neg = h[-3 - x] }",
        4,
    );
    assert_eq!(r[3], vec![2.0, 4.0]);
}

#[test]
fn parameters_are_buffers_with_derived_defaults() {
    let c = compile_src(
        "circuit A { param a = 2  param b = a * 3  state x = b  x(t+1) = x + a  output o = x }",
    )
    .unwrap();
    let mut i = interp(c, &[]);
    assert_eq!(run_rows(&mut i, 1)[0], vec![8.0]);
    // Changing `a` re-derives `b` and the initial state, without recompiling.
    let a = i.params().iter().position(|p| p.name == "a").unwrap();
    i.set_param(a, 10.0);
    i.reset();
    assert_eq!(run_rows(&mut i, 1)[0], vec![40.0]);
    // Pinning `b` overrides its default.
    let b = i.params().iter().position(|p| p.name == "b").unwrap();
    i.set_param(b, 1.0);
    i.reset();
    assert_eq!(run_rows(&mut i, 1)[0], vec![11.0]);
}

#[test]
fn nodes_arrays_and_wiring() {
    let r = rows(
        "circuit Gain { param k = 1  input x = 0  output y = k * x }
         circuit Top {
           input u = 2
           node g[i in 0..3] = Gain(k = i + 1)
           for i in 0..3 { g[i].x = u + i }
           node chain = Gain(k = 10)
           chain.x = g[2].y
           output s = g[0].y + g[1].y + g[2].y
           output c = chain.y
         }",
        1,
    );
    // (2+0)*1 + (2+1)*2 + (2+2)*3 = 20; chain = 10 * 12.
    assert_eq!(r[0], vec![20.0, 120.0]);
}

#[test]
fn unwired_inputs_use_their_defaults() {
    let r = rows(
        "circuit G { input x = 7  output y = x }  circuit T { node g = G()  output o = g.y }",
        1,
    );
    assert_eq!(r[0], vec![7.0]);
}

#[test]
fn booleans_select_and_latches() {
    let r = rows(
        "circuit A { state n = 0  n(t+1) = n + 1
           state latched: bool = false
           latched(t+1) = latched or n == 2
           output l = latched  output pick = if n > 2 and not (n == 4) then 1 else 0 }",
        5,
    );
    let l: Vec<f64> = r.iter().map(|x| x[0]).collect();
    let p: Vec<f64> = r.iter().map(|x| x[1]).collect();
    assert_eq!(l, vec![0.0, 0.0, 1.0, 1.0, 1.0]);
    assert_eq!(p, vec![0.0, 0.0, 1.0, 0.0, 1.0]);
}

#[test]
fn arrays_sums_and_matrices() {
    let r = rows(
        "circuit A { param w[2][3] = [[1, 2, 3], [4, 5, 6]]
           let x[j in 0..3] = j + 1
           let y[i in 0..2] = sum(j in 0..3: w[i][j] * x[j])
           output y0 = y[0]  output y1 = y[1] }",
        1,
    );
    assert_eq!(r[0], vec![14.0, 32.0]);
}

#[test]
fn time_and_builtins() {
    let r = rows(
        "circuit A { dt = 0.5  output time = t  output step = dt  output p = pi }",
        2,
    );
    assert_eq!(r[0], vec![0.5, 0.5, std::f64::consts::PI]);
    assert_eq!(r[1][0], 1.0);
}

#[test]
fn constant_folding_uses_the_pinned_library() {
    let r = rows(
        "circuit A { output a = tanh(0.3)  output b = exp(1.5)  output c = sigmoid(-2)  output d = 7 % -3 }",
        1,
    );
    assert_eq!(r[0][0].to_bits(), libm::tanh(0.3).to_bits());
    assert_eq!(r[0][1].to_bits(), libm::exp(1.5).to_bits());
    assert_eq!(r[0][2].to_bits(), (1.0 / (1.0 + libm::exp(2.0))).to_bits());
    assert_eq!(r[0][3], 1.0);
}

#[test]
fn math_uses_the_pinned_library() {
    // Inputs, not constants: the functions run at step time (constant folding has its own test,
    // `constant_folding_uses_the_pinned_library`).
    let r = rows(
        "circuit A { input x = 0.3  input y = 1.5  input z = -2  input m = 7  input k = -3
           output a = tanh(x)  output b = exp(y)  output c = sigmoid(z)  output d = m % k }",
        1,
    );
    assert_eq!(r[0][0].to_bits(), libm::tanh(0.3).to_bits());
    assert_eq!(r[0][1].to_bits(), libm::exp(1.5).to_bits());
    assert_eq!(r[0][2].to_bits(), (1.0 / (1.0 + libm::exp(2.0))).to_bits());
    assert_eq!(r[0][3], 1.0);
}

#[test]
fn non_finite_values_stop_the_run_naming_the_variable() {
    let c = compile_src("circuit A { state x = 1  x(t+1) = x * 1e200  output o = x }").unwrap();
    let mut i = interp(c, &[]);
    let plan = spinal_compiler::trace::InputPlan::defaults(&i);
    let mut buf = Vec::new();
    let err = spinal_compiler::trace::run(&mut i, 10, &plan, &mut buf).unwrap_err();
    assert_eq!(
        err.to_string(),
        "`x` became inf at step 2; the run was stopped"
    );
    // The rows before the fault were written.
    assert_eq!(String::from_utf8(buf).unwrap().lines().count(), 2);
}

#[test]
fn reset_restores_initial_state() {
    let c = compile_src(
        "circuit A { state x = 0  x(t+1) = x + 1  delay h[2] = x  output o = x + h[2] }",
    )
    .unwrap();
    let mut i = interp(c, &[]);
    let first = run_rows(&mut i, 5);
    i.reset();
    assert_eq!(run_rows(&mut i, 5), first);
}

#[test]
fn enums_name_the_modes_of_a_state_machine() {
    // Normal -> Hold after a contact, Hold -> Descend after 2 steps, Descend -> Normal.
    let r = rows(
        "circuit Leg {
           enum Mode { Normal, Hold, Descend }
           input contact: bool = true
           state mode = Mode.Normal
           state timer = 0
           mode(t+1) = if mode == Mode.Normal and contact then Mode.Hold
                       else if mode == Mode.Hold and timer >= 2 then Mode.Descend
                       else if mode == Mode.Descend then Mode.Normal
                       else mode
           timer(t+1) = if mode == Mode.Hold then timer + 1 else 0
           output m = mode
         }",
        6,
    );
    let m: Vec<f64> = r.iter().map(|x| x[0]).collect();
    assert_eq!(m, vec![1.0, 1.0, 1.0, 2.0, 0.0, 1.0]);
    let e = compile_src("circuit A { enum Mode { A, B }  output o = Mode.C }").unwrap_err();
    assert!(
        e.contains("enum `Mode` has no variant `C`") && e.contains("valid variants: A, B"),
        "{e}"
    );
}

/// Events, timers, latches and `deriv` (docs/language.md, "Events and timers"): the values in
/// the output context, derived by hand from the delay-line rule (the memory is the value one
/// step earlier), on both backends.
#[test]
fn events_and_timers_follow_the_delay_line_rule() {
    let src = "circuit Ev {
        dt = 0.01
        state n = 0
        n(t+1) = n + 1
        let c = (n >= 3 and n < 6) or (n >= 8 and n < 9) or n == 10
        output cond = c
        output up = rising(c)
        output down = falling(c)
        output held = latch(n == 4, n == 9)
        output ago = since(c)
        output p = pulse(c, 0.03)
        output slope = deriv(n * n)
    }";
    // Outputs see the state after step k (n = k).
    let cond = [0, 0, 1, 1, 1, 0, 0, 1, 0, 1, 0, 0];
    let up = [0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0];
    let down = [0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1, 0];
    let held = [0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0, 0];
    // The rise at n = 10 comes while the pulse started at n = 8 runs (8, 9, 10): ignored.
    let pulse = [0, 0, 1, 1, 1, 0, 0, 1, 1, 1, 0, 0];
    let ago_steps = [1, 2, 0, 0, 0, 1, 2, 0, 1, 0, 1, 2];
    for backend in ["interp", "jit"] {
        let c = compile_src(src).unwrap();
        let rows = if backend == "interp" {
            run_rows(&mut interp(c, &[]), 12)
        } else {
            let mut j = spinal_compiler::instance::instantiate(
                &c.sources,
                &c.checked,
                &[],
                spinal_compiler::instance::Backend::Jit(Default::default()),
            )
            .unwrap();
            run_rows(j.as_mut(), 12)
        };
        for (k, r) in rows.iter().enumerate() {
            let at = |col: usize| r[col];
            assert_eq!(at(0), f64::from(cond[k]), "{backend} cond step {}", k + 1);
            assert_eq!(at(1), f64::from(up[k]), "{backend} rising step {}", k + 1);
            assert_eq!(
                at(2),
                f64::from(down[k]),
                "{backend} falling step {}",
                k + 1
            );
            assert_eq!(at(3), f64::from(held[k]), "{backend} latch step {}", k + 1);
            assert!(
                (at(4) - 0.01 * f64::from(ago_steps[k])).abs() < 1e-12,
                "{backend} since step {}: {}",
                k + 1,
                at(4)
            );
            assert_eq!(at(5), f64::from(pulse[k]), "{backend} pulse step {}", k + 1);
            // (k^2 - (k-1)^2) / dt = (2k - 1) * 100.
            let kk = (k + 1) as f64;
            assert!(
                (at(6) - (2.0 * kk - 1.0) * 100.0).abs() < 1e-9,
                "{backend} deriv step {}",
                k + 1
            );
        }
    }
}

/// In an update (the step's own context) an edge is seen in the step whose pre-step values
/// make the condition true; `deriv` is 0 on the first step.
#[test]
fn events_in_updates_count_edges() {
    let r = rows(
        "circuit E { dt = 0.5  state n = 0  n(t+1) = n + 1
           state edges = 0  edges(t+1) = edges + (if rising(n % 3 == 0) then 1 else 0)
           state d0 = 7  d0(t+1) = deriv(n)
           output e = edges  output d = d0 }",
        7,
    );
    // n before steps 1..7: 0 1 2 3 4 5 6; n % 3 == 0 at 0, 3, 6: rising at steps 1, 4, 7.
    let e: Vec<f64> = r.iter().map(|row| row[0]).collect();
    assert_eq!(e, [1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0]);
    // deriv(n) in step 1 is 0 (nothing before), then (1 - 0) / 0.5 = 2.
    assert_eq!(r[0][1], 0.0);
    assert_eq!(r[1][1], 2.0);
}

/// Steps `src` with constant `inputs` on the interpreter and on the JIT, asserts that every
/// output (and state slot) of every step is bit-identical, and returns the interpreter's rows.
fn both_backends(src: &str, inputs: &[f64], steps: usize) -> Vec<Vec<f64>> {
    let c = compile_src(src).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        interp(c, &[]).inputs().len(),
        inputs.len(),
        "one value per input port"
    );
    crate::events::driven(src, steps, |_| inputs.to_vec())
}

#[test]
fn array_ports_are_one_port_per_element() {
    let src = "circuit A {
        param k = 2
        input hip[4] = 0.5 { unit \"rad\", range -3..3, stale 0.05 }
        input bias[i in 0..3] = 0.25 * i
        input contact[2]: bool = false
        output torque[i in 0..4] = k * hip[i] + i { unit \"N*m\", limit -9..9, mode effort, safe 0 }
        output o[2] = bias[2] - hip[3]
        output any = if contact[0] or contact[1] then hip[2] else -1
    }";
    let c = compile_src(src).unwrap();
    let i = interp(c, &[]);
    let names =
        |ps: &[spinal_runtime::PortInfo]| ps.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(i.inputs()),
        [
            "hip[0]",
            "hip[1]",
            "hip[2]",
            "hip[3]",
            "bias[0]",
            "bias[1]",
            "bias[2]",
            "contact[0]",
            "contact[1]"
        ]
    );
    assert_eq!(
        names(i.outputs()),
        [
            "torque[0]",
            "torque[1]",
            "torque[2]",
            "torque[3]",
            "o[0]",
            "o[1]",
            "any"
        ]
    );
    // `= 0.5` is every element's default; `[i in 0..3]` computes one per element.
    let defaults: Vec<f64> = i.inputs().iter().map(|p| p.default).collect();
    assert_eq!(defaults, [0.5, 0.5, 0.5, 0.5, 0.0, 0.25, 0.5, 0.0, 0.0]);
    // The attributes apply to every element.
    for p in &i.inputs()[..4] {
        assert_eq!(p.meta.unit.as_deref(), Some("rad"), "{}", p.name);
        assert_eq!(
            (p.meta.range, p.meta.stale_s),
            (Some((-3.0, 3.0)), Some(0.05))
        );
    }
    assert!(i.inputs()[4..].iter().all(|p| p.meta.unit.is_none()));
    assert_eq!(i.inputs()[7].kind, spinal_runtime::PortKind::Bool);
    for p in &i.outputs()[..4] {
        assert_eq!(p.meta.limit, Some((-9.0, 9.0)), "{}", p.name);
        assert_eq!(p.meta.mode, spinal_runtime::CommandMode::Effort);
        assert_eq!(p.meta.safe, spinal_runtime::SafePolicy::Value(0.0));
    }
    // Each element is read on its own, on both backends.
    let r = both_backends(src, &[1.0, 2.0, 3.0, 4.0, 0.0, 0.25, 0.5, 0.0, 1.0], 2);
    assert_eq!(r[0], vec![2.0, 5.0, 8.0, 11.0, -3.5, -3.5, 3.0]);
    let r = both_backends(src, &[1.0, 2.0, 3.0, 4.0, 0.0, 0.25, 0.5, 0.0, 0.0], 1);
    assert_eq!(r[0][6], -1.0);
}

#[test]
fn array_ports_mean_what_the_scalar_ports_they_replace_mean() {
    // The quadruped idiom before array ports: four named inputs gathered by an `if` chain, four
    // named outputs. The array form must compute the same bits, step after step.
    let scalar = "circuit Q {
        input hip_lf = 0  input hip_rf = 0  input hip_rh = 0  input hip_lh = 0
        let hip[i in 0..4] = if i == 0 then hip_lf else if i == 1 then hip_rf
                             else if i == 2 then hip_rh else hip_lh
        state u[i in 0..4] = 0.1 * i
        for i in 0..4 { 0.05 * d(u[i])/dt = -u[i] + 0.7 * hip[i] - 0.3 * u[(i + 1) % 4] }
        output t_lf = tanh(u[0])  output t_rf = tanh(u[1])
        output t_rh = tanh(u[2])  output t_lh = tanh(u[3])
    }";
    let array = "circuit Q {
        input hip[4] = 0
        state u[i in 0..4] = 0.1 * i
        for i in 0..4 { 0.05 * d(u[i])/dt = -u[i] + 0.7 * hip[i] - 0.3 * u[(i + 1) % 4] }
        output torque[i in 0..4] = tanh(u[i])
    }";
    let inputs = [0.3, -1.25, 2.0, 0.0625];
    let a = both_backends(scalar, &inputs, 200);
    let b = both_backends(array, &inputs, 200);
    let bits = |r: &Vec<Vec<f64>>| -> Vec<Vec<u64>> {
        r.iter()
            .map(|x| x.iter().map(|v| v.to_bits()).collect())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert!(
        a[199].iter().all(|v| *v != 0.0),
        "the inputs reached every element"
    );
}

#[test]
fn node_port_arrays_are_wired_and_read_per_element() {
    // A child with array ports inside a node array, wired element by element from the root's
    // array ports (constant and loop-variable indices), read back per element.
    let src = "circuit Leg {
        input cmd[2] = 0
        param a = 0.5
        state x = 0
        x(t+1) = a * x + cmd[0] - cmd[1]
        output pos[i in 0..2] = x * (i + 1)
      }
      circuit Top {
        input hip[3] = 0
        node legs[i in 0..3] = Leg(a = 0.5 * i)
        for i in 0..3 {
            legs[i].cmd[0] = hip[i]
            legs[i].cmd[1] = hip[(i + 1) % 3]
        }
        node extra = Leg()
        extra.cmd[1] = hip[2]
        output p[i in 0..3] = legs[i].pos[1]
        output first = legs[2].pos[0]
        output e = extra.pos[0] + extra.cmd[0]
      }";
    let r = both_backends(src, &[1.0, 2.0, 4.0], 2);
    // Step 1: x_i = hip[i] - hip[i+1] = -1, -2, 3; pos[1] = 2 x.
    assert_eq!(r[0], vec![-2.0, -4.0, 6.0, 3.0, -4.0]);
    // Step 2: x_i = 0.5 i x_i + ... : -1, -3, 6; extra: 0.5 * -4 - 4 = -6.
    assert_eq!(r[1], vec![-2.0, -6.0, 12.0, 6.0, -6.0]);
}

/// Review finding: an edge on the step right after a pulse ends starts a new pulse.
#[test]
fn a_pulse_restarts_on_the_step_after_it_ends() {
    // c true at steps 3 and 6 (pre-step n = 2 and 5); N = 3: steps 3-5, then 6-8.
    let r = rows(
        "circuit P { dt = 0.01  state n = 0  n(t+1) = n + 1
           state on = 0  on(t+1) = if pulse(n == 2 or n == 5, 0.03) then 1 else 0
           output o = on }",
        9,
    );
    let o: Vec<f64> = r.iter().map(|row| row[0]).collect();
    assert_eq!(o, [0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0]);
}

/// Issue 33, item 3: `atan2`, `sign`, `sinh` and `cosh`, the pinned `libm` functions (and for
/// `sign` comparisons only), bit-identical on both backends; `atan2` keeps its quadrant and
/// `sign` keeps a zero's sign.
#[test]
fn atan2_sign_and_the_hyperbolic_functions() {
    let src = "circuit H {
        input y = 0
        input x = 0
        output q = atan2(y, x)
        output s = sign(y)
        output sh = sinh(x)
        output ch = cosh(x)
        output id = cosh(x) * cosh(x) - sinh(x) * sinh(x)
    }";
    let pi = std::f64::consts::PI;
    for (y, x, q) in [
        (1.0, 1.0, pi / 4.0),
        (1.0, -1.0, 3.0 * pi / 4.0),
        (-1.0, -1.0, -3.0 * pi / 4.0),
        (0.0, -1.0, pi),
        (-0.0, -1.0, -pi),
        (0.0, 0.0, 0.0),
    ] {
        let r = both_backends(src, &[y, x], 1);
        assert_eq!(r[0][0], q, "atan2({y}, {x})");
        assert_eq!(r[0][0], libm::atan2(y, x));
        let s = if y > 0.0 {
            1.0
        } else if y < 0.0 {
            -1.0
        } else {
            y
        };
        assert_eq!(r[0][1].to_bits(), s.to_bits(), "sign({y})");
        assert_eq!(r[0][2], libm::sinh(x));
        assert_eq!(r[0][3], libm::cosh(x));
        assert!((r[0][4] - 1.0).abs() < 1e-12);
    }
    let r = both_backends(src, &[f64::NAN, 0.5], 1);
    assert!(r[0][1].is_nan(), "sign(NaN) is NaN");
    assert!((r[0][2] - 0.521_095_305_493_747_4).abs() < 1e-15);
}

/// Issue 33, item 2: a branch a compile-time condition rules out is not lowered, so an open
/// chain needs no modulo trick: `if i > 0 then r[i - 1] else 0` is fine at i = 0. The live
/// branch is still checked (an index out of range there is an error).
#[test]
fn a_compile_time_condition_rules_its_dead_branch_out() {
    let src = "circuit Chain {
        const N = 4
        state r[i in 0..N] = i + 1
        for i in 0..N {
            r[i](t+1) = r[i] + (if i > 0 then r[i - 1] else 0)
        }
        output head = r[0]
        output tail = r[N - 1]
    }";
    let rows = both_backends(src, &[], 2);
    // r = 1, 2, 3, 4 → 1, 3, 5, 7 → 1, 4, 8, 12.
    assert_eq!(rows[0], [1.0, 7.0]);
    assert_eq!(rows[1], [1.0, 12.0]);
    let live = "circuit Bad {
        state r[i in 0..3] = 0
        for i in 0..3 {
            r[i](t+1) = if i < 5 then r[i + 1] else 0
        }
        output o = r[0]
    }";
    let Err(e) = compile_src(live) else {
        panic!("an index out of range in the live branch must be an error");
    };
    assert!(
        e.contains("E0305") && e.contains("index 3 is out of range"),
        "{e}"
    );
}
