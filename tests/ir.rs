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

/// Long node arrays are stored strided (local state `j` of instance `q` at
/// `1 + state_first + j*n + q`), so the JIT's vector loops load two instances with one load;
/// short ones keep `StateId` order. Both are permutations the layout verifier accepts.
#[test]
fn long_node_arrays_are_stored_strided() {
    use spinal_compiler::ir::verify::verify_layout;
    use spinal_compiler::layout::Layout;
    let ring = crate::support::compile("circuits/bench/ring1000.circuit");
    let ir = ring.checked.ir();
    let layout = Layout::new(&ring.checked, &[]);
    assert_eq!(layout.strided.len(), 1);
    let a = &layout.strided[0];
    assert_eq!((a.n, a.states_per), (1000, 4));
    for (s, st) in ir.states.iter() {
        let i = s.index() as u32 - a.state_first;
        let (q, j) = (i / a.states_per, i % a.states_per);
        assert_eq!(layout.state_slot[s], 1 + a.state_first + j * a.n + q);
        assert_eq!(layout.slot_names[layout.state_slot[s] as usize], st.path);
    }
    assert_eq!(verify_layout(ir, &layout), Ok(()));
    let quad = crate::support::compile("circuits/bench/quad4.circuit");
    let ql = Layout::new(&quad.checked, &[]);
    assert!(ql.strided.is_empty());
    for (s, _) in quad.checked.ir().states.iter() {
        assert_eq!(ql.state_slot[s], 1 + s.index() as u32);
    }
}
