//! `spinal-grammar`: the `.circuit` language's syntax. Text goes in, an [`ast::File`] or one
//! [`Diagnostic`] comes out. This crate knows nothing of the IR, code generation or hardware, so a
//! formatter, highlighter or language server can use it alone.
//!
//! Architecture invariant: only the `parse` module names pest types.

pub mod ast;
pub mod diagnostic;
pub mod format;
mod parse;
pub mod span;

pub use diagnostic::{Code, Diagnostic, Label, Severity};
pub use parse::{MAX_BRACKET_DEPTH, MAX_EXPR_DEPTH, MAX_SOURCE_BYTES, RESERVED, depth_of, parse};
pub use span::{SourceId, Span, line_col};

/// Decodes raw file bytes as UTF-8, or explains where they stop being text.
pub fn decode(source: SourceId, bytes: &[u8]) -> Result<&str, Diagnostic> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s),
        Err(e) => {
            let at = e.valid_up_to();
            Err(Diagnostic::error(
                Code::NotUtf8,
                format!(
                    "the file is not UTF-8 text: invalid byte 0x{:02x} at offset {at}",
                    bytes[at]
                ),
                Span::new(source, at, at),
            )
            .with_hint("a .circuit file must be plain UTF-8 text"))
        }
    }
}
