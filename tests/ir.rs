//! IR dumps of every library circuit (ring1000 as a summary: its full dump is 1,000 copies of
//! the Matsuoka oscillator).

use spinal_compiler::ir::EntityRef;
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

/// The verifier passes on the library and catches each kind of broken invariant.
mod verifier {
    use spinal_compiler::ir::verify::{verify, verify_layout};
    use spinal_compiler::ir::{EntityRef, ExprId, ExprKind, ParamId, StateId};
    use spinal_compiler::layout::Layout;

    fn ring() -> spinal_compiler::ir::FlatCircuit {
        crate::support::compile("circuits/bench/ring1000.circuit")
            .checked
            .ir()
            .clone()
    }

    fn checks(ir: &spinal_compiler::ir::FlatCircuit) -> Vec<&'static str> {
        verify(ir)
            .err()
            .unwrap_or_default()
            .iter()
            .map(|e| e.check)
            .collect()
    }

    #[test]
    fn the_library_verifies() {
        for f in crate::support::library() {
            let c = crate::support::compile(f.to_str().unwrap());
            assert_eq!(verify(c.checked.ir()), Ok(()), "{}", f.display());
            let layout = Layout::new(&c.checked, &[]);
            assert_eq!(
                verify_layout(c.checked.ir(), &layout),
                Ok(()),
                "{}",
                f.display()
            );
        }
    }

    #[test]
    fn an_operand_after_its_user_is_caught() {
        let mut ir = ring();
        let (e, _) = ir
            .exprs
            .iter()
            .find(|(_, x)| matches!(x.kind, ExprKind::Binary { .. }))
            .unwrap();
        let last = ExprId::new(ir.exprs.len() - 1);
        if let ExprKind::Binary { lhs, .. } = &mut ir.exprs[e].kind {
            *lhs = last;
        }
        assert!(checks(&ir).contains(&"operands"), "{:?}", checks(&ir));
    }

    #[test]
    fn a_parameter_default_reading_a_state_is_caught() {
        let mut ir = ring();
        let s = ir.exprs.push(spinal_compiler::ir::Expr {
            kind: ExprKind::State(StateId::new(0)),
            ty: spinal_compiler::ir::Ty::Num,
            span: Default::default(),
            is_static: false,
        });
        ir.params[ParamId::new(1)].default = s;
        assert_eq!(checks(&ir), ["static"]);
    }

    #[test]
    fn a_node_array_that_is_not_contiguous_is_caught() {
        let mut ir = ring();
        ir.arrays[0].state_first += 1;
        assert!(checks(&ir).iter().all(|c| *c == "arrays") && !checks(&ir).is_empty());
        let mut ir = ring();
        ir.arrays[0].n += 1;
        assert_eq!(checks(&ir), ["arrays"]);
    }

    #[test]
    fn a_phase_out_of_range_and_a_missing_dt_are_caught() {
        let mut ir = ring();
        ir.states[StateId::new(0)].update.as_mut().unwrap().phase = 7;
        ir.params[ParamId::new(0)].path = "tau".into();
        let c = checks(&ir);
        // State 0 is also instance 0 of the ring, whose copies now differ from it.
        assert_eq!(c[..2], ["updates", "dt"], "{c:?}");
        assert!(c[2..].iter().all(|c| *c == "arrays"), "{c:?}");
    }

    #[test]
    fn a_sub_stepped_block_reading_outside_itself_is_caught() {
        let c = crate::support::compile("tests/fixtures/ok/rates.circuit");
        assert_eq!(verify(c.checked.ir()), Ok(()));
        // Without its held inputs, the block would read the root's states through the wiring.
        let mut ir = c.checked.ir().clone();
        ir.rates[0].held.clear();
        assert_eq!(checks(&ir), ["rates"]);
        let mut ir = c.checked.ir().clone();
        ir.rates[2].states.start -= 1;
        assert!(checks(&ir).contains(&"rates"), "{:?}", checks(&ir));
        let mut ir = c.checked.ir().clone();
        ir.rates[1].substeps = 0;
        assert_eq!(checks(&ir), ["rates"]);
    }

    #[test]
    fn overlapping_layout_slots_are_caught() {
        let c = crate::support::compile("circuits/bench/quad4.circuit");
        let mut layout = Layout::new(&c.checked, &[]);
        layout.state_slot[StateId::new(1)] = layout.state_slot[StateId::new(0)];
        let errors = verify_layout(c.checked.ir(), &layout).unwrap_err();
        assert!(errors[0].message.contains("share slot"), "{errors:?}");
        assert!(
            errors
                .iter()
                .any(|e| e.message.contains("belongs to nothing"))
        );
    }
}

/// The IR grows linearly with a node array's length (what `spinal bench` reports as bytes per
/// instance): 4× the nodes, 4× the bytes, within 2 %.
#[test]
fn ir_memory_is_linear_in_the_node_count() {
    let src =
        std::fs::read_to_string(crate::support::root().join("circuits/bench/ring1000.circuit"))
            .unwrap();
    let bytes = |n: usize| {
        let s = src.replace("const N = 1000", &format!("const N = {n}"));
        let path =
            std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ring{n}.circuit"));
        std::fs::write(&path, s).unwrap();
        let c = compile(&path.to_string_lossy());
        c.checked.ir().heap_bytes() as f64
    };
    let (small, large) = (bytes(64), bytes(256));
    let ratio = large / small;
    assert!(
        (ratio - 4.0).abs() < 0.08,
        "256 vs 64 nodes: {ratio}x the bytes"
    );
    assert!(
        large / 256.0 < 8_000.0,
        "{} bytes per oscillator",
        large / 256.0
    );
}

