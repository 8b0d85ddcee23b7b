//! The byte streams a NanoVDB file is read from: counted, so that errors name offsets, and
//! passed over where a brick does not need the bytes (sought past in a file, read and dropped
//! from a stream).

use std::io::Read;

/// A stream whose bytes can be passed over unused: sought past in a file, read and dropped
/// from a stream.
pub(super) trait Pass: Read {
    /// Passes over up to `len` bytes; returns how many there were.
    fn pass(&mut self, len: u64) -> std::io::Result<u64>;
}

/// A file passes by seeking; a seek past the end succeeds, so `parse` first checks the grid
/// buffer against the file's length.
impl Pass for std::io::BufReader<std::fs::File> {
    fn pass(&mut self, len: u64) -> std::io::Result<u64> {
        let by = i64::try_from(len).map_err(|_| std::io::ErrorKind::InvalidInput)?;
        self.seek_relative(by)?;
        Ok(len)
    }
}

/// A stream passed over by reading: a socket, bytes in memory, an inflating ZIP buffer.
pub(super) struct Streamed<R>(pub(super) R);

impl<R: Read> Read for Streamed<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(buf)
    }
}

impl<R: Read> Pass for Streamed<R> {
    fn pass(&mut self, len: u64) -> std::io::Result<u64> {
        std::io::copy(&mut self.0.by_ref().take(len), &mut std::io::sink())
    }
}

impl<P: Pass + ?Sized> Pass for &mut P {
    fn pass(&mut self, len: u64) -> std::io::Result<u64> {
        (**self).pass(len)
    }
}

impl<P: Pass> Pass for std::io::Take<P> {
    fn pass(&mut self, len: u64) -> std::io::Result<u64> {
        let limit = self.limit();
        let passed = self.get_mut().pass(len.min(limit))?;
        self.set_limit(self.limit() - passed);
        Ok(passed)
    }
}

impl<P: Pass> Pass for Counted<P> {
    fn pass(&mut self, len: u64) -> std::io::Result<u64> {
        let passed = self.inner.pass(len)?;
        self.at += passed;
        Ok(passed)
    }
}

/// A stream that counts the bytes read from it, so that errors can name offsets.
pub(super) struct Counted<R> {
    inner: R,
    /// The bytes read or passed so far.
    pub(super) at: u64,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.at += n as u64;
        Ok(n)
    }
}

impl<P: Pass> Counted<P> {
    /// Passes over the next `len` bytes of the `what`.
    pub(super) fn skip(&mut self, len: u64, what: &str) -> std::result::Result<(), String> {
        let start = self.at;
        let passed = self
            .pass(len)
            .map_err(|e| format!("the {what} does not read at byte {}: {e}", self.at))?;
        if passed < len {
            return Err(format!(
                "truncated: the {what} ends at byte {}, within the {len} bytes from byte {start}",
                self.at
            ));
        }
        Ok(())
    }
}

impl<R: Read> Counted<R> {
    pub(super) fn new(inner: R) -> Self {
        Counted { inner, at: 0 }
    }

    /// The next `len` bytes of the `what`; the buffer grows with the bytes that arrive, so a
    /// length claimed by a few bytes of header allocates no more than the stream holds.
    pub(super) fn read_part(
        &mut self,
        len: u64,
        what: &str,
    ) -> std::result::Result<Vec<u8>, String> {
        let start = self.at;
        let mut out = Vec::new();
        self.by_ref()
            .take(len)
            .read_to_end(&mut out)
            .map_err(|e| format!("the {what} does not read at byte {}: {e}", self.at))?;
        if (out.len() as u64) < len {
            return Err(format!(
                "truncated: the {what} ends at byte {}, within the {len} bytes from byte {start}",
                self.at
            ));
        }
        Ok(out)
    }
}
