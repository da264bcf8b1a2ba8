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
