//! JSON-RPC framing over a byte stream (`Content-Length: N` headers, a blank line, N bytes), read
//! so that no input ends the server: a frame that is not a message is reported to the caller as
//! [`Frame::Bad`] (answered with a JSON-RPC error, then the server goes on), and a body longer
//! than [`MAX_FRAME_BYTES`] is skipped in fixed-size chunks instead of allocated.

use std::io::{BufRead, Read};

use lsp_server::Message;

/// Largest message body read into memory (a circuit source is at most 4 MiB).
pub const MAX_FRAME_BYTES: usize = 64 << 20;
/// Longest header line kept; a longer one is a bad header.
const MAX_HEADER_LINE: usize = 1024;

/// One frame of the stream.
pub enum Frame {
    Message(Message),
    /// Not a message: the JSON-RPC error code (`-32700` parse error, `-32600` invalid request)
    /// and why.
    Bad(i32, String),
}

pub const PARSE_ERROR: i32 = -32700;
pub const INVALID_REQUEST: i32 = -32600;

/// Reads the next frame; `Ok(None)` at the end of the input. Errors are the stream's own.
pub fn read(input: &mut dyn BufRead) -> std::io::Result<Option<Frame>> {
    let mut length: Option<Result<usize, String>> = None;
    let mut saw_header = false;
    loop {
        let Some(line) = read_line(input)? else {
            return Ok(if saw_header {
                Some(Frame::Bad(
                    INVALID_REQUEST,
                    "the input ended inside a header".into(),
                ))
            } else {
                None
            });
        };
        let line = match line {
            Ok(l) => l,
            Err(why) => {
                saw_header = true;
                length = Some(Err(why));
                continue;
            }
        };
        if line.is_empty() {
            if !saw_header {
                continue; // blank lines between frames
            }
            break;
        }
        saw_header = true;
        if let Some((name, value)) = line.split_once(':')
            && name.trim().eq_ignore_ascii_case("content-length")
        {
            length = Some(
                value
                    .trim()
                    .parse::<u64>()
                    .map_err(|_| format!("`Content-Length: {}` is not a length", value.trim()))
                    .map(|n| usize::try_from(n).unwrap_or(usize::MAX)),
            );
        }
    }
    let n = match length {
        None => {
            return Ok(Some(Frame::Bad(
                INVALID_REQUEST,
                "a header without `Content-Length`".into(),
            )));
        }
        Some(Err(why)) => return Ok(Some(Frame::Bad(INVALID_REQUEST, why))),
        Some(Ok(n)) => n,
    };
    if n > MAX_FRAME_BYTES {
        let skipped = std::io::copy(&mut input.take(n as u64), &mut std::io::sink())?;
        return Ok(Some(Frame::Bad(
            INVALID_REQUEST,
            format!(
                "a message of {n} bytes is longer than the {} MiB limit ({skipped} bytes skipped)",
                MAX_FRAME_BYTES >> 20
            ),
        )));
    }
    let mut body = Vec::with_capacity(n.min(1 << 20));
    input.take(n as u64).read_to_end(&mut body)?;
    if body.len() < n {
        return Ok(Some(Frame::Bad(
            INVALID_REQUEST,
            format!(
                "the input ended {} bytes into a {n}-byte message",
                body.len()
            ),
        )));
    }
    let value: serde_json::Value = match serde_json::from_slice(&body) {
        Ok(v) => v,
        Err(e) => return Ok(Some(Frame::Bad(PARSE_ERROR, format!("not JSON: {e}")))),
    };
    Ok(Some(match serde_json::from_value::<Message>(value) {
        Ok(m) => Frame::Message(m),
        Err(e) => Frame::Bad(INVALID_REQUEST, format!("not a JSON-RPC message: {e}")),
    }))
}

/// One header line without its `\r\n`; `Err` for a line too long or not text (its rest is
/// skipped); `None` at the end of the input.
fn read_line(input: &mut dyn BufRead) -> std::io::Result<Option<Result<String, String>>> {
    let mut line = Vec::new();
    let n = input
        .take(MAX_HEADER_LINE as u64 + 1)
        .read_until(b'\n', &mut line)?;
    if n == 0 {
        return Ok(None);
    }
    if line.last() != Some(&b'\n') && line.len() > MAX_HEADER_LINE {
        let mut rest = Vec::new();
        loop {
            rest.clear();
            let k = input.take(64 * 1024).read_until(b'\n', &mut rest)?;
            if k == 0 || rest.last() == Some(&b'\n') {
                break;
            }
        }
        return Ok(Some(Err(format!(
            "a header line longer than {MAX_HEADER_LINE} bytes"
        ))));
    }
    while matches!(line.last(), Some(b'\n' | b'\r')) {
        line.pop();
    }
    Ok(Some(String::from_utf8(line).map_err(|_| {
        "a header line that is not UTF-8".to_string()
    })))
}

/// The JSON-RPC error answer to a frame that was not a message (its id is unknown: `null`).
pub fn error_reply(code: i32, message: &str) -> Vec<u8> {
    let body = serde_json::json!({
        "jsonrpc": "2.0",
        "id": null,
        "error": { "code": code, "message": message },
    })
    .to_string();
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}
