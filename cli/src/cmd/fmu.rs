//! `spinal export-fmu FILE [-o FILE.fmu]`: see `spinal_compiler::export::fmi`.
use std::io::Write;

use spinal_compiler::sources::Loader;

use crate::args::ExportFmuArgs;

pub fn export_fmu_cmd(
    _a: ExportFmuArgs,
    _loader: &mut dyn Loader,
    _stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let _ = writeln!(stderr, "error: not yet");
    1
}
