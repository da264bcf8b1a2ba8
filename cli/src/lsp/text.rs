//! Positions and names in document text: LSP positions (UTF-16 columns) and byte offsets,
//! file URIs, the identifier under the cursor and whole-word occurrences.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use spinal_grammar::Span;

/// `file:///a/b%20c.circuit` -> `/a/b c.circuit`.
pub(super) fn uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file://")?;
    let mut out = Vec::new();
    let b = rest.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

pub(super) fn path_to_uri(p: &Path) -> String {
    let mut s = String::from("file://");
    for c in p.to_string_lossy().chars() {
        match c {
            ' ' => s.push_str("%20"),
            '%' => s.push_str("%25"),
            c => s.push(c),
        }
    }
    s
}

/// LSP position (line, UTF-16 column) of a byte offset.
pub(super) fn position(text: &str, offset: usize) -> Value {
    let offset = text.floor_char_boundary(offset.min(text.len()));
    let before = &text[..offset];
    let line = before.bytes().filter(|&b| b == b'\n').count();
    let start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let character: usize = before[start..].chars().map(char::len_utf16).sum();
    json!({ "line": line, "character": character })
}

pub(super) fn range(text: &str, span: Span) -> Value {
    json!({ "start": position(text, span.start as usize), "end": position(text, span.end as usize) })
}

/// The byte offset of an LSP position.
pub(super) fn offset_of(text: &str, line: u64, character: u64) -> usize {
    let mut off = 0;
    for (n, l) in text.split_inclusive('\n').enumerate() {
        if n as u64 == line {
            let mut units = 0u64;
            for (i, c) in l.char_indices() {
                if units >= character {
                    return off + i;
                }
                units += c.len_utf16() as u64;
            }
            return off + l.trim_end_matches('\n').len();
        }
        off += l.len();
    }
    text.len()
}

/// The identifier around a byte offset.
pub(super) fn word_at(text: &str, offset: usize) -> Option<String> {
    let is_id = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let offset = text.floor_char_boundary(offset.min(text.len()));
    // The byte after the last non-identifier character (which may be several bytes long).
    let start = text[..offset]
        .char_indices()
        .rev()
        .find(|&(_, c)| !is_id(c))
        .map(|(i, c)| i + c.len_utf8())
        .unwrap_or(0);
    let end = text[offset..]
        .find(|c: char| !is_id(c))
        .map(|i| offset + i)
        .unwrap_or(text.len());
    (start < end).then(|| text[start..end].to_string())
}

/// Byte ranges of `word` as a whole identifier, skipping comments and strings.
pub(super) fn word_occurrences(text: &str, word: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let is_id = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            i = text[i..].find('\n').map(|k| i + k).unwrap_or(b.len());
        } else if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            i = text[i + 2..]
                .find("*/")
                .map(|k| i + k + 4)
                .unwrap_or(b.len());
        } else if b[i] == b'"' {
            i = text[i + 1..]
                .find('"')
                .map(|k| i + k + 2)
                .unwrap_or(b.len());
        } else if is_id(b[i]) {
            let start = i;
            while i < b.len() && is_id(b[i]) {
                i += 1;
            }
            if &text[start..i] == word {
                out.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    out
}
