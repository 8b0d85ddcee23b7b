//! The plumbing every header-and-data reader shares: regular files with their length, header
//! lines read with a bound, skips that stop at the end of the data, compressed payloads and
//! ascii voxel values streamed into the voxel array.

use super::raw::{Endian, read_voxels};
use super::window::{VoxelWindow, read_window_streaming};
use crate::error::{Error, Result};
use crate::volume::{Grid, VoxelData, VoxelType};
use std::io::{BufRead, Read};
use std::path::Path;

/// Opens `file` and returns it with its length. Only regular files: the length bounds every
/// skip and read, where a pipe or a device (`/dev/zero`) would never end.
pub(crate) fn open_regular_file(file: &Path) -> Result<(std::fs::File, u64)> {
    let opened = std::fs::File::open(file).map_err(|e| Error::io(file, e))?;
    let meta = opened.metadata().map_err(|e| Error::io(file, e))?;
    if !meta.is_file() {
        return Err(Error::data(
            file,
            "not a regular file (a folder, pipe or device)",
        ));
    }
    Ok((opened, meta.len()))
}

/// Reads one line (its `\n` included, if any) into `line`, refusing a line longer than `max`
/// bytes before it is read whole: data without newlines must not be read to its end as one
/// line. Returns the bytes read, 0 at the end of the stream.
pub(crate) fn read_line_bounded(
    path: &Path,
    reader: &mut dyn BufRead,
    line: &mut Vec<u8>,
    max: usize,
    what: &str,
) -> Result<usize> {
    line.clear();
    let n = reader
        .take(max as u64 + 1)
        .read_until(b'\n', line)
        .map_err(|e| Error::io(path, e))?;
    if n > max && !(n == max + 1 && line.ends_with(b"\n")) {
        return Err(Error::data(
            path,
            format!("{what} is longer than {}", size_name(max)),
        ));
    }
    Ok(n)
}

/// `1 MiB`, `64 KiB` or `100 bytes`.
fn size_name(bytes: usize) -> String {
    if bytes >= 1 << 20 && bytes.is_multiple_of(1 << 20) {
        format!("{} MiB", bytes >> 20)
    } else if bytes >= 1 << 10 && bytes.is_multiple_of(1 << 10) {
        format!("{} KiB", bytes >> 10)
    } else {
        format!("{bytes} bytes")
    }
}

/// Longest line a line skip passes over: the skipped lines are a header of another program,
/// and data without newlines must fail rather than be read to its end as one line.
const MAX_SKIPPED_LINE: usize = 1 << 20;

/// Passes over `lines` lines, then `bytes` bytes of `data`; running out of data first is an
/// error.
pub(crate) fn skip(path: &Path, data: &mut dyn BufRead, lines: usize, bytes: u64) -> Result<()> {
    let mut sink = Vec::new();
    for line in 0..lines {
        let what = format!("line skip: line {}", line + 1);
        if read_line_bounded(path, data, &mut sink, MAX_SKIPPED_LINE, &what)? == 0 {
            return Err(Error::data(path, "line skip runs past the end of the data"));
        }
    }
    let skipped = std::io::copy(&mut data.take(bytes), &mut std::io::sink())
        .map_err(|e| Error::io(path, e))?;
    if skipped < bytes {
        return Err(Error::data(path, "byte skip runs past the end of the data"));
    }
    Ok(())
}

/// How a binary payload is compressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Compression {
    /// Stored as is.
    None,
    /// A gzip stream (RFC 1952).
    Gzip,
    /// A zlib stream (RFC 1950).
    Zlib,
    /// zlib or gzip, told by the first bytes (MetaImage writers use both).
    Detect,
}

/// Reads `dims` voxels from `data`, decompressed as `compression` says. A decompressor's error
/// is the file's: "compressed data is corrupt", with the decoder's reason.
pub(crate) fn read_payload(
    path: &Path,
    data: &mut dyn BufRead,
    compression: Compression,
    dims: [usize; 3],
    voxel_type: VoxelType,
    endian: Endian,
) -> Result<VoxelData> {
    let compression = match compression {
        Compression::Detect => {
            let head = data.fill_buf().map_err(|e| Error::io(path, e))?;
            if head.starts_with(&[0x1f, 0x8b]) {
                Compression::Gzip
            } else {
                Compression::Zlib
            }
        }
        other => other,
    };
    let corrupt = |e: Error| match e {
        Error::Io { source, .. } => {
            Error::data(path, format!("compressed data is corrupt: {source}"))
        }
        other => other,
    };
    match compression {
        Compression::None => read_voxels(path, data, dims, voxel_type, endian),
        Compression::Gzip => read_voxels(
            path,
            &mut flate2::bufread::GzDecoder::new(data),
            dims,
            voxel_type,
            endian,
        )
        .map_err(corrupt),
        Compression::Zlib | Compression::Detect => read_voxels(
            path,
            &mut flate2::bufread::ZlibDecoder::new(data),
            dims,
            voxel_type,
            endian,
        )
        .map_err(corrupt),
    }
}

