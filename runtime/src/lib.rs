//! `spinal-runtime`: what every compiled circuit implements, whatever backend produced it, and the
//! pinned math shared by all backends. Knows nothing of the compiler.
//!
//! Architecture invariant: depends on no workspace crate and nothing heavy, so the hardware layer
//! can be built and tested against a hand-written [`Circuit`].

pub mod circuit;
pub mod math;

pub use circuit::{Circuit, PortInfo, PortKind, StepError};
