//! `spinal export-fmu FILE [-o FILE.fmu]`: an FMI 3.0 co-simulation unit. The artefact of
//! `spinal build` (x86-64), the FMI interface code of `spinal_compiler::export::fmi`, linked by
//! the system's C compiler into `binaries/x86_64-linux/NAME.so`, with `modelDescription.xml`
//! and the circuit's source files in `resources/`.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use spinal_compiler::codegen::object::Target;
use spinal_compiler::export::fmi;
use spinal_compiler::pipeline::Options;
use spinal_compiler::sources::Loader;

use super::build::{build_artefact, report};
use crate::args::ExportFmuArgs;
use crate::compile_or_report;

pub fn export_fmu_cmd(
    a: ExportFmuArgs,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        let _ = writeln!(
            stderr,
            "error: export-fmu builds an x86-64 Linux binary with the system's C compiler; run it on x86-64 Linux"
        );
        return 1;
    }
    let opts = Options {
        circuit: a.circuit.clone(),
    };
    let Some(compiled) = compile_or_report(&a.file, loader, &opts, stderr) else {
        return 1;
    };
    let artefact = match build_artefact(&compiled, &a.file, Target::X86_64, a.name.as_deref()) {
        Ok(x) => x,
        Err(e) => return report(e, stderr),
    };
    let id = artefact.prefix.clone();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{id}.fmu")));
    let cc =
        a.cc.clone()
            .or_else(|| std::env::var("CC").ok().filter(|c| !c.is_empty()))
            .unwrap_or_else(|| "cc".to_string());
    let work = match WorkDir::new() {
        Ok(w) => w,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let lib = match link(&work.0, &artefact, &cc) {
        Ok(l) => l,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let file_name = a
        .file
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| "circuit.circuit".into());
    let description = fmi::model_description(&artefact, &compiled.checked.ir().name, &file_name);
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), description.into_bytes()),
        (format!("binaries/x86_64-linux/{id}.so"), lib),
    ];
    let mut seen = std::collections::BTreeSet::new();
    for f in &compiled.sources.files {
        let name = f
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if seen.insert(name.clone()) {
            entries.push((format!("resources/{name}"), f.text.clone().into_bytes()));
        }
    }
    let bytes = match crate::zip::archive(&entries) {
        Ok(b) => b,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    if let Err(e) = std::fs::write(&out, &bytes) {
        let _ = writeln!(stderr, "error: cannot write `{}`: {e}", out.display());
        return 1;
    }
    let l = &artefact.layout;
    let _ = writeln!(
        stdout,
        "wrote {} ({} bytes): FMI 3.0 co-simulation `{id}`, {} parameters, {} inputs, {} outputs, step {} s",
        out.display(),
        bytes.len(),
        l.params.len(),
        l.inputs.len(),
        l.outputs.len(),
        artefact.param_defaults[0],
    );
    0
}

/// A scratch folder removed on drop.
struct WorkDir(PathBuf);

impl WorkDir {
    fn new() -> Result<WorkDir, String> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let d = std::env::temp_dir().join(format!("spinal-fmu-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&d)
            .map_err(|e| format!("cannot create a scratch folder `{}`: {e}", d.display()))?;
        Ok(WorkDir(d))
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes the sources into `dir` and links the shared library; returns its bytes.
fn link(dir: &Path, x: &spinal_compiler::export::Artefact, cc: &str) -> Result<Vec<u8>, String> {
    let p = &x.prefix;
    let config = fmi::config_header(x);
    let files: [(String, &[u8]); 5] = [
        (format!("{p}.o"), &x.object.bytes),
        (format!("{p}.h"), x.header.as_bytes()),
        ("spinal_math.c".into(), x.math_c.as_bytes()),
        ("fmu_config.h".into(), config.as_bytes()),
        ("fmi3_wrapper.c".into(), fmi::WRAPPER_C.as_bytes()),
    ];
    for (name, bytes) in files {
        std::fs::write(dir.join(&name), bytes)
            .map_err(|e| format!("cannot write `{name}` into the scratch folder: {e}"))?;
    }
    let so = dir.join(format!("{p}.so"));
    let result = Command::new(cc)
        .current_dir(dir)
        .args([
            "-shared",
            "-fPIC",
            "-O2",
            "-std=c11",
            "-fvisibility=hidden",
            "-ffp-contract=off",
            "-o",
        ])
        .arg(&so)
        .args(["fmi3_wrapper.c", "spinal_math.c"])
        .arg(format!("{p}.o"))
        .args(["-I", ".", "-lm"])
        .output();
    match result {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(format!(
            "export-fmu links the FMU's shared library with a C compiler, and `{cc}` was not found \
             (install gcc or clang, or name one with --cc or $CC)"
        )),
        Err(e) => Err(format!("cannot run `{cc}`: {e}")),
        Ok(o) if !o.status.success() => Err(format!(
            "`{cc}` failed to link the FMU ({}):\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        )),
        Ok(_) => std::fs::read(&so).map_err(|e| format!("cannot read `{}`: {e}", so.display())),
    }
}
