//! [`LimitedRead`]: a reader that refuses input past a number of bytes, of lines, or of bytes
//! in one line, so that a text loader holds bounded memory and returns in bounded time whatever
//! the file is (a huge file, one endless line, `/dev/zero`, a FIFO that never ends).

use std::io::{self, Read};

/// The caps of a [`LimitedRead`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Most bytes read in all.
    pub max_bytes: u64,
    /// Most lines (newline characters, plus a last unterminated line).
    pub max_lines: u64,
    /// Most bytes in one line, the newline excluded.
    pub max_line_bytes: u64,
}

/// Wraps a reader and fails with [`io::ErrorKind::InvalidData`], naming the cap, as soon as
/// the input passes one of its [`ReadLimits`]. The bytes up to the cap are passed on unchanged.
#[derive(Debug)]
pub struct LimitedRead<R> {
    inner: R,
    limits: ReadLimits,
    bytes: u64,
    lines: u64,
    line_bytes: u64,
}

impl<R: Read> LimitedRead<R> {
    /// `inner`, capped by `limits`.
    pub fn new(inner: R, limits: ReadLimits) -> LimitedRead<R> {
        LimitedRead {
            inner,
            limits,
            bytes: 0,
            lines: 0,
            line_bytes: 0,
        }
    }
}

fn refuse(what: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, what)
}

impl<R: Read> Read for LimitedRead<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        // Never read more than one byte past the byte cap, so that a huge input is not read.
        let room = (self.limits.max_bytes - self.bytes.min(self.limits.max_bytes)) + 1;
        let take = buf.len().min(usize::try_from(room).unwrap_or(usize::MAX));
        let n = self.inner.read(&mut buf[..take])?;
        self.bytes += n as u64;
        if self.bytes > self.limits.max_bytes {
            return Err(refuse(format!(
                "the file is longer than {} bytes",
                self.limits.max_bytes
            )));
        }
        for &b in &buf[..n] {
            if b == b'\n' {
                self.lines += 1;
                self.line_bytes = 0;
                if self.lines > self.limits.max_lines {
                    return Err(refuse(format!(
                        "the file has more than {} lines",
                        self.limits.max_lines
                    )));
                }
            } else {
                self.line_bytes += 1;
                if self.line_bytes > self.limits.max_line_bytes {
                    return Err(refuse(format!(
                        "line {} is longer than {} bytes",
                        self.lines + 1,
                        self.limits.max_line_bytes
                    )));
                }
            }
        }
        // An unterminated last line counts too.
        if n == 0 && self.line_bytes > 0 && self.lines + 1 > self.limits.max_lines {
            return Err(refuse(format!(
                "the file has more than {} lines",
                self.limits.max_lines
            )));
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(input: &[u8], limits: ReadLimits) -> io::Result<Vec<u8>> {
        let mut out = Vec::new();
        LimitedRead::new(input, limits).read_to_end(&mut out)?;
        Ok(out)
    }

    const LIMITS: ReadLimits = ReadLimits {
        max_bytes: 20,
        max_lines: 3,
        max_line_bytes: 5,
    };

    #[test]
    fn passes_input_within_the_caps_unchanged() {
        assert_eq!(
            read_all(b"ab\ncde\nfghij", LIMITS).unwrap(),
            b"ab\ncde\nfghij"
        );
        assert_eq!(read_all(b"", LIMITS).unwrap(), b"");
        assert_eq!(read_all(b"\n\n\n", LIMITS).unwrap(), b"\n\n\n");
    }

    #[test]
    fn refuses_each_cap_one_past_it() {
        let e = read_all(b"abcdef\n", LIMITS).unwrap_err();
        assert!(e.to_string().contains("line 1 is longer than 5"), "{e}");
        let e = read_all(b"a\nb\nc\nd", LIMITS).unwrap_err();
        assert!(e.to_string().contains("more than 3 lines"), "{e}");
        let e = read_all(b"a\n\n\n\n", LIMITS).unwrap_err();
        assert!(e.to_string().contains("more than 3 lines"), "{e}");
        let big = ReadLimits {
            max_lines: 100,
            ..LIMITS
        };
        let e = read_all(b"abc\nabc\nabc\nabc\nabc\nabc\n", big).unwrap_err();
        assert!(e.to_string().contains("longer than 20 bytes"), "{e}");
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
    }

    #[test]
    fn an_endless_input_stops_at_the_cap() {
        let mut zeros = LimitedRead::new(io::repeat(0), LIMITS);
        let mut sink = Vec::new();
        assert!(zeros.read_to_end(&mut sink).is_err());
        assert!(sink.len() <= 6, "read {} bytes", sink.len());
    }
}
