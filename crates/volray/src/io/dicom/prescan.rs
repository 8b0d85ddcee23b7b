//! A walk over a DICOM file's data element headers before it is parsed: every defined value
//! length must fit in what is left of the file, and the transfer syntax must be one whose
//! pixel data volray reads.
//!
//! The parser allocates (and zero-fills) a value of the length its header claims before
//! reading it, so a 200-byte file claiming a 4 GiB element would take 4 GiB; this walk refuses
//! such a file first, naming the element and its byte offset. It reads only headers, seeking
//! past values, and steps into sequences and their items (whose elements are checked the
//! same way), told by their VR (explicit VR) or the standard dictionary (implicit VR) or an
//! undefined length.

use super::slice::{EXPLICIT_LE, IMPLICIT_LE, transfer_syntax_error};
use crate::error::{Error, Result};
use dicom_dictionary_std::StandardDataDictionary;
use dicom_object::Tag;
use std::io::{BufRead, BufReader, Read, Seek};
use std::path::Path;

/// Undefined length: a sequence or an item ends with a delimitation item.
const UNDEFINED: u32 = 0xFFFF_FFFF;
/// The longest transfer syntax UID read (UIDs have at most 64 characters).
const MAX_UID: u32 = 64;
/// Most data elements walked: far more than any image's header holds.
const MAX_ELEMENTS: u64 = 1 << 20;

/// True for a VR whose explicit header has a 4-byte length after 2 reserved bytes: every VR
/// but the ones with a 2-byte length, since the parser reads an unknown VR that way too.
fn long_vr(vr: [u8; 2]) -> bool {
    const SHORT: [&[u8; 2]; 21] = [
        b"AE", b"AS", b"AT", b"CS", b"DA", b"DS", b"DT", b"FL", b"FD", b"IS", b"LO", b"LT", b"PN",
        b"SH", b"SL", b"SS", b"ST", b"TM", b"UI", b"UL", b"US",
    ];
    !SHORT.contains(&&vr)
}

/// The size of one value of a binary VR, whose length must be a multiple of it.
fn value_size(vr: [u8; 2]) -> Option<u32> {
    Some(match &vr {
        b"US" | b"SS" | b"OW" => 2,
        b"UL" | b"SL" | b"FL" | b"AT" | b"OL" | b"OF" => 4,
        b"FD" | b"OD" | b"SV" | b"UV" | b"OV" => 8,
        _ => return None,
    })
}

struct Walk<R> {
    reader: R,
    offset: u64,
    len: u64,
}

impl<R: BufRead + Seek> Walk<R> {
    fn bytes<const N: usize>(&mut self, path: &Path) -> Result<Option<[u8; N]>> {
        let mut b = [0u8; N];
        let mut got = 0;
        while got < N {
            let n = self
                .reader
                .read(&mut b[got..])
                .map_err(|e| Error::io(path, e))?;
            if n == 0 {
                return if got == 0 {
                    Ok(None)
                } else {
                    Err(Error::data(
                        path,
                        format!(
                            "truncated: the file ends inside a data element header at byte {}",
                            self.offset
                        ),
                    ))
                };
            }
            got += n;
        }
        self.offset += N as u64;
        Ok(Some(b))
    }

    fn skip(&mut self, path: &Path, n: u32) -> Result<()> {
        self.reader
            .seek_relative(i64::from(n))
            .map_err(|e| Error::io(path, e))?;
        self.offset += u64::from(n);
        Ok(())
    }
}

