//! Events read by outputs answer in the same tick (docs/language.md, "Events in outputs"):
//! an output that reads `rising`, `pulse` or `deriv` of a root input compares what it sees now
//! with what it saw one tick earlier, on both backends bit for bit.

use spinal_compiler::codegen::JitOptions;
use spinal_compiler::instance::{Backend, instantiate};
use spinal_runtime::Circuit;

use crate::support::{compile_src, interp};

/// Steps `src` on the interpreter and the JIT with the inputs `drive(step)` gives (steps from
/// 0), asserts that every output of every step is bit-identical, and returns the rows.
pub(crate) fn driven(src: &str, steps: usize, drive: impl Fn(usize) -> Vec<f64>) -> Vec<Vec<f64>> {
    let c = compile_src(src).unwrap_or_else(|e| panic!("{e}"));
    let mut jit = instantiate(
        &c.sources,
        &c.checked,
        &[],
        Backend::Jit(Default::default()),
    )
    .expect("jit");
    let mut int = interp(c, &[]);
    let n = int.outputs().len();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let mut rows = Vec::new();
    for step in 0..steps {
        let ins = drive(step);
        int.step(&ins, &mut a);
        jit.step(&ins, &mut b);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&a),
            bits(&b),
            "step {step}: interpreter {a:?}, JIT {b:?}"
        );
        let (si, sj) = (int.state_values().to_vec(), jit.state_values().to_vec());
        assert_eq!(bits(&si), bits(&sj), "step {step}: state");
        rows.push(a.clone());
    }
    rows
}

fn column(rows: &[Vec<f64>], k: usize) -> Vec<f64> {
    rows.iter().map(|r| r[k]).collect()
}

const TOUCH: [f64; 12] = [0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0];

#[test]
fn an_output_answers_an_input_edge_in_the_same_tick() {
    let src = "circuit Reflex {
        dt = 0.001
        input touch = 0 { unit \"N\" }
        let contact = touch > 0.5
        let hold = pulse(rising(contact), 0.003)
        output swing = hold
        output edge = rising(contact)
        output lift = falling(contact)
        output slope = deriv(touch)
        // The same `let` read by a state update (the first phase's own memory).
        state held_steps = 0
        held_steps(t+1) = held_steps + (if hold then 1 else 0)
        output counted = held_steps
    }";
    let r = driven(src, TOUCH.len(), |s| vec![TOUCH[s]]);
    // The touch arrives at step 2: the edge, the 3-step hold and the slope are there at once.
    assert_eq!(
        column(&r, 0),
        [0., 0., 1., 1., 1., 0., 0., 0., 0., 1., 1., 1.]
    );
    assert_eq!(
        column(&r, 1),
        [0., 0., 1., 0., 0., 0., 0., 0., 0., 1., 0., 0.]
    );
    assert_eq!(
        column(&r, 2),
        [0., 0., 0., 0., 0., 0., 0., 1., 0., 0., 0., 1.]
    );
    let slope: Vec<f64> = column(&r, 3);
    assert_eq!(slope[2], 1000.0);
    assert_eq!(slope[7], -1000.0);
    assert_eq!(slope[0], 0.0, "0 in the first step, as in an update");
    // The update saw the same pulse in the same steps: it counts 3 + 3 by the end.
    assert_eq!(
        column(&r, 4),
        [0., 0., 1., 2., 3., 3., 3., 3., 3., 4., 5., 6.]
    );
}

/// A condition that mixes a state and an input: the output compares its own view tick to tick,
/// so both a change of the input and a change made by the step show.
#[test]
fn an_output_edge_of_a_state_and_an_input_sees_both_changes() {
    let src = "circuit Mixed {
        input u = 0
        state n = 0
        n(t+1) = n + 1
        output up = rising(u > 0.5 and n % 4 != 0)
    }";
    let u = [0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 1.0];
    let r = driven(src, u.len(), |s| vec![u[s]]);
    // Outputs see n = step + 1: n % 4 == 0 at step 3 and step 7.
    // u rises at step 1 (n = 2: true), the condition drops at step 3 and comes back at step 4
    // (a rise made by the state), u falls at 6 and rises at 7 where n = 8 keeps it false.
    assert_eq!(column(&r, 0), [0., 1., 0., 0., 1., 0., 0., 0.]);
}

