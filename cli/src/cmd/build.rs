//! `spinal build FILE --target x86_64|aarch64|c [-o DIR] [--name NAME]`: an ahead-of-time object
//! (or, for `c`, the same functions as portable C), its C header and `spinal_math.c` (see
//! `spinal_compiler::export`).
use std::io::Write;
use std::path::Path;

use spinal_compiler::codegen::object::Target;
use spinal_compiler::export::{self, Artefact};
use spinal_compiler::pipeline::{Compiled, Options};
use spinal_compiler::sources::Loader;

use crate::args::{BuildArgs, TargetArg};
use crate::{compile_or_report, usage};

pub fn build_cmd(
    a: BuildArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let opts = Options {
        circuit: a.circuit.clone(),
        ..Options::default()
    };
    let Some(compiled) = compile_or_report(&a.file, loader, &opts, stderr) else {
        return 1;
    };
    let target = match a.target {
        TargetArg::X86_64 => Target::X86_64,
        TargetArg::Aarch64 => Target::Aarch64,
        TargetArg::C => return build_c(&compiled, &a, stdout, stderr),
    };
    let artefact = match build_artefact(&compiled, &a.file, target, a.name.as_deref()) {
        Ok(x) => x,
        Err(code) => return report(code, stderr),
    };
    if let Err(e) = write_artefact(&artefact, &a.out) {
        let _ = writeln!(stderr, "error: {e}");
        return 1;
    }
    let p = &artefact.prefix;
    let dir = a.out.display();
    let _ = writeln!(
        stdout,
        "wrote {dir}/{p}.o ({} bytes, {}), {dir}/{p}.h, {dir}/spinal_math.c",
        artefact.object.bytes.len(),
        target.name()
    );
    let calls = if artefact.object.imports.is_empty() {
        "no math functions".to_string()
    } else {
        artefact.object.imports.join(", ")
    };
    let cc = match target {
        Target::X86_64 => "cc",
        Target::Aarch64 => "aarch64-linux-gnu-gcc",
    };
    let _ = writeln!(
        stdout,
        "{p}: {} state slots, {} parameters, {} inputs, {} outputs; calls {calls}\nlink: {cc} main.c {dir}/{p}.o {dir}/spinal_math.c -I {dir} -lm",
        artefact.object.n_state,
        artefact.object.n_params,
        artefact.layout.inputs.len(),
        artefact.layout.outputs.len(),
    );
    0
}

/// `--target c`: `NAME.c`, `NAME.h` and `spinal_math.c`.
fn build_c(
    compiled: &Compiled,
    a: &BuildArgs,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let c = match portable_artefact(compiled, &a.file, a.name.as_deref()) {
        Ok(c) if c.prefix == "spinal_math" => {
            return usage(
                stderr,
                "`--name spinal_math`: portable C writes `spinal_math.c` itself; choose another name",
            );
        }
        Ok(c) => c,
        Err(e) => return report(e, stderr),
    };
    let p = &c.prefix;
    if let Err(e) = write_files(
        &a.out,
        &[
            (format!("{p}.c"), c.c.as_bytes()),
            (format!("{p}.h"), c.header.as_bytes()),
            ("spinal_math.c".to_string(), c.math_c.as_bytes()),
        ],
    ) {
        let _ = writeln!(stderr, "error: {e}");
        return 1;
    }
    let dir = a.out.display();
    let _ = writeln!(
        stdout,
        "wrote {dir}/{p}.c ({} bytes, portable C), {dir}/{p}.h, {dir}/spinal_math.c
compile: cc -ffp-contract=off main.c {dir}/{p}.c {dir}/spinal_math.c -I {dir} -lm",
        c.c.len()
    );
    0
}

/// The prefix for `name` (default: the circuit's name in snake case), checked.
fn prefix_for(compiled: &Compiled, name: Option<&str>) -> Result<String, BuildError> {
    let prefix = match name {
        Some(n) => n.to_string(),
        None => export::default_prefix(&compiled.checked.ir().name),
    };
    if !spinal_compiler::export::c_names::is_c_identifier(&prefix) {
        return Err(BuildError::Usage(format!(
            "`--name {prefix}`: the name must be a C identifier (letters, digits and `_`, not \
             starting with a digit, not a C keyword)"
        )));
    }
    Ok(prefix)
}

fn source_name(file: &Path) -> String {
    file.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The portable C of `compiled` (`NAME.c`, `NAME.h`, `spinal_math.c`).
pub(crate) fn portable_artefact(
    compiled: &Compiled,
    file: &Path,
    name: Option<&str>,
) -> Result<export::PortableC, BuildError> {
    let prefix = prefix_for(compiled, name)?;
    export::portable_c(&compiled.checked, &prefix, &source_name(file))
        .map_err(|e| BuildError::Internal(e.to_string()))
}

/// Why an artefact could not be made: a usage error (exit 2) or an internal one (exit 1).
pub(crate) enum BuildError {
    Usage(String),
    Internal(String),
}

pub(crate) fn report(e: BuildError, stderr: &mut dyn Write) -> i32 {
    match e {
        BuildError::Usage(m) => usage(stderr, &m),
        BuildError::Internal(m) => {
            let _ = writeln!(stderr, "error: {m}");
            1
        }
    }
}

pub(crate) fn build_artefact(
    compiled: &Compiled,
    file: &Path,
    target: Target,
    name: Option<&str>,
) -> Result<Artefact, BuildError> {
    let prefix = prefix_for(compiled, name)?;
    export::build(&compiled.checked, target, &prefix, &source_name(file))
        .map_err(|e| BuildError::Internal(e.to_string()))
}

fn write_artefact(x: &Artefact, dir: &Path) -> Result<(), String> {
    write_files(
        dir,
        &[
            (format!("{}.o", x.prefix), &x.object.bytes),
            (format!("{}.h", x.prefix), x.header.as_bytes()),
            ("spinal_math.c".to_string(), x.math_c.as_bytes()),
        ],
    )
}

fn write_files(dir: &Path, files: &[(String, &[u8])]) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create `{}`: {e}", dir.display()))?;
    for (name, bytes) in files {
        let p = dir.join(name);
        std::fs::write(&p, bytes).map_err(|e| format!("cannot write `{}`: {e}", p.display()))?;
    }
    Ok(())
}