/// [`read_payload`] of the voxels in `window` of the grid of `dims`: the data decoded in
/// order, the voxels outside the window dropped, nothing read past its last row.
pub(crate) fn read_payload_window(
    path: &Path,
    data: &mut dyn BufRead,
    compression: Compression,
    dims: [usize; 3],
    window: VoxelWindow,
    voxel_type: VoxelType,
    endian: Endian,
) -> Result<VoxelData> {
    let corrupt = |e: Error| match e {
        Error::Io { source, .. } => {
            Error::data(path, format!("compressed data is corrupt: {source}"))
        }
        other => other,
    };
    let read = |reader: &mut dyn Read| {
        read_window_streaming(path, reader, dims, window, voxel_type, endian)
    };
    match compression {
        Compression::None => read(data),
        Compression::Gzip => read(&mut flate2::bufread::GzDecoder::new(data)).map_err(corrupt),
        Compression::Zlib => read(&mut flate2::bufread::ZlibDecoder::new(data)).map_err(corrupt),
        Compression::Detect => {
            let head = data.fill_buf().map_err(|e| Error::io(path, e))?;
            let compression = if head.starts_with(&[0x1f, 0x8b]) {
                Compression::Gzip
            } else {
                Compression::Zlib
            };
            read_payload_window(path, data, compression, dims, window, voxel_type, endian)
        }
    }
}

/// Longest number accepted in ascii data; longer runs of non-space bytes are not numbers.
const MAX_ASCII_TOKEN: usize = 64;

/// Reads `window` of a grid of `dims` whitespace-separated numbers from `data`, stopping
/// after the window's last: every number up to it is parsed (and checked), those outside the
/// window dropped, so memory holds the window only. Values are kept as f32: ascii data holds
/// no more precision than that in practice. Errors give the byte offset from the start of
/// the data.
pub(crate) fn read_ascii_window(
    path: &Path,
    dims: [usize; 3],
    window: VoxelWindow,
    data: &mut dyn BufRead,
) -> Result<VoxelData> {
    let count = dims.iter().product::<usize>();
    let mut kept = Kept::new(dims, window);
    if !window.is_whole(dims) {
        // The whole was checked against the budget by the caller; a window is checked here.
        let wanted = window.dims.map(|n| n as u64);
        let bytes = super::memory::checked_volume_bytes(path, wanted, VoxelType::F32)?;
        kept.values.reserve_exact(bytes / 4);
    }
    let needed = kept.needed();
    let mut parsed = 0usize;
    let mut token = Vec::with_capacity(MAX_ASCII_TOKEN);
    let mut offset = 0u64;
    let mut end = false;
    while parsed < needed && !end {
        let buf = data.fill_buf().map_err(|e| Error::io(path, e))?;
        end = buf.is_empty();
        let mut used = 0;
        for &b in buf {
            used += 1;
            if !b.is_ascii_whitespace() {
                if token.len() == MAX_ASCII_TOKEN {
                    return Err(Error::data(
                        path,
                        format!(
                            "ascii data: bytes {} on are not a number (longer than {MAX_ASCII_TOKEN})",
                            offset + used as u64 - 1 - token.len() as u64
                        ),
                    ));
                }
                token.push(b);
                continue;
            }
            if !token.is_empty() {
                let at = offset + used as u64 - 1 - token.len() as u64;
                kept.push(parsed, parse_ascii_value(path, &token, at)?);
                parsed += 1;
                token.clear();
                if parsed == needed {
                    break;
                }
            }
        }
        offset += used as u64;
        data.consume(used);
        if end && !token.is_empty() {
            let at = offset - token.len() as u64;
            kept.push(parsed, parse_ascii_value(path, &token, at)?);
            parsed += 1;
        }
    }
    if parsed < needed {
        return Err(Error::data(
            path,
            format!("truncated: {parsed} values, the dims need {count}"),
        ));
    }
    Ok(VoxelData::F32(Grid::new(window.dims, kept.values)?))
}

/// The values of a window of a grid, kept from the grid's values in file order.
struct Kept {
    dims: [usize; 3],
    window: VoxelWindow,
    values: Vec<f32>,
}

impl Kept {
    fn new(dims: [usize; 3], window: VoxelWindow) -> Self {
        Kept {
            dims,
            window,
            values: Vec::new(),
        }
    }

    /// How many of the grid's values, in file order, reach the window's last (none for an
    /// empty window, which the grid then refuses).
    fn needed(&self) -> usize {
        let (lo, n, d) = (self.window.lo, self.window.dims, self.dims);
        if n.contains(&0) {
            return 0;
        }
        let last = [0, 1, 2].map(|a| lo[a] + n[a] - 1);
        (last[2] * d[1] + last[1]) * d[0] + last[0] + 1
    }

