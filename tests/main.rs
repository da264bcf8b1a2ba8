//! The Spinal test suite: one binary, one module per concern.
//!
//! Snapshots live in `tests/snapshots/`; review changes with `cargo insta review` (or run with
//! `INSTA_UPDATE=always` and read the diff) before accepting them.

mod adversarial;
mod bench_checkpoints;
mod claims;
mod cli;
mod cli_check;
mod diagnostics;
mod editor;
mod events;
mod export;
mod fit;
mod format;
mod fuzz_regressions;
mod ir;
mod jit;
mod language;
mod limits;
mod loops;
mod lsp;
mod many_steps;
mod noise;
mod parse;
mod rates;
mod runtime;
mod scenarios;
mod semantics;
mod sim;
mod support;
mod sweep;
mod tidy;
mod traces;
