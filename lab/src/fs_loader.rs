//! The file-system [`Loader`]: how the command line gives the compiler its sources and
//! parameter files. Imports resolve, in order: `std/...` to the built-in standard library
//! ([`crate::std_lib`]); otherwise the path relative to the importing file if it exists; then
//! the same path under each folder of the search path (`SPINAL_PATH`, `:`-separated); else the
//! relative path (whose absence the compiler reports).

use std::path::{Path, PathBuf};

use spinal_compiler::sources::{Loader, relative_to};

use crate::std_lib;

/// Reads from the file system; relative paths are taken from `base` when it is set.
#[derive(Default)]
pub struct FsLoader {
    pub base: Option<PathBuf>,
    /// Folders searched for imports not found beside the importing file.
    pub search: Vec<PathBuf>,
}

impl FsLoader {
    pub fn rooted(base: impl Into<PathBuf>) -> FsLoader {
        FsLoader {
            base: Some(base.into()),
            search: Vec::new(),
        }
    }

    /// Relative paths from the working directory; the search path from `SPINAL_PATH`.
    pub fn from_env() -> FsLoader {
        let search = std::env::var_os("SPINAL_PATH")
            .map(|v| {
                std::env::split_paths(&v)
                    .filter(|p| !p.as_os_str().is_empty())
                    .collect()
            })
            .unwrap_or_default();
        FsLoader { base: None, search }
    }

    fn full(&self, path: &Path) -> PathBuf {
        match &self.base {
            Some(b) if path.is_relative() => b.join(path),
            _ => path.to_path_buf(),
        }
    }

    fn is_file(&self, path: &Path) -> bool {
        self.full(path).is_file()
    }
}

/// Reads `path` if it is a regular file of at most `max` bytes. A directory, device, FIFO or
/// socket is refused before it is opened (so `/dev/stdin` never swallows a stream and
/// `/dev/zero` is never read without end), and a file that grows past `max` while it is read is
/// refused with `ErrorKind::FileTooLarge` after reading at most `max + 1` bytes.
pub fn read_regular_file(path: &Path, max: usize) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind, Read};
    let kind_of = |m: &std::fs::Metadata| -> Option<&'static str> {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        if t.is_file() {
            None
        } else if t.is_dir() {
            Some("a directory")
        } else if t.is_fifo() {
            Some("a FIFO (named pipe)")
        } else if t.is_socket() {
            Some("a socket")
        } else if t.is_char_device() || t.is_block_device() {
            Some("a device")
        } else {
            Some("not a regular file")
        }
    };
    let not_regular = |what: &str| {
        Error::new(
            ErrorKind::InvalidInput,
            format!("is {what}; only regular files are read"),
        )
    };
    let too_large = || {
        Error::new(
            ErrorKind::FileTooLarge,
            format!("larger than {} MiB", max >> 20),
        )
    };
    let meta = std::fs::metadata(path)?;
    if let Some(what) = kind_of(&meta) {
        return Err(not_regular(what));
    }
    if meta.len() > max as u64 {
        return Err(too_large());
    }
    let file = std::fs::File::open(path)?;
    // The path may have been replaced between the two looks; the open file is what is read.
    if let Some(what) = kind_of(&file.metadata()?) {
        return Err(not_regular(what));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max as u64 + 1).read_to_end(&mut bytes)?;
    if bytes.len() > max {
        return Err(too_large());
    }
    Ok(bytes)
}

impl Loader for FsLoader {
    fn load(&mut self, path: &Path) -> std::io::Result<Vec<u8>> {
        if std_lib::under_std(path).is_some() {
            return std_lib::file(path).map(<[u8]>::to_vec).ok_or_else(|| {
                let all: Vec<String> = std_lib::circuits().collect();
                let asked = path.to_string_lossy();
                let hint =
                    spinal_compiler::suggest::hint(&asked, "standard-library circuits", &all)
                        .unwrap_or_else(|| format!("it has: {}", all.join(", ")));
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!("not in the standard library; {hint}"),
                )
            });
        }
        read_regular_file(&self.full(path), spinal_compiler::sources::MAX_FILE_BYTES)
    }

    fn resolve_import(&mut self, from: &Path, target: &str) -> PathBuf {
        // A `std/` path never leaves the standard library: `std/../x` names a file that is not
        // in it (and so fails to load), not `x` on the disk.
        let in_std = |p: PathBuf| {
            if std_lib::under_std(&p).is_some() {
                p
            } else {
                PathBuf::from(format!("{target} (outside the standard library)"))
            }
        };
        if std_lib::under_std(Path::new(target)).is_some() {
            return in_std(std_lib::import_path(target));
        }
        let relative = relative_to(from, target);
        if std_lib::under_std(from).is_some() {
            return in_std(relative);
        }
        if self.is_file(&relative) {
            return relative;
        }
        for dir in &self.search {
            let candidate = spinal_compiler::sources::normalize(&dir.join(target));
            if self.is_file(&candidate) {
                return candidate;
            }
        }
        relative
    }
}
