//! `spinal-runtime`: what every compiled circuit implements, whatever backend produced it, and the
//! pinned math shared by all backends. Knows nothing of the compiler.
//!
//! Architecture invariant: depends on no workspace crate and nothing heavy, so the hardware layer
//! can be built and tested against a hand-written [`Circuit`].
//!
//! A compiled circuit comes from `spinal_compiler::instance::instantiate` (its crate page shows
//! source text compiled and stepped from Rust); this crate's [`run::Runner`] then binds it to a
//! [`hal::Hardware`] (a simulated robot, a Dynamixel bus, a UDP or Zenoh robot) with the
//! safety guards, and `examples/embed/jit_loop.rs` steps one in a 1 kHz loop of your own.

pub mod bind;
pub mod circuit;
pub mod columns;
pub mod csv;
pub mod dynamixel;
pub mod hal;
pub mod joint_resources;
pub mod math;
pub mod mock;
pub mod monitored;
pub mod port;
pub mod replay;
pub mod report;
pub mod rng;
pub mod run;
pub mod sensor_hold;
pub mod sensor_model;
pub mod slot_names;
pub mod suggest;
pub mod udp;

pub use circuit::{
    Circuit, PortInfo, PortKind, RunStop, StepError, Steps, check_steps, run_step_by_step,
};
pub use port::{CommandMode, PortMeta, SafePolicy, schema_hash};
pub use slot_names::SlotNames;