/// The hexapod trial's leg reflex (language-trial-2 F4) as it was first written: six
/// instances, each answering its own touch sensor in the tick it arrives.
#[test]
fn a_node_array_of_reflexes_answers_each_leg_in_its_tick() {
    let src = "circuit LegReflex {
        input touch = 0 { unit \"N\" }
        input swing_cmd: bool = false
        param f_touch = 0.5 { unit \"N\" }
        param t_hold = 0.002 { unit \"s\" }
        let contact = touch > f_touch
        let early = rising(contact) and swing_cmd
        let hold = pulse(early, t_hold)
        output swing = swing_cmd and not hold
    }
    circuit Legs {
        dt = 0.001
        input touch[6] = 0 { unit \"N\" }
        input swing_cmd: bool = true
        node leg[i in 0..6] = LegReflex()
        for i in 0..6 { leg[i].touch = touch[i]  leg[i].swing_cmd = swing_cmd }
        output swing[i in 0..6] = leg[i].swing
    }";
    // Leg k touches down at step 2 + k.
    let r = driven(src, 12, |s| {
        let mut v: Vec<f64> = (0..6).map(|k| if s >= 2 + k { 1.0 } else { 0.0 }).collect();
        v.push(1.0);
        v
    });
    for k in 0..6 {
        let col = column(&r, k);
        for (s, &x) in col.iter().enumerate() {
            let held = s == 2 + k || s == 3 + k;
            assert_eq!(x, if held { 0.0 } else { 1.0 }, "leg {k} step {s}: {col:?}");
        }
    }
}

/// An edge of states alone in an output keeps its meaning (the change the step made): no
/// twin, the same trace as before outputs had twins.
#[test]
fn an_output_edge_of_states_alone_is_the_change_the_step_made() {
    let r = driven(
        "circuit S { state n = 0  n(t+1) = n + 1  output up = rising(n >= 1) }",
        3,
        |_| vec![],
    );
    // Step 0 makes n = 1 from 0: a rise.
    assert_eq!(column(&r, 0), [1., 0., 0.]);
}

#[test]
fn a_pulse_length_is_computed_once_per_parameter_change_not_every_step() {
    // `N = max(1, round(T / dt))` reads only parameters: `prepare` computes it, and the step
    // loads it. The step calls no math function (`round` is one), and still matches the
    // interpreter while `c` toggles.
    let src = "circuit P { dt = 0.001  param T = 0.05 { unit \"s\" }  input c: bool = false
                 output y = if pulse(c, T) then 1 else 0 }";
    let p =
        spinal_compiler::pipeline::compile_str("pulse.circuit", src, &Default::default()).unwrap();
    let layout = spinal_compiler::layout::Layout::new(&p.checked, &[]);
    let code =
        spinal_compiler::codegen::compile(&p.checked, &layout, &JitOptions::default()).unwrap();
    let prepare = code.clif.split("; spinal_prepare").nth(1).unwrap();
    let prepare = prepare.split("; spinal_").next().unwrap();
    let step = code.clif.split("; spinal_step").nth(1).unwrap();
    let step = step.split("; spinal_").next().unwrap();
    assert!(
        prepare.contains("fdiv") && prepare.contains("call"),
        "{prepare}"
    );
    assert!(!step.contains("call") && !step.contains("fdiv"), "{step}");
    spinal_compiler::differential::compare_driven(
        &p.checked,
        400,
        &JitOptions::default(),
        &mut |step, ins| ins[0] = ((step / 3) % 2) as f64,
    )
    .unwrap();
    // `T` changed between two pulses: the next pulse has the new length on both backends.
    let mut j = instantiate(
        &p.sources,
        &p.checked,
        &[],
        Backend::Jit(JitOptions::default()),
    )
    .unwrap();
    let mut i = instantiate(&p.sources, &p.checked, &[], Backend::Interp).unwrap();
    let t = j.params().iter().position(|q| q.name == "T").unwrap();
    let (mut oj, mut oi) = ([0.0], [0.0]);
    let mut lengths = Vec::new();
    let mut high = 0;
    for step in 0..400 {
        if step == 200 {
            j.set_param(t, 0.02);
            i.set_param(t, 0.02);
        }
        let c = if step % 200 == 10 { 1.0 } else { 0.0 };
        j.step(&[c], &mut oj);
        i.step(&[c], &mut oi);
        assert!(
            oj[0].to_bits() == oi[0].to_bits(),
            "step {step}: JIT {} interpreter {}",
            oj[0],
            oi[0]
        );
        if oj[0] == 1.0 {
            high += 1;
        } else if high > 0 {
            lengths.push(high);
            high = 0;
        }
    }
    assert_eq!(
        lengths,
        vec![50, 20],
        "pulses of T = 50 ms, then 20 ms at dt = 1 ms"
    );
}
