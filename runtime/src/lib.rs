//! `spinal-runtime`: what every compiled circuit implements, whatever backend produced it, and the
//! pinned math shared by all backends. Knows nothing of the compiler.
//!
//! Architecture invariant: depends on no workspace crate and nothing heavy, so the hardware layer
//! can be built and tested against a hand-written [`Circuit`].

pub mod bind;
pub mod circuit;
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

pub use circuit::{Circuit, PortInfo, PortKind, StepError};
pub use port::{CommandMode, PortMeta, SafePolicy, schema_hash};
pub use slot_names::SlotNames;
