//! Source files of one compilation and how they are found. The library does no IO itself: the
//! CLI passes a file-system [`Loader`] (`spinal_cli::FsLoader`), tests and tools may pass a
//! [`MemLoader`].

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use spinal_grammar::{SourceId, Span};

#[derive(Clone, Debug)]
pub struct SourceFile {
    /// The path as the user (or the importing file) wrote it, normalised lexically.
    pub path: PathBuf,
    pub text: String,
}

/// Every file read by one compilation; `SourceId` indexes `files`.
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    pub files: Vec<SourceFile>,
}

impl SourceMap {
    pub fn add(&mut self, path: PathBuf, text: String) -> SourceId {
        self.files.push(SourceFile { path, text });
        (self.files.len() - 1) as SourceId
    }
    pub fn get(&self, id: SourceId) -> Option<&SourceFile> {
        self.files.get(id as usize)
    }
    pub fn find(&self, path: &Path) -> Option<SourceId> {
        self.files
            .iter()
            .position(|f| f.path == path)
            .map(|i| i as SourceId)
    }
    /// `file:line:col` of a span.
    pub fn location(&self, span: Span) -> String {
        match self.get(span.source) {
            Some(f) => {
                let (l, c) = span.line_col(&f.text);
                format!("{}:{l}:{c}", f.path.display())
            }
            None => "<unknown>".to_string(),
        }
    }
}

/// Finds and reads files for imports and `load(...)` parameter files.
/// Largest file a loader reads, source or `load("…")` data: the parser's own limit
/// ([`spinal_grammar::MAX_SOURCE_BYTES`], 4 MiB). A loader reports a larger file as an error
/// of kind `std::io::ErrorKind::FileTooLarge` (`E0103`) without reading it whole.
pub const MAX_FILE_BYTES: usize = spinal_grammar::MAX_SOURCE_BYTES;

pub trait Loader {
    fn load(&mut self, path: &Path) -> std::io::Result<Vec<u8>>;
    /// Where `import "target"` written in the file at `from` points. The default takes the path
    /// relative to the importing file; a loader may add a standard library and a search path
    /// (the CLI's does: `std/...` and `SPINAL_PATH`).
    fn resolve_import(&mut self, from: &Path, target: &str) -> PathBuf {
        relative_to(from, target)
    }
}

/// Serves files from memory (tests, embedding).
#[derive(Default)]
pub struct MemLoader {
    pub files: HashMap<PathBuf, Vec<u8>>,
}

impl MemLoader {
    pub fn with(mut self, path: &str, text: &str) -> MemLoader {
        self.files
            .insert(normalize(Path::new(path)), text.as_bytes().to_vec());
        self
    }
}

impl Loader for MemLoader {
    fn load(&mut self, path: &Path) -> std::io::Result<Vec<u8>> {
        self.files
            .get(&normalize(path))
            .cloned()
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "not found"))
    }
}

/// Removes `.` and resolves `..` lexically (no file-system access, no absolute paths introduced).
pub fn normalize(p: &Path) -> PathBuf {
    let mut out: Vec<Component<'_>> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                _ => out.push(c),
            },
            _ => out.push(c),
        }
    }
    out.iter().collect()
}

/// The path of `target` written inside the file at `from`.
pub fn relative_to(from: &Path, target: &str) -> PathBuf {
    let base = from.parent().unwrap_or(Path::new(""));
    normalize(&base.join(target))
}
