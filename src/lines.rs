//! Untrusted text read line by line with a bound on each line, so that an input with no line
//! end (`/dev/zero`, a binary file given by mistake) is an error after a few kilobytes instead
//! of an allocation as large as the input: `BufRead::lines` once aborted `glove estimate
//! /dev/zero` with an out-of-memory.

use std::io::{self, BufRead, Read};
use std::path::Path;

/// Largest TOML file read whole (a scene, a scenario, a robot config): 16 MiB holds a
/// scenario at its waypoint limit; anything larger is not a settings file.
pub const MAX_TOML_BYTES: u64 = 16 * 1024 * 1024;

/// Reads a text file of at most `max` bytes; a larger one is an `InvalidData` error naming
/// the limit, raised before anything is read (a 2 GB file given by mistake, `/dev/zero`).
pub fn read_text(path: &Path, max: u64) -> io::Result<String> {
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(max + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > max {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("larger than the limit of {max} bytes for this kind of file"),
        ));
    }
    Ok(text)
}

/// The lines of `reader`, each at most `max` bytes without its line end (`\n` or `\r\n`).
/// A UTF-8 byte-order mark at the very start is dropped (editors on Windows write one; it
/// once turned a valid header into "no header line"). A longer line, or one that is not
/// UTF-8, is an `InvalidData` error that says so, and ends the iteration.
pub fn bounded_lines<R: BufRead>(reader: R, max: usize) -> BoundedLines<R> {
    BoundedLines {
        reader,
        max,
        first: true,
        done: false,
    }
}

/// Iterator returned by [`bounded_lines`].
pub struct BoundedLines<R> {
    reader: R,
    max: usize,
    first: bool,
    done: bool,
}

impl<R: BufRead> Iterator for BoundedLines<R> {
    type Item = io::Result<String>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let mut buf = Vec::new();
        // Room for the line, its `\r\n`, and a byte-order mark on the first line.
        let limit = self.max as u64 + 2 + if self.first { 3 } else { 0 };
        let read = (&mut self.reader).take(limit).read_until(b'\n', &mut buf);
        let result = match read {
            Ok(0) => return None,
            Ok(_) => self.line(buf),
            Err(e) => Err(e),
        };
        self.done = result.is_err();
        Some(result)
    }
}

impl<R> BoundedLines<R> {
    fn line(&mut self, mut buf: Vec<u8>) -> io::Result<String> {
        let ended = buf.ends_with(b"\n");
        if ended {
            buf.pop();
            if buf.ends_with(b"\r") {
                buf.pop();
            }
        }
        if std::mem::take(&mut self.first) && buf.starts_with("\u{feff}".as_bytes()) {
            buf.drain(..3);
        }
        if buf.len() > self.max {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!("a line longer than the limit of {} bytes", self.max),
            ));
        }
        String::from_utf8(buf)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("not UTF-8 text: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(text: &[u8], max: usize) -> Vec<Result<String, String>> {
        bounded_lines(text, max)
            .map(|l| l.map_err(|e| e.to_string()))
            .collect()
    }

    #[test]
    fn lines_end_at_lf_or_crlf_and_a_bom_is_dropped() {
        let ok = |s: &str| Ok(s.to_string());
        assert_eq!(
            lines("\u{feff}a,b\r\nc\n\nd".as_bytes(), 8),
            [ok("a,b"), ok("c"), ok(""), ok("d")]
        );
        // Only a leading mark is dropped.
        assert_eq!(lines("x\n\u{feff}y".as_bytes(), 8)[1], ok("\u{feff}y"));
    }

    #[test]
    fn an_endless_line_is_an_error_after_the_limit_not_an_allocation() {
        let zeros = io::BufReader::new(io::repeat(0));
        let out: Vec<_> = bounded_lines(zeros, 4096).collect();
        assert_eq!(out.len(), 1);
        let e = out[0].as_ref().unwrap_err();
        assert!(e.to_string().contains("4096"), "{e}");
        assert!(lines(b"12345678\n123456789\n", 8)[1].as_ref().is_err());
        assert!(
            lines(b"\xff\xfe\n", 8)[0]
                .as_ref()
                .unwrap_err()
                .contains("UTF-8")
        );
    }
}
