//! Artefacts that run without Spinal: ahead-of-time objects linked into a C harness (x86-64
//! natively, aarch64 with Debian's cross compiler under qemu-user) and FMI 3.0 units simulated
//! by fmpy, each compared with the interpreter.
//!
//! The tools come from `scripts/setup.sh` (the README's test command runs it). A missing tool
//! fails the test with the command that installs it, never a silent pass.

mod aot;
mod fmu;

use std::path::PathBuf;
use std::process::Command;

/// A scratch folder of its own for one test.
pub fn scratch(name: &str) -> PathBuf {
    crate::support::scratch_dir(&format!("export-{name}"))
}

/// `name` on the PATH, or a failure that says how to install it.
pub fn tool(name: &str, package: &str) -> PathBuf {
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join(name))
            .find(|p| p.is_file())
    });
    found.unwrap_or_else(|| {
        panic!(
            "`{name}` is not installed, so this test cannot run. Install it with \
             `scripts/setup.sh` (Debian: apt-get install {package}); the README's test \
             command `scripts/test.sh` does this first"
        )
    })
}

/// Runs a command; panics with its output if it fails.
pub fn run(cmd: &mut Command) -> std::process::Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot start {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The integer value of `#define NAME value` in a header.
pub fn define(header: &str, name: &str) -> usize {
    header
        .lines()
        .find_map(|l| l.strip_prefix(&format!("#define {name} ")))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("the header has no `#define {name}`"))
}
