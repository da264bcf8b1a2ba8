//! `spinal export-fmu FILE [-o FILE.fmu] [--fmi 2|3]`: an FMI 3.0 (or 2.0) co-simulation unit.
//! The artefact of `spinal build` (x86-64) and the FMI interface code of
//! `spinal_compiler::export::fmi`, linked by the system's C compiler into
//! `binaries/x86_64-linux/NAME.so` (FMI 2.0: `binaries/linux64/`); the same circuit as portable
//! C with the interface code in `sources/` (with FMI 3.0's `buildDescription.xml`), so an
//! importer on another platform builds it; `modelDescription.xml`; the circuit's source files
//! in `resources/`.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use spinal_compiler::codegen::object::Target;
use spinal_compiler::export::fmi::{self, FmiVersion};
use spinal_compiler::pipeline::Options;
use spinal_compiler::sources::Loader;

use super::build::{build_artefact, portable_artefact, report};
use crate::args::{ExportFmuArgs, FmiArg};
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
        ..Options::default()
    };
    let Some(compiled) = compile_or_report(&a.file, loader, &opts, stderr) else {
        return 1;
    };
    let artefact = match build_artefact(&compiled, &a.file, Target::X86_64, a.name.as_deref()) {
        Ok(x) => x,
        Err(e) => return report(e, stderr),
    };
    let portable = match portable_artefact(&compiled, &a.file, a.name.as_deref()) {
        Ok(x) => x,
        Err(e) => return report(e, stderr),
    };
    let version = match a.fmi {
        FmiArg::V2 => FmiVersion::V2,
        FmiArg::V3 => FmiVersion::V3,
    };
    let id = artefact.prefix.clone();
    // The interface code's own files sit beside the artefact's while linking.
    if [
        "fmu_config",
        "fmu_core",
        "fmi2_wrapper",
        "fmi3_wrapper",
        "spinal_math",
    ]
    .contains(&id.as_str())
    {
        return crate::usage(
            stderr,
            &format!("`--name {id}`: the FMU's build uses that file name itself; choose another"),
        );
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{id}.fmu")));
    // `--cc`, else `$CC`, else `cc`; a value such as `ccache gcc` is a command and arguments.
    let cc_line =
        a.cc.clone()
            .or_else(|| std::env::var("CC").ok().filter(|c| !c.trim().is_empty()))
            .unwrap_or_else(|| "cc".to_string());
    let cc: Vec<String> = cc_line.split_whitespace().map(String::from).collect();
    if cc.is_empty() {
        return crate::usage(stderr, "`--cc`: name a C compiler");
    }
    let work = match WorkDir::new() {
        Ok(w) => w,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let lib = match link(&work.0, &artefact, version, &cc) {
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
    // sources/: the circuit as portable C with the interface code, as an importer builds it.
    let config = fmi::config_header(&artefact);
    let sources: Vec<(String, Vec<u8>)> = vec![
        (version.wrapper_file().into(), version.wrapper_c().into()),
        (format!("{id}.c"), portable.c.into_bytes()),
        ("spinal_math.c".into(), portable.math_c.into_bytes()),
        ("fmu_core.h".into(), fmi::CORE_H.into()),
        ("fmu_config.h".into(), config.into_bytes()),
        (format!("{id}.h"), portable.header.into_bytes()),
    ];
    let source_names: Vec<String> = sources.iter().map(|(n, _)| n.clone()).collect();
    let description = fmi::model_description(
        &artefact,
        version,
        &compiled.checked.ir().name,
        &file_name,
        &source_names,
    );
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), description.into_bytes()),
        (
            format!("binaries/{}/{id}.so", version.linux_x86_64_dir()),
            lib,
        ),
    ];
    for (name, bytes) in sources {
        entries.push((format!("sources/{name}"), bytes));
    }
    if version == FmiVersion::V3 {
        entries.push((
            "sources/buildDescription.xml".into(),
            fmi::build_description(&artefact, &source_names).into_bytes(),
        ));
    }
    for (name, text) in resource_names(&compiled.sources) {
        entries.push((format!("resources/{name}"), text.into_bytes()));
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
        "wrote {} ({} bytes): FMI {} co-simulation `{id}`, {} parameters, {} inputs, {} outputs, step {} s; binary for x86-64 Linux, sources/ for other platforms",
        out.display(),
        bytes.len(),
        version.name(),
        l.params.len(),
        l.inputs.len(),
        l.outputs.len(),
        artefact.param_defaults[0],
    );
    0
}

