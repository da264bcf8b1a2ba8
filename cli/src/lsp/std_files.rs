//! The standard library on disk, for the editor. It lives inside the `spinal` binary (paths
//! `std/...`), which an editor cannot open; go to definition into it answers a real file: the
//! whole library written once, read-only, under the user's cache folder, in a subfolder named
//! by the version and a hash of its contents (so two versions never share files and a stale
//! copy is never reused).

use std::path::{Path, PathBuf};

use crate::std_lib;

/// The cache folder: `$XDG_CACHE_HOME`, else `~/.cache`, else the temporary folder.
fn cache_root() -> PathBuf {
    if let Some(x) = std::env::var_os("XDG_CACHE_HOME").filter(|x| !x.is_empty()) {
        return PathBuf::from(x);
    }
    if let Some(h) = std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        return PathBuf::from(h).join(".cache");
    }
    std::env::temp_dir()
}

/// FNV-1a over every file's path and contents.
fn library_hash() -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (p, bytes) in std_lib::FILES {
        for b in p.bytes().chain([0]).chain(bytes.iter().copied()) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The folder that holds the library's files (written if it is not there yet).
fn materialised() -> std::io::Result<PathBuf> {
    let dir = cache_root().join("spinal").join(format!(
        "std-{}-{:016x}",
        env!("CARGO_PKG_VERSION"),
        library_hash()
    ));
    for (rel, bytes) in std_lib::FILES {
        let path = dir.join(rel);
        if std::fs::read(&path).is_ok_and(|b| b == *bytes) {
            continue;
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        // Replace a read-only stale copy: write beside it, then rename over it.
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, bytes)?;
        let mut perm = std::fs::metadata(&tmp)?.permissions();
        perm.set_readonly(true);
        std::fs::set_permissions(&tmp, perm)?;
        std::fs::rename(&tmp, &path)?;
    }
    Ok(dir)
}

/// The file on disk an editor opens for `path`: a standard-library path's copy in the cache,
/// any other path as it is (also when the cache cannot be written).
pub(super) fn on_disk(path: &Path) -> PathBuf {
    let Some(rel) = std_lib::under_std(path) else {
        return path.to_path_buf();
    };
    match materialised() {
        Ok(dir) => dir.join(rel),
        Err(_) => path.to_path_buf(),
    }
}
