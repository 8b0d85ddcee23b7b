//! Streaming base64 decoding of the character data of a VTK XML file.
//!
//! VTK encodes the header of a compressed array and its blocks as separate base64 runs, each
//! padded on its own, one after the other without a separator. Each 4-character quantum is
//! therefore decoded on its own: a padded quantum gives its 1 or 2 bytes and decoding goes on,
//! so one continuous run and several padded runs decode alike. Whitespace is passed over; the
//! data end at `<` (the closing tag) or the end of the stream.

use std::io::{BufRead, Read};

/// A [`Read`] of the bytes that the base64 characters of `inner` encode.
pub(crate) struct Base64Reader<R> {
    inner: R,
    /// Characters consumed so far, for the byte offset in errors.
    consumed: u64,
    out: [u8; 3],
    out_len: usize,
    out_pos: usize,
    done: bool,
}

impl<R: BufRead> Base64Reader<R> {
    pub(crate) fn new(inner: R) -> Self {
        Base64Reader {
            inner,
            consumed: 0,
            out: [0; 3],
            out_len: 0,
            out_pos: 0,
            done: false,
        }
    }

    /// Decodes the next quantum into `out`; false at the end of the data.
    fn next_quantum(&mut self) -> std::io::Result<bool> {
        let mut quantum = [0u8; 4];
        let mut n = 0;
        while n < 4 {
            let buf = self.inner.fill_buf()?;
            let Some(&c) = buf.first() else {
                break;
            };
            if c == b'<' {
                break;
            }
            self.inner.consume(1);
            self.consumed += 1;
            if c.is_ascii_whitespace() {
                continue;
            }
            quantum[n] = c;
            n += 1;
        }
        match n {
            0 => return Ok(false),
            4 => {}
            _ => {
                return Err(invalid(
                    self.consumed,
                    "the base64 data end inside a quantum",
                ));
            }
        }
        let mut bits = 0u32;
        let mut padding = 0;
        for (i, &c) in quantum.iter().enumerate() {
            let v = match c {
                b'A'..=b'Z' => c - b'A',
                b'a'..=b'z' => c - b'a' + 26,
                b'0'..=b'9' => c - b'0' + 52,
                b'+' => 62,
                b'/' => 63,
                b'=' if i >= 2 => {
                    padding += 1;
                    0
                }
                _ => return Err(invalid(self.consumed, "a character that is not base64")),
            };
            if padding > 0 && c != b'=' {
                return Err(invalid(self.consumed, "base64 data after padding"));
            }
            bits = bits << 6 | u32::from(v);
        }
        self.out = [(bits >> 16) as u8, (bits >> 8) as u8, bits as u8];
        self.out_len = 3 - padding;
        self.out_pos = 0;
        Ok(true)
    }
}

fn invalid(at: u64, what: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("{what} (character {at} of the data)"),
    )
}

impl<R: BufRead> Read for Base64Reader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut written = 0;
        while written < buf.len() {
            if self.out_pos == self.out_len {
                if self.done || !self.next_quantum()? {
                    self.done = true;
                    break;
                }
                continue;
            }
            let n = (self.out_len - self.out_pos).min(buf.len() - written);
            buf[written..written + n].copy_from_slice(&self.out[self.out_pos..self.out_pos + n]);
            self.out_pos += n;
            written += n;
        }
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(s: &str) -> std::io::Result<Vec<u8>> {
        let mut out = Vec::new();
        Base64Reader::new(s.as_bytes()).read_to_end(&mut out)?;
        Ok(out)
    }

    #[test]
    fn padded_runs_decode_one_after_the_other() {
        assert_eq!(decode("aGVsbG8=").unwrap(), b"hello");
        // "hi" and "there" encoded separately, each padded, then a closing tag.
        assert_eq!(decode("aGk=\n  dGhlcmU=</DataArray>").unwrap(), b"hithere");
        assert_eq!(decode("  \n").unwrap(), b"");
        assert!(decode("aGk").is_err());
        assert!(decode("a*Gk").is_err());
        assert!(decode("a=Gk").is_err());
        assert!(decode("aG=k").is_err());
    }
}
