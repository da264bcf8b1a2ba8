//! Spinal's experiment engine: what the command line (`spinal-cli`) and the Python package
//! (`spinal-python`) both call, so neither has a second copy.
//!
//! * [`sim`]: a circuit on a simulated robot in lockstep ([`sim::simulate`]), its report;
//!   [`robot_file`] (the robot file), [`bind_lines`] (its `[[bind]]` lines), [`model_keys`]
//!   (`--model` perturbations), [`record`] (the per-tick record);
//! * [`sweep_engine`]: parameter sweeps of a circuit ([`sweep`], [`sweep_lanes`]);
//! * [`trials`]: campaigns over families of perturbed robots, with [`stats`] and [`success`];
//! * [`work_queue`]: the threads sweeps and trials run on, and how a progress callback stops them;
//! * [`FsLoader`] and [`std_lib`]: the file-system loader and the built-in standard library.

pub mod bind_lines;
pub mod cmaes;
mod fs_loader;
pub mod model_keys;
pub mod record;
pub mod robot_file;
pub mod sim;
pub mod stats;
pub mod std_lib;
pub mod success;
pub mod sweep;
pub mod sweep_engine;
pub mod sweep_lanes;
pub mod trials;
pub mod tune;
pub mod work_queue;

pub use fs_loader::FsLoader;

/// Sets `sets` (parameter index, value) on `circuit`, compiled from `ir`, then checks that every
/// sub-stepped node keeps its compiled step count ([`spinal_compiler::params::check_rates`]);
/// `Err` is a usage error naming the node and the rule.
pub fn apply_sets(
    circuit: &mut dyn spinal_runtime::Circuit,
    sets: &[(usize, f64)],
    ir: &spinal_compiler::ir::FlatCircuit,
) -> Result<(), String> {
    for &(i, v) in sets {
        circuit.set_param(i, v);
    }
    spinal_compiler::params::check_rates(ir, circuit.param_values())
}
