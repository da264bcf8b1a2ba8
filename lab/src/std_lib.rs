//! The standard library shipped inside the `spinal` binary: the circuit library of this
//! repository (`circuits/`), embedded at build time by `build.rs`. An import path that starts
//! with `std/` names it (`import "std/neurons/matsuoka"`, the `.circuit` is optional), and so do
//! the paths of files it loads itself (`std/modules/weights/ffnn_w1.csv`).

use std::path::{Component, Path, PathBuf};

include!(concat!(env!("OUT_DIR"), "/std_lib.rs"));

/// The prefix that names the standard library.
pub const PREFIX: &str = "std";

/// The contents of standard-library file `path` (`std/...`), if it is one.
pub fn file(path: &Path) -> Option<&'static [u8]> {
    let rel = under_std(path)?;
    FILES
        .iter()
        .find(|(p, _)| Path::new(p) == rel)
        .map(|(_, b)| *b)
}

/// `path` without its leading `std/`, if it has one.
pub fn under_std(path: &Path) -> Option<&Path> {
    let mut c = path.components();
    match c.next() {
        Some(Component::Normal(first)) if first == PREFIX => Some(c.as_path()),
        _ => None,
    }
}

/// The standard-library path an import names: `std/neurons/matsuoka` →
/// `std/neurons/matsuoka.circuit`.
pub fn import_path(target: &str) -> PathBuf {
    let p = spinal_compiler::sources::normalize(Path::new(target));
    if p.extension().is_some() {
        p
    } else {
        p.with_extension("circuit")
    }
}

/// Every circuit of the standard library, as `std/...` paths.
pub fn circuits() -> impl Iterator<Item = String> {
    FILES
        .iter()
        .filter(|(p, _)| p.ends_with(".circuit"))
        .map(|(p, _)| format!("{PREFIX}/{p}"))
}
