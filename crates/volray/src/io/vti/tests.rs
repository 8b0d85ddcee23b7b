use super::*;
use crate::math::Vec3;
use std::io::Write;

fn write(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    crate::test_files::write("vti", name, bytes)
}

/// Standard base64, padded.
fn b64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                s.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn zlib(bytes: &[u8]) -> Vec<u8> {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(bytes).unwrap();
    z.finish().unwrap()
}

/// A 3x2x2 file with `attrs` on VTKFile, `arrays` in PointData and `appended` after.
fn file(attrs: &str, arrays: &str, appended: &[u8]) -> Vec<u8> {
    let f = format!(
        "<?xml version=\"1.0\"?>\n<!-- a comment with <tags> -->\n<VTKFile type=\"ImageData\" version=\"1.0\" {attrs}>\n\
         <ImageData WholeExtent=\"1 3 0 1 -1 0\" Origin=\"10 0 0\" Spacing=\"0.5 1 2\" Direction=\"0 -1 0 1 0 0 0 0 1\">\n\
         <Piece Extent=\"1 3 0 1 -1 0\">\n<PointData Scalars=\"b\">\n{arrays}</PointData>\n<CellData/>\n</Piece>\n</ImageData>\n"
    )
    .into_bytes();
    close(f, appended)
}

/// `f`, a file up to its ImageData, with `appended` as raw AppendedData (none when empty) and
/// the closing tag.
fn close(mut f: Vec<u8>, appended: &[u8]) -> Vec<u8> {
    if !appended.is_empty() {
        f.extend(b"<AppendedData encoding=\"raw\">\n   _");
        f.extend(appended);
        f.extend(b"\n</AppendedData>\n");
    }
    f.extend(b"</VTKFile>\n");
    f
}

fn values() -> Vec<f32> {
    (0..12).map(|i| i as f32 * 0.25 - 1.0).collect()
}

fn le_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[test]
fn every_encoding_reads_the_same_voxels_and_placement() {
    let v = values();
    let raw = le_bytes(&v);
    let mut inline_plain = (raw.len() as u32).to_le_bytes().to_vec();
    inline_plain.extend(&raw);
    // Two blocks of 32 and 16 bytes, the header and the blocks encoded separately.
    let (b1, b2) = (zlib(&raw[..32]), zlib(&raw[32..]));
    let header: Vec<u8> = [2u64, 32, 16, b1.len() as u64, b2.len() as u64]
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    let mut blocks = b1.clone();
    blocks.extend(&b2);
    let ascii: String = v.iter().map(|x| format!("{x} ")).collect();
    let a = "<DataArray type=\"Int16\" Name=\"a\" format=\"ascii\">1 2 3 4 5 6 7 8 9 10 11 12</DataArray>\n";
    let mut appended_compressed = header.clone();
    appended_compressed.extend(&blocks);
    let cases: Vec<(&str, Vec<u8>)> = vec![
        (
            "",
            file(
                "",
                &format!(
                    "{a}<DataArray type=\"Float32\" Name=\"b\" format=\"ascii\">\n{ascii}\n</DataArray>\n"
                ),
                b"",
            ),
        ),
        (
            "binary",
            file(
                "",
                &format!(
                    "{a}<DataArray type=\"Float32\" Name=\"b\" format=\"binary\">\n  {}\n</DataArray>\n",
                    b64(&inline_plain)
                ),
                b"",
            ),
        ),
        (
            "binary zlib UInt64",
            file(
                "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"",
                &format!(
                    "{a}<DataArray type=\"Float32\" Name=\"b\" format=\"binary\">{}{}</DataArray>\n",
                    b64(&header),
                    b64(&blocks)
                ),
                b"",
            ),
        ),
        (
            "appended raw",
            file(
                "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"",
                &format!(
                    "{a}<DataArray type=\"Float32\" Name=\"b\" format=\"appended\" offset=\"0\"/>\n"
                ),
                &appended_compressed,
            ),
        ),
    ];
    for (what, bytes) in cases {
        let loaded =
            read_vti(&write("case.vti", &bytes), None).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(loaded.data.dims(), [3, 2, 2], "{what}");
        assert_eq!(loaded.data.at(2, 1, 1), v[11], "{what}");
        assert_eq!(loaded.data.at(1, 0, 1), v[7], "{what}");
        let p = loaded.placement.unwrap();
        // Direction's columns are the axes: i along +y, j along -x; the extent starts at
        // (1, 0, -1).
        assert_eq!(
            p.axes,
            [
                Vec3::new(0.0, 0.5, 0.0),
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 2.0)
            ],
            "{what}"
        );
        assert_eq!(p.origin, Vec3::new(10.0, 0.5, -2.0), "{what}");
        assert_eq!(loaded.details, vec![("array".to_string(), "b".to_string())]);
    }
    let a_read = read_vti(&write("a.vti", &file("", a, b"")), Some("a")).unwrap();
    assert_eq!(a_read.data.at(2, 1, 1), 12.0);
}

