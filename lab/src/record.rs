//! The per-tick record of `spinal drive` and `spinal sim` (`--record FILE`): one line per tick
//! through a [`Record`], which keeps the first write or flush error instead of dropping it. A
//! failing record never stops a run (the robot still reaches its safe stop); the command reports
//! the error after the run and exits non-zero. Lines are flushed about once a second of wall
//! time, so a killed process leaves at most the last second out; the end of the run flushes, and
//! the command then syncs the file to disk.

use std::io::Write;
use std::time::{Duration, Instant};

/// Longest a written line waits in the buffer before it is flushed.
pub const FLUSH_EVERY: Duration = Duration::from_secs(1);

pub struct Record<'a> {
    out: &'a mut dyn Write,
    /// The first error, and the line (0: the header) it happened on.
    error: Option<(u64, std::io::Error)>,
    lines: u64,
    last_flush: Instant,
}

impl<'a> Record<'a> {
    pub fn new(out: &'a mut dyn Write) -> Record<'a> {
        Record {
            out,
            error: None,
            lines: 0,
            last_flush: Instant::now(),
        }
    }

    /// Writes `text` and a newline; after an error, nothing more is written.
    pub fn line(&mut self, text: &str) {
        if self.error.is_none() {
            let r = self
                .out
                .write_all(text.as_bytes())
                .and_then(|()| self.out.write_all(b"\n"));
            if let Err(e) = r {
                self.error = Some((self.lines, e));
            } else if self.last_flush.elapsed() >= FLUSH_EVERY {
                self.flush();
            }
        }
        self.lines += 1;
    }

    fn flush(&mut self) {
        if self.error.is_none()
            && let Err(e) = self.out.flush()
        {
            self.error = Some((self.lines, e));
        }
        self.last_flush = Instant::now();
    }

    /// Flushes; `Err` says what was lost: the first error and where it happened.
    pub fn finish(mut self) -> Result<u64, String> {
        self.flush();
        match self.error {
            None => Ok(self.lines),
            Some((0, e)) => Err(format!("writing its header failed: {e}; it is empty")),
            Some((at, e)) => Err(format!(
                "writing failed at line {} of {}: {e}; it holds at most the lines before it",
                at + 1,
                self.lines
            )),
        }
    }
}

/// Ends a record file whose [`Record`] `finished` as given: syncs it to disk. `Err` names the
/// file and what was lost; a device that cannot sync (`/dev/null`, a pipe) is not an error.
pub fn close_file(
    finished: Result<u64, String>,
    file: &std::io::BufWriter<std::fs::File>,
    path: &std::path::Path,
) -> Result<(), String> {
    let incomplete = |why: String| format!("the record `{}` is incomplete: {why}", path.display());
    finished.map_err(incomplete)?;
    match file.get_ref().sync_data() {
        Err(e) if e.kind() != std::io::ErrorKind::InvalidInput => {
            Err(incomplete(format!("syncing it to disk failed: {e}")))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Accepts `room` bytes, then fails every write and flush like a full disk.
    struct Full {
        room: usize,
    }
    impl Write for Full {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            if self.room == 0 {
                return Err(std::io::Error::other("no space left"));
            }
            let n = b.len().min(self.room);
            self.room -= n;
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_first_error_is_kept_and_named() {
        let mut full = Full { room: 10 };
        let mut r = Record::new(&mut full);
        r.line("t,x");
        r.line("0.1,2");
        r.line("0.2,3");
        r.line("0.3,4");
        let e = r.finish().unwrap_err();
        assert_eq!(
            e,
            "writing failed at line 3 of 4: no space left; it holds at most the lines before it"
        );
        let mut none = Full { room: 0 };
        let mut r = Record::new(&mut none);
        r.line("t,x");
        assert!(r.finish().unwrap_err().contains("header"));
        let mut ok = Vec::new();
        let mut r = Record::new(&mut ok);
        r.line("a");
        assert_eq!(r.finish(), Ok(1));
        assert_eq!(ok, b"a\n");
    }
}