/// Long node arrays, and short ones with an even count, are stored strided (local state `j` of
/// instance `q` at `1 + state_first + j*n + q`), so the JIT's vector code loads two instances
/// with one load; short odd ones keep `StateId` order. Both are permutations the layout
/// verifier accepts.
#[test]
fn long_node_arrays_are_stored_strided() {
    use spinal_compiler::ir::verify::verify_layout;
    use spinal_compiler::layout::Layout;
    let ring = crate::support::compile("circuits/bench/ring1000.circuit");
    let quad = crate::support::compile("circuits/bench/quad4.circuit");
    for (c, n) in [(&ring, 1000), (&quad, 4)] {
        let ir = c.checked.ir();
        let layout = Layout::new(&c.checked, &[]);
        assert_eq!(layout.strided.len(), 1);
        let a = &layout.strided[0];
        assert_eq!((a.n, a.states_per), (n, 4));
        for (s, st) in ir.states.iter() {
            let i = s.index() as u32 - a.state_first;
            let (q, j) = (i / a.states_per, i % a.states_per);
            assert_eq!(layout.state_slot[s], 1 + a.state_first + j * a.n + q);
            assert_eq!(
                layout.slot_names.name(layout.state_slot[s] as usize),
                st.path
            );
        }
        assert_eq!(verify_layout(ir, &layout), Ok(()));
    }
    let src = "circuit Sub { param g = 0.9  input u = 0  state s = 0.1  state c = 0.2
                 s(t+1) = tanh(g * s + u)  c(t+1) = c * g  output y = s * g + c }
               circuit R { node cells[i in 0..3] = Sub(g = 0.5)
                 for i in 0..3 { cells[i].u = cells[(i + 1) % 3].y }
                 output o = cells[0].y }";
    let odd = spinal_compiler::pipeline::compile_str(
        "odd.circuit",
        src,
        &spinal_compiler::pipeline::Options::default(),
    )
    .unwrap_or_else(|f| {
        panic!(
            "{}",
            spinal_compiler::render::render_all(&f.diags, &f.sources)
        )
    });
    let ol = Layout::new(&odd.checked, &[]);
    assert!(ol.strided.is_empty());
    for (s, _) in odd.checked.ir().states.iter() {
        assert_eq!(ol.state_slot[s], 1 + s.index() as u32);
    }
    assert_eq!(verify_layout(odd.checked.ir(), &ol), Ok(()));
}

/// A node array is lowered once: instances after the first are copies of it (ids shifted,
/// paths renamed). The copies must be exactly the IR that inlining every instance gives — on
/// the whole library, the examples and fixtures, and on arrays built to take each fallback
/// (an override that folds to another shape, a sub-stepped rate block, nested arrays, events).
#[test]
fn copied_node_array_instances_are_the_inlined_ir() {
    use spinal_compiler::pipeline::{Options, compile, compile_str};
    let inline = Options {
        inline_every_instance: true,
        ..Options::default()
    };
    // The library, the examples and the fixtures (the formatter's corpus).
    let files: Vec<_> = crate::format::corpus().iter().map(|p| rel(p)).collect();
    let mut compared = 0;
    for f in &files {
        let mut loader = spinal_cli::FsLoader::rooted(crate::support::root());
        let Ok(copied) = compile(f, &mut loader, &Options::default()) else {
            continue;
        };
        let inlined = compile(f, &mut loader, &inline).unwrap();
        assert!(
            copied.checked.ir() == inlined.checked.ir(),
            "{}: the copied instances differ from the inlined ones",
            f.display()
        );
        compared += 1;
    }
    assert!(compared >= 25, "only {compared} files compared");
    let cases = [
        // Overrides differ per instance in value only (copied), then in shape (inlined).
        "circuit C { param g = 1  state s = 0.1  s(t+1) = tanh(g * s)  output y = s }
         circuit R { param p = 0.3
           node a[i in 0..6] = C(g = 0.1 * i)
           node b[i in 0..6] = C(g = if i < 3 then p else 0.5)
           output o = a[5].y + b[4].y }",
        // Nested arrays, events (hidden delay lines) and array ports inside the cells.
        "circuit Leaf { input u = 0  state s = 0  s(t+1) = u + (if rising(u > 0.5) then 1 else 0)  output y = s }
         circuit Mid { param k = 2  input x[3] = 0
           node l[j in 0..3] = Leaf()
           for j in 0..3 { l[j].u = k * x[j] }
           output z = l[0].y + l[2].y }
         circuit R { input v = 0.7
           node m[i in 0..5] = Mid(k = 1 + i)
           for i in 0..5 { m[i].x[0] = v  m[i].x[1] = v * i  m[i].x[2] = 1 }
           output o = m[4].z }",
        // A sub-stepped array (its own dt): every instance opens a rate block.
        "circuit C { dt = 0.0005  state s = 0.1  d(s)/dt = -s  output y = s }
         circuit R { dt = 0.001  node a[i in 0..4] = C()  output o = a[3].y }",
    ];
    for src in cases {
        let copied = compile_str("case.circuit", src, &Options::default()).unwrap();
        let inlined = compile_str("case.circuit", src, &inline).unwrap();
        assert!(copied.checked.ir() == inlined.checked.ir(), "{src}");
    }
}