#[test]
fn lying_or_unsupported_files_are_refused_by_name() {
    let plain = |ty: &str, attrs: &str, body: &str| {
        file(
            attrs,
            &format!("<DataArray type=\"{ty}\" Name=\"b\" format=\"binary\">{body}</DataArray>\n"),
            b"",
        )
    };
    let raw = le_bytes(&values());
    let mut wrong_count = 47u32.to_le_bytes().to_vec();
    wrong_count.extend(&raw);
    let mut short = 48u32.to_le_bytes().to_vec();
    short.extend(&raw[..40]);
    let huge: Vec<u8> = [1u32 << 30, 1 << 31, 0]
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            plain("Float32", "", &b64(&wrong_count)),
            "its header gives 47 bytes",
        ),
        (plain("Float32", "", &b64(&short)), "truncated"),
        (plain("Float32", "", "not*base64"), "not base64"),
        (plain("Int64", "", ""), "64-bit integers"),
        (
            plain("Float32", "compressor=\"vtkLZ4DataCompressor\"", ""),
            "compressor vtkLZ4DataCompressor is not read",
        ),
        (
            plain(
                "Float32",
                "compressor=\"vtkZLibDataCompressor\"",
                &b64(&huge),
            ),
            "compression header gives 1073741824 blocks",
        ),
        (
            file(
                "",
                "<DataArray type=\"Float32\" Name=\"b\" NumberOfComponents=\"3\" format=\"ascii\">1</DataArray>",
                b"",
            ),
            "has 3 components",
        ),
        (
            file(
                "",
                "<DataArray type=\"Float32\" Name=\"b\" format=\"appended\" offset=\"99\"/>",
                b"",
            ),
            "no AppendedData",
        ),
        (
            b"<VTKFile type=\"PolyData\">".to_vec(),
            "volray reads ImageData (.vti) only",
        ),
        (
            b"<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1\"><Piece/>".to_vec(),
            "expected 6 integers",
        ),
        (b"<VTKFile type=ImageData>".to_vec(), "a malformed tag"),
        (vec![b'<'; 100], "the file ends inside a tag"),
        (
            format!("<{}", "a".repeat(70_000)).into_bytes(),
            "longer than 64 KiB",
        ),
    ];
    for (bytes, expect) in cases {
        let e = read_vti(&write("bad.vti", &bytes), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.vti") && e.contains(expect), "{expect}: {e}");
    }
    let e = read_vti(&write("bad.vti", &plain("Float32", "", "")), Some("c"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no point array `c`; the file has b"), "{e}");
}

#[test]
fn a_brick_streamed_from_any_binary_encoding_equals_the_whole_volume_cut() {
    use crate::io::window::assert_bricks_read_as_cut;
    // 9 x 7 x 6 Int16: inline base64, appended raw, and appended zlib in blocks of 100 bytes.
    let dims = [9usize, 7, 6];
    let raw: Vec<u8> = (0..9 * 7 * 6)
        .flat_map(|i| ((i * 37 % 1009) as i16 - 300).to_le_bytes())
        .collect();
    let file = |attrs: &str, format: &str, inline: &str, appended: &[u8]| {
        let f = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" {attrs}>\n\
             <ImageData WholeExtent=\"0 8 0 6 0 5\" Origin=\"1 2 3\" Spacing=\"0.5 1 2\">\n\
             <Piece Extent=\"0 8 0 6 0 5\">\n<PointData>\n\
             <DataArray type=\"Int16\" Name=\"v\" format=\"{format}\"{}>{inline}</DataArray>\n\
             </PointData>\n</Piece>\n</ImageData>\n",
            if format == "appended" {
                " offset=\"0\""
            } else {
                ""
            }
        )
        .into_bytes();
        close(f, appended)
    };
    let mut plain = (raw.len() as u32).to_le_bytes().to_vec();
    plain.extend(&raw);
    let blocks: Vec<Vec<u8>> = raw.chunks(100).map(zlib).collect();
    let mut words = vec![blocks.len() as u32, 100, (raw.len() % 100) as u32];
    words.extend(blocks.iter().map(|b| b.len() as u32));
    let mut compressed: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    compressed.extend(blocks.concat());
    let zlib_attrs = "compressor=\"vtkZLibDataCompressor\"";
    let cases = [
        ("inline base64", file("", "binary", &b64(&plain), b"")),
        ("appended raw", file("", "appended", "", &plain)),
        (
            "appended zlib",
            file(zlib_attrs, "appended", "", &compressed),
        ),
    ];
    for (what, bytes) in cases {
        let path = write("brick.vti", &bytes);
        let whole = read_vti(&path, None).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(whole.data.dims(), dims, "{what}");
        assert_bricks_read_as_cut(what, &whole, |brick| {
            read_vti_brick(&path, None, Some(brick))
        });
    }
}