    /// Keeps value `v`, the grid's `index`-th in file order, when it lies in the window.
    fn push(&mut self, index: usize, v: f32) {
        let (lo, n, d) = (self.window.lo, self.window.dims, self.dims);
        let (x, y, z) = (index % d[0], index / d[0] % d[1], index / (d[0] * d[1]));
        let inside = |c: usize, a: usize| c >= lo[a] && c < lo[a] + n[a];
        if inside(x, 0) && inside(y, 1) && inside(z, 2) {
            self.values.push(v);
        }
    }
}

fn parse_ascii_value(path: &Path, token: &[u8], at: u64) -> Result<f32> {
    std::str::from_utf8(token)
        .ok()
        .and_then(|t| t.parse::<f64>().ok())
        .map(|v| v as f32)
        .ok_or_else(|| {
            Error::data(
                path,
                format!(
                    "ascii data: `{}` at byte {at} is not a number",
                    String::from_utf8_lossy(token)
                ),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_windows_keep_the_whole_grid_cut_and_stop_after_their_last_number() {
        use crate::io::window::BrickOf;
        let dims = [9usize, 7, 6];
        // Numbers of every shape, split over lines at random-looking places.
        let text: String = (0..9 * 7 * 6)
            .map(|i| {
                let v = format!("{}", (i * 37 % 1009) as f32 / 8.0 - 30.0);
                if i % 11 == 0 { v + "\n" } else { v + " \t" }
            })
            .collect();
        let p = Path::new("a.txt");
        let whole =
            read_ascii_window(p, dims, VoxelWindow::whole(dims), &mut text.as_bytes()).unwrap();
        assert_eq!(
            whole.at(8, 6, 5),
            (((9 * 7 * 6 - 1) * 37 % 1009) as f32 / 8.0 - 30.0)
        );
        for ranks in [2, 3, 5] {
            for rank in 0..ranks {
                let brick = BrickOf {
                    rank,
                    ranks,
                    ghost: 2,
                    flip: [rank % 2 == 1, false, rank == 0],
                };
                let window = brick.file_window(dims).unwrap();
                let got = read_ascii_window(p, dims, window, &mut text.as_bytes()).unwrap();
                assert_eq!(
                    got,
                    whole.window(window.lo, window.dims).unwrap(),
                    "{window:?}"
                );
            }
        }
        // A front window ends before the data's last number: the rest is not parsed, so a
        // bad token past it is not seen; one inside it is, with its byte offset.
        let window = VoxelWindow {
            lo: [0, 0, 0],
            dims: [9, 7, 2],
        };
        let cut = text.len() - 40;
        let spoiled = format!("{} x1 {}", &text[..cut], &text[cut..]);
        read_ascii_window(p, dims, window, &mut spoiled.as_bytes()).unwrap();
        let all = VoxelWindow::whole(dims);
        let e = read_ascii_window(p, dims, all, &mut spoiled.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("`x1` at byte {}", cut + 1)), "{e}");
        let e = read_ascii_window(p, dims, window, &mut &text.as_bytes()[..60])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("truncated") && e.contains("the dims need 378"),
            "{e}"
        );
        // An empty grid reads no number and is refused, without a panic.
        let empty = [0, 7, 6];
        let e = read_ascii_window(p, empty, VoxelWindow::whole(empty), &mut text.as_bytes());
        assert!(e.is_err());
    }

    #[test]
    fn a_line_at_the_bound_passes_and_one_past_it_fails() {
        let p = Path::new("h");
        let mut line = Vec::new();
        let n = read_line_bounded(p, &mut &b"abcd\nrest"[..], &mut line, 4, "a line").unwrap();
        assert_eq!((n, &line[..]), (5, &b"abcd\n"[..]));
        let e = read_line_bounded(p, &mut &b"abcde\n"[..], &mut line, 4, "a header line")
            .unwrap_err()
            .to_string();
        assert!(e.contains("a header line is longer than 4 bytes"), "{e}");
        let n = read_line_bounded(p, &mut &b"abc"[..], &mut line, 4, "a line").unwrap();
        assert_eq!(n, 3);
    }

    #[test]
    fn zlib_and_gzip_payloads_are_told_apart() {
        use std::io::Write;
        let voxels: Vec<u8> = (0..8).collect();
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(&voxels).unwrap();
        let z = z.finish().unwrap();
        let mut g = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        g.write_all(&voxels).unwrap();
        let g = g.finish().unwrap();
        let p = Path::new("c");
        for bytes in [&z, &g] {
            let d = read_payload(
                p,
                &mut &bytes[..],
                Compression::Detect,
                [2, 2, 2],
                VoxelType::U8,
                Endian::Little,
            )
            .unwrap();
            assert_eq!(d.at(1, 1, 1), 7.0);
        }
        let e = read_payload(
            p,
            &mut &z[..z.len() / 2],
            Compression::Zlib,
            [2, 2, 2],
            VoxelType::U8,
            Endian::Little,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("truncated") || e.contains("corrupt"), "{e}");
    }
}
