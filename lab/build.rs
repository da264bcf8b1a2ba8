//! Embeds the circuit library (`circuits/`, without its snapshots) into the engine (and so into
//! the `spinal` binary and the Python package) as the standard library: `import
//! "std/neurons/matsuoka"` works from any folder.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            if e.file_name() != "snapshots" {
                walk(&p, out);
            }
        } else {
            out.push(p);
        }
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let lib = manifest.join("../circuits");
    println!("cargo::rerun-if-changed={}", lib.display());
    let mut files = Vec::new();
    walk(&lib, &mut files);
    files.sort();
    let mut code = String::from(
        "/// The standard library: (path under `std/`, contents).\npub static FILES: &[(&str, &[u8])] = &[\n",
    );
    for f in &files {
        println!("cargo::rerun-if-changed={}", f.display());
        let rel = f.strip_prefix(&lib).expect("under circuits/");
        let rel = rel.to_string_lossy().replace('\\', "/");
        let abs = f.canonicalize().expect("library file exists");
        writeln!(
            code,
            "    ({rel:?}, include_bytes!({:?})),",
            abs.display().to_string()
        )
        .unwrap();
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("std_lib.rs");
    std::fs::write(out, code).expect("OUT_DIR is writable");
    // The examples (`examples/embed/jit_loop.rs`) find MuJoCo where spinal-sim put it.
    if let Ok(dir) = std::env::var("DEP_SPINAL_MUJOCO_LIB_DIR") {
        println!("cargo::rustc-link-arg-examples=-Wl,-rpath,{dir}");
    }
}
