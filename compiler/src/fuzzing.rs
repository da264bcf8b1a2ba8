//! The bodies of the fuzz targets in `fuzz/` (cargo-fuzz), as library functions so that the test
//! suite replays every kept input (`tests/fuzz_regressions.rs`). Each panics exactly when it
//! finds a bug: a panic anywhere in the stages it drives, or a broken contract.
//!
//! Inputs that are not UTF-8 are dropped (the reader turns them into a diagnostic before any
//! stage runs). No imports are followed: the loader only knows the one in-memory file.

use std::path::Path;

use crate::codegen::{JitOptions, OptLevel};
use crate::differential;
use crate::pipeline::{self, Options};
use crate::sources::MemLoader;

const FILE: &str = "fuzz.circuit";

/// Parser: any text gives an AST or one diagnostic, never a panic.
pub fn parse(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = spinal_grammar::parse(spinal_grammar::SourceId::default(), text);
    }
}

/// The whole front end as `spinal check` runs it: read, parse, lower, check, layout, the IR
/// dump, the diagnostic renderer, and every `test` block with its settings.
pub fn front_end(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match pipeline::compile_str(FILE, text, &Options::default()) {
        Ok(c) => {
            let _ = crate::ir::display::dump(&c.checked);
            let _ = crate::layout::Layout::new(&c.checked, &[]);
        }
        Err(f) => {
            let _ = crate::render::render_all(&f.diags, &f.sources);
        }
    }
    let root = Path::new(FILE);
    let mut loader = MemLoader::default().with(FILE, text);
    if let Ok(names) = pipeline::list_tests(root, &mut loader) {
        for name in names {
            match pipeline::compile_test(root, &name, &mut loader) {
                Ok(t) => {
                    if let Err(d) = crate::scenario::plan(&t, root) {
                        let _ = crate::render::render_all(&d, &t.compiled.sources);
                    }
                }
                Err(f) => {
                    let _ = crate::render::render_all(&f.diags, &f.sources);
                }
            }
        }
    }
}

/// Front end, layout and an instance on each backend, stepped three times: whatever a file asks
/// for, lowering either refuses it or its state buffer fits [`crate::layout::MAX_SLOTS`] (so no
/// file makes generated code address past an `i32` displacement, or allocates without bound),
/// and nothing panics. Seeded with code review 2's ten-line file that asked for 42 GB.
pub fn instantiate(data: &[u8]) {
    use crate::instance::{Backend, instantiate};
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(c) = pipeline::compile_str(FILE, text, &Options::default()) else {
        return;
    };
    let slots = crate::layout::state_slot_count(c.checked.ir());
    assert!(
        slots <= crate::layout::MAX_SLOTS as u64,
        "lowering accepted {slots} state slots"
    );
    if c.checked.ir().exprs.len() > MAX_DIFF_EXPRS {
        return;
    }
    for backend in [Backend::Interp, Backend::Jit(JitOptions::default())] {
        let mut k = match instantiate(&c.sources, &c.checked, &[], backend) {
            Ok(k) => k,
            Err(e) => panic!("{backend:?} cannot instantiate an accepted circuit: {e}"),
        };
        let inputs: Vec<f64> = k.inputs().iter().map(|p| p.default).collect();
        let mut outputs = vec![0.0; k.outputs().len()];
        for _ in 0..3 {
            k.step(&inputs, &mut outputs);
        }
        assert_eq!(k.state_values().len(), k.state_names().len());
    }
}

/// Most IR expressions a JIT-vs-interpreter case may have (keeps each execution short).
pub const MAX_DIFF_EXPRS: usize = 20_000;

/// Front end, then the JIT against the interpreter for 50 steps under the contract of
/// [`differential`] (both optimisation levels, inputs at their defaults).
pub fn jit_vs_interp(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(c) = pipeline::compile_str(FILE, text, &Options::default()) else {
        return;
    };
    if c.checked.ir().exprs.len() > MAX_DIFF_EXPRS {
        return;
    }
    for opt_level in [OptLevel::None, OptLevel::Speed] {
        let opts = JitOptions {
            opt_level,
            ..JitOptions::default()
        };
        if let Err(e) = differential::compare(&c.checked, 50, &opts, &[]) {
            panic!("JIT and interpreter disagree ({opt_level:?}): {e}");
        }
    }
}

/// The UDP frame decoder (`docs/udp-protocol.md`): any bytes are a frame or a rejection, never a
/// panic; an accepted frame has the promised length and count, and encoding what was decoded
/// gives the same bytes back. The first byte picks the buffer size and the expected count, the
/// schema is taken from the frame so that the fuzzer gets past the schema check.
pub fn udp_frame(data: &[u8]) {
    use spinal_runtime::udp::{HEADER_LEN, MAX_VALUES, decode, encode};
    let Some((&knob, frame)) = data.split_first() else {
        return;
    };
    let capacity = (knob as usize % 8) * 3;
    let expect = (knob & 0x80 != 0).then_some(capacity / 2);
    let schema = frame
        .get(4..12)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
        .unwrap_or(0);
    let mut out = vec![f64::NAN; capacity];
    if let Ok(h) = decode(frame, schema, expect, &mut out) {
        assert!(
            h.n <= capacity && h.n <= MAX_VALUES,
            "n = {} over the buffer",
            h.n
        );
        assert_eq!(frame.len(), HEADER_LEN + 8 * h.n, "length does not match n");
        if let Some(e) = expect {
            assert_eq!(h.n, e, "count other than the expected one accepted");
        }
        let mut again = Vec::new();
        encode(&mut again, schema, h.seq, h.t_ns, &out[..h.n]);
        assert_eq!(again, frame, "decode and encode disagree");
    }
}
