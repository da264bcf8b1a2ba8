//! One module per subcommand; each takes its parsed arguments, the loader and the two writers,
//! and returns the exit code.

pub mod bench;
pub mod bench_peers;
pub mod bench_processes;
pub mod build;
pub mod check;
pub mod drive;
pub mod fake_dynamixel;
pub mod fake_robot;
pub mod fit;
pub mod fmt;
pub mod fmu;
pub mod graph;
pub mod plot;
pub mod replay;
pub mod run;
pub mod sim;
pub mod sweep;
pub mod test;
pub mod trials;
pub mod tune;
#[cfg(feature = "viewer")]
pub mod view;
pub mod watch;
