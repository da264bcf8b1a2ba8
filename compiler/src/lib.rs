//! `spinal-compiler`: `.circuit` source to checked IR to running code.
//!
//! | stage     | function                 | in → out                                  | errors                         |
//! |-----------|--------------------------|-------------------------------------------|--------------------------------|
//! | read      | [`pipeline::parse_all`]    | paths → [`sources::SourceMap`] + ASTs     | missing imports, not UTF-8     |
//! | parse     | `spinal_grammar::parse`  | `&str` → `ast::File`                      | first syntax error             |
//! | lower     | [`lower::lower`]         | ASTs → [`ir::FlatCircuit`]                    | all name, type, shape errors   |
//! | check     | [`check::check`]         | `ir::FlatCircuit` → [`check::Checked`]        | algebraic loops, param cycles  |
//! | layout    | [`layout::Layout::new`]  | `&Checked` → slot assignment              | none                           |
//! | interpret | [`interp::Program::new`] | `Checked` + `Layout` → [`interp::Interp`] | none                           |
//!
//! The library does no IO of its own: files come through a [`sources::Loader`]; printing and
//! argument parsing live in the `spinal-cli` crate.
//!
//! # Compile a circuit and step it from Rust
//!
//! Source text (or files, through a [`sources::Loader`]) to checked IR, then an instance on a
//! backend: the JIT's native code or the reference interpreter, the same
//! [`spinal_runtime::Circuit`] either way. A step takes the inputs and writes the outputs, in
//! the order of `inputs()` and `outputs()`, and allocates nothing.
//!
//! ```
//! use spinal_compiler::instance::{Backend, instantiate};
//! use spinal_compiler::pipeline::{Options, compile_str};
//! use spinal_runtime::Circuit;
//!
//! let src = "circuit Leak {\n    dt = 0.001\n    input u = 0\n    state x = 0\n    \
//!            0.1 * d(x)/dt = u - x\n    output y = x\n}\n";
//! let compiled = compile_str("leak.circuit", src, &Options::default()).unwrap_or_else(|f| {
//!     panic!("{}", spinal_compiler::render::render_all(&f.diags, &f.sources))
//! });
//! let jit = Backend::Jit(Default::default());
//! let mut leak = instantiate(&compiled.sources, &compiled.checked, &[], jit).unwrap();
//! assert_eq!(leak.inputs()[0].name, "u");
//! let mut out = [0.0];
//! for _ in 0..100 {
//!     leak.step(&[1.0], &mut out); // 0.1 s of a unit step into a 0.1 s time constant
//! }
//! assert!((out[0] - (1.0 - (-1.0f64).exp())).abs() < 0.01);
//! // The interpreter gives the same numbers, bit for bit.
//! let mut interp = instantiate(&compiled.sources, &compiled.checked, &[], Backend::Interp).unwrap();
//! let mut same = [0.0];
//! for _ in 0..100 {
//!     interp.step(&[1.0], &mut same);
//! }
//! assert_eq!(out[0].to_bits(), same[0].to_bits());
//! ```
//!
//! `examples/embed/jit_loop.rs` (`cargo run --release -p spinal-lab --example jit_loop`)
//! runs a library controller in a 1 kHz loop on absolute deadlines.

pub mod check;
pub mod codegen;
pub mod differential;
pub mod expectation;
pub mod export;
pub mod fold;
pub mod fuzzing;
pub mod graph;
pub mod instance;
pub mod interp;
pub mod ir;
pub mod layout;
pub mod lower;
pub mod measure;
pub mod ops;
pub mod params;
pub mod pipeline;
pub mod render;
pub mod scenario;
pub mod sources;
pub mod suggest;
pub mod trace;
pub mod units;