/// Where each source file goes under `resources/`: its path relative to the root file's
/// folder when it lies inside it (`legs/left.circuit`), else its name (standard-library files
/// as `std/...`), made unique with a number if two would collide.
fn resource_names(sources: &spinal_compiler::sources::SourceMap) -> Vec<(String, String)> {
    let base = sources
        .files
        .first()
        .and_then(|f| f.path.parent())
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for f in &sources.files {
        let rel = f.path.strip_prefix(&base).unwrap_or(&f.path);
        let mut name: String = rel
            .components()
            .filter_map(|c| match c {
                std::path::Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
                _ => None,
            })
            .collect::<Vec<_>>()
            .join("/");
        if name.is_empty() {
            name = "circuit.circuit".into();
        }
        let mut unique = name.clone();
        let mut k = 2;
        while !seen.insert(unique.clone()) {
            unique = format!("{k}_{name}");
            k += 1;
        }
        out.push((unique, f.text.clone()));
    }
    out
}

/// A scratch folder of this process's own, removed on drop.
struct WorkDir(PathBuf);

impl WorkDir {
    fn new() -> Result<WorkDir, String> {
        use std::sync::atomic::{AtomicU32, Ordering};
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        for _ in 0..100 {
            let k = COUNTER.fetch_add(1, Ordering::Relaxed);
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.subsec_nanos())
                .unwrap_or(0);
            let d =
                std::env::temp_dir().join(format!("spinal-fmu-{}-{k}-{nanos}", std::process::id()));
            // `create_dir`, not `create_dir_all`: a folder that exists is someone else's.
            match std::fs::create_dir(&d) {
                Ok(()) => return Ok(WorkDir(d)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => {
                    return Err(format!(
                        "cannot create a scratch folder `{}`: {e}",
                        d.display()
                    ));
                }
            }
        }
        Err("cannot create a scratch folder in the temporary directory".into())
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes the sources into `dir` and links the shared library; returns its bytes.
fn link(
    dir: &Path,
    x: &spinal_compiler::export::Artefact,
    version: FmiVersion,
    cc: &[String],
) -> Result<Vec<u8>, String> {
    let p = &x.prefix;
    let config = fmi::config_header(x);
    let files: [(String, &[u8]); 6] = [
        (format!("{p}.o"), &x.object.bytes),
        (format!("{p}.h"), x.header.as_bytes()),
        ("spinal_math.c".into(), x.math_c.as_bytes()),
        ("fmu_config.h".into(), config.as_bytes()),
        ("fmu_core.h".into(), fmi::CORE_H.as_bytes()),
        (
            version.wrapper_file().into(),
            version.wrapper_c().as_bytes(),
        ),
    ];
    for (name, bytes) in files {
        std::fs::write(dir.join(&name), bytes)
            .map_err(|e| format!("cannot write `{name}` into the scratch folder: {e}"))?;
    }
    let so = dir.join(format!("{p}.so"));
    let cc_name = cc.join(" ");
    let result = Command::new(&cc[0])
        .args(&cc[1..])
        .current_dir(dir)
        .args([
            "-shared",
            "-fPIC",
            "-O2",
            "-std=c11",
            "-fvisibility=hidden",
            "-ffp-contract=off",
            // The artefact's own symbols bind inside the library, never to a host's.
            "-Wl,-Bsymbolic",
            "-o",
        ])
        .arg(&so)
        .args([version.wrapper_file(), "spinal_math.c"])
        .arg(format!("{p}.o"))
        .args(["-I", ".", "-lm"])
        .output();
    match result {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(format!(
            "export-fmu links the FMU's shared library with a C compiler, and `{cc_name}` was not \
             found (install gcc or clang, or name one with --cc or $CC)"
        )),
        Err(e) => Err(format!("cannot run `{cc_name}`: {e}")),
        Ok(o) if !o.status.success() => Err(format!(
            "`{cc_name}` failed to link the FMU ({}):\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        )),
        Ok(_) => std::fs::read(&so).map_err(|e| format!("cannot read `{}`: {e}", so.display())),
    }
}
