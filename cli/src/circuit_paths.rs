//! The `.circuit` files a command's path arguments name (`spinal check`, `test`, `fmt`): a file
//! as given, a folder recursively (entries sorted, so the order does not depend on the file
//! system), each file once.

use std::path::{Path, PathBuf};

/// Every file of `paths`: files as given (a missing one is the command's to report), folders
/// expanded to the `.circuit` files under them. Fails on a folder that cannot be read.
pub fn circuit_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    for p in paths {
        under(p, &mut out).map_err(|e| format!("cannot read the folder `{}`: {e}", p.display()))?;
    }
    let mut seen = std::collections::BTreeSet::new();
    out.retain(|p| seen.insert(p.clone()));
    Ok(out)
}

fn under(p: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    if !p.is_dir() {
        out.push(p.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(p)?
        .flatten()
        .map(|e| e.path())
        .map(|q| match q.strip_prefix("./") {
            Ok(rest) if p == Path::new(".") => rest.to_path_buf(),
            _ => q,
        })
        .collect();
    entries.sort();
    for e in entries {
        if e.is_dir() || e.extension().is_some_and(|x| x == "circuit") {
            under(&e, out)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_expand_sorted_and_files_stay_as_given() {
        let dir = std::env::temp_dir().join(format!("spinal-paths-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("b/c")).unwrap();
        for f in ["b/z.circuit", "b/a.circuit", "b/c/m.circuit", "b/notes.txt"] {
            std::fs::write(dir.join(f), "").unwrap();
        }
        let missing = dir.join("missing.circuit");
        let got =
            circuit_files(&[dir.join("b"), missing.clone(), dir.join("b/a.circuit")]).unwrap();
        let rel: Vec<String> = got
            .iter()
            .map(|p| p.strip_prefix(&dir).unwrap_or(p).display().to_string())
            .collect();
        assert_eq!(
            rel,
            [
                "b/a.circuit",
                "b/c/m.circuit",
                "b/z.circuit",
                "missing.circuit"
            ]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