/// Checks the file at `path` (a DICOM Part 10 file: 128-byte preamble, `DICM`) as the module
/// says, before the parser reads it.
pub(super) fn check_element_lengths(path: &Path) -> Result<()> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut w = Walk {
        reader: BufReader::new(file),
        offset: 0,
        len,
    };
    w.skip(path, 132)?;
    // The file meta group: explicit VR little endian, group 0002.
    let mut transfer_syntax = None;
    // Where (0002,0000), the group length, says the group ends: the parser goes by it.
    let mut declared_end = None;
    loop {
        let start = w.offset;
        let Some(tag) = w.bytes::<4>(path)? else {
            break;
        };
        let group = u16::from_le_bytes([tag[0], tag[1]]);
        if group != 0x0002 {
            w.reader.seek_relative(-4).map_err(|e| Error::io(path, e))?;
            w.offset = start;
            break;
        }
        let length = explicit_length(&mut w, path, start)?;
        check(&w, path, start, tag, length)?;
        let element = u16::from_le_bytes([tag[2], tag[3]]);
        if element == 0x0000 && length == 4 {
            let Some(v) = w.bytes::<4>(path)? else {
                return truncated(path, start);
            };
            declared_end = Some(w.offset + u64::from(u32::from_le_bytes(v)));
            continue;
        }
        if element == 0x0010 && length <= MAX_UID {
            let mut uid = vec![0u8; length as usize];
            w.reader
                .read_exact(&mut uid)
                .map_err(|e| Error::io(path, e))?;
            w.offset += u64::from(length);
            transfer_syntax = Some(
                String::from_utf8_lossy(&uid)
                    .trim_end_matches(['\0', ' '])
                    .to_string(),
            );
        } else {
            w.skip(path, length)?;
        }
    }
    if let Some(end) = declared_end
        && end != w.offset
    {
        return Err(Error::data(
            path,
            format!(
                "not a readable DICOM file: the file meta group's length (0002,0000) puts its \
                 end at byte {end}, its elements end at byte {}",
                w.offset
            ),
        ));
    }
    let Some(uid) = transfer_syntax else {
        return Err(Error::data(
            path,
            "not a readable DICOM file: no TransferSyntaxUID (0002,0010) in its file meta group",
        ));
    };
    let explicit = match uid.as_str() {
        EXPLICIT_LE => true,
        IMPLICIT_LE => false,
        other => return Err(transfer_syntax_error(path, other)),
    };
    let dictionary = StandardDataDictionary;
    for _ in 0..MAX_ELEMENTS {
        let start = w.offset;
        let Some(tag) = w.bytes::<4>(path)? else {
            return Ok(());
        };
        let (group, element) = (
            u16::from_le_bytes([tag[0], tag[1]]),
            u16::from_le_bytes([tag[2], tag[3]]),
        );
        if group == 0xFFFE {
            // Item, item delimitation, sequence delimitation: a 4-byte length, no VR; the
            // elements of an item follow and are walked in turn.
            let Some(l) = w.bytes::<4>(path)? else {
                return truncated(path, start);
            };
            let length = u32::from_le_bytes(l);
            if element == 0xE000 && length != UNDEFINED {
                check(&w, path, start, tag, length)?;
            }
            continue;
        }
        let (length, vr) = if explicit {
            let vr_at = w.offset;
            let Some(vr) = w.bytes::<2>(path)? else {
                return truncated(path, start);
            };
            let length = if long_vr(vr) {
                w.skip(path, 2)?;
                match w.bytes::<4>(path)? {
                    Some(l) => u32::from_le_bytes(l),
                    None => return truncated(path, vr_at),
                }
            } else {
                match w.bytes::<2>(path)? {
                    Some(l) => u32::from(u16::from_le_bytes(l)),
                    None => return truncated(path, vr_at),
                }
            };
            (length, Some(vr))
        } else {
            let Some(l) = w.bytes::<4>(path)? else {
                return truncated(path, start);
            };
            // The parser takes an implicit VR element's VR from the dictionary.
            let vr =
                dicom_core::dictionary::DataDictionary::by_tag(&dictionary, Tag(group, element))
                    .map(|entry| {
                        let vr = dicom_core::dictionary::DataDictionaryEntry::vr(entry).relaxed();
                        let name = vr.to_string();
                        let b = name.as_bytes();
                        [b[0], b[1]]
                    });
            (u32::from_le_bytes(l), vr)
        };
        let sequence = vr == Some(*b"SQ");
        if length == UNDEFINED {
            // A sequence or encapsulated pixel data: its items follow.
            continue;
        }
        check(&w, path, start, tag, length)?;
        if let Some(size) = vr.and_then(value_size)
            && length % size != 0
        {
            // The parser reads whole values and moves on by the declared length, then reads
            // on from bytes that are not a header.
            return Err(Error::data(
                path,
                format!(
                    "data element ({group:04X},{element:04X}) at byte {start}: {} bytes of {}, \
                     whose values are {size} bytes each",
                    length,
                    String::from_utf8_lossy(&vr.unwrap_or_default())
                ),
            ));
        }
        if !sequence {
            w.skip(path, length)?;
        }
    }
    Err(Error::data(
        path,
        format!("more than {MAX_ELEMENTS} data elements: not an image's header"),
    ))
}

/// The length of an explicit VR element whose tag was read.
fn explicit_length<R: BufRead + Seek>(w: &mut Walk<R>, path: &Path, start: u64) -> Result<u32> {
    let Some(vr) = w.bytes::<2>(path)? else {
        return Err(truncated_error(path, start));
    };
    if long_vr(vr) {
        w.skip(path, 2)?;
        w.bytes::<4>(path)?
            .map(u32::from_le_bytes)
            .ok_or_else(|| truncated_error(path, start))
    } else {
        w.bytes::<2>(path)?
            .map(|l| u32::from(u16::from_le_bytes(l)))
            .ok_or_else(|| truncated_error(path, start))
    }
}

/// Refuses an element of `length` bytes that the rest of the file cannot hold.
fn check<R>(w: &Walk<R>, path: &Path, start: u64, tag: [u8; 4], length: u32) -> Result<()> {
    let left = w.len.saturating_sub(w.offset);
    if u64::from(length) > left {
        return Err(Error::data(
            path,
            format!(
                "data element ({:04X},{:04X}) at byte {start} claims {length} bytes, the file has \
                 {left} left",
                u16::from_le_bytes([tag[0], tag[1]]),
                u16::from_le_bytes([tag[2], tag[3]])
            ),
        ));
    }
    Ok(())
}

fn truncated_error(path: &Path, at: u64) -> Error {
    Error::data(
        path,
        format!("truncated: the file ends inside the data element header at byte {at}"),
    )
}

fn truncated(path: &Path, at: u64) -> Result<()> {
    Err(truncated_error(path, at))
}
