use super::*;
use crate::math::Vec3;

fn scratch(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    crate::test_files::write("mesh", name, bytes)
}

/// A unit square as two triangles, with normals +z, in PLY of `format` (binary bodies given
/// as bytes).
fn square_ply(format: &str, body: &[u8]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat {format} 1.0\ncomment made by hand\nelement vertex 4\nproperty float x\n\
         property float y\nproperty float z\nproperty float nx\nproperty float ny\n\
         property float nz\nelement face 1\nproperty list uchar int vertex_indices\n\
         element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
    )
    .into_bytes();
    out.extend_from_slice(body);
    out
}

const SQUARE: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];

fn binary_body(big: bool) -> Vec<u8> {
    let f = |v: f32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let i = |v: i32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let mut b = Vec::new();
    for p in SQUARE {
        for c in p.into_iter().chain([0.0, 0.0, 1.0]) {
            b.extend_from_slice(&f(c));
        }
    }
    b.push(4);
    for v in 0..4 {
        b.extend_from_slice(&i(v));
    }
    b.extend_from_slice(&i(0));
    b.extend_from_slice(&i(1));
    b
}

#[test]
fn ply_ascii_and_both_binary_orders_read_the_same_square() {
    let ascii = "0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n4 0 1 2 3\n0 1\n";
    for (name, bytes) in [
        ("a.ply", square_ply("ascii", ascii.as_bytes())),
        (
            "l.ply",
            square_ply("binary_little_endian", &binary_body(false)),
        ),
        ("b.ply", square_ply("binary_big_endian", &binary_body(true))),
    ] {
        let loaded = read_mesh(&scratch(name, &bytes)).unwrap();
        let m = &loaded.mesh;
        assert_eq!(m.positions(), SQUARE.map(Vec3::from_array), "{name}");
        assert_eq!(m.triangles(), [[0, 1, 2], [0, 2, 3]], "{name}");
        assert_eq!(m.normals(), Some(&[Vec3::Z; 4][..]), "{name}");
        assert!(
            loaded.warnings.iter().any(|w| w.contains("`edge` element")),
            "{name}"
        );
    }
}

#[test]
fn obj_reads_every_corner_form_negative_indices_and_normals() {
    let text = "# a square\no square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
                usemtl skin\nf 1//1 2/1/1 3//1\nf -4//-1 -2//-1 -1//-1\n";
    let loaded = read_mesh(&scratch("s.obj", text.as_bytes())).unwrap();
    assert_eq!(loaded.mesh.triangles(), [[0, 1, 2], [0, 2, 3]]);
    assert_eq!(loaded.mesh.normals(), Some(&[Vec3::Z; 4][..]));
    assert_eq!(loaded.warnings.len(), 2, "{:?}", loaded.warnings);
    // A corner without a normal drops the normals (the geometric ones are used).
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2 3\n";
    let loaded = read_mesh(&scratch("n.obj", text.as_bytes())).unwrap();
    assert!(loaded.mesh.normals().is_none());
}

#[test]
fn bad_mesh_files_name_the_file_and_the_place() {
    let cases: &[(&str, &[u8], &str)] = &[
        ("bad1.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", "line 3: face corner `3` names vertex 3, but 2"),
        ("bad2.obj", b"v 0 0\n", "line 1: 2 numbers where 3 are needed"),
        ("bad3.obj", b"v 0 0 nan\n", "is not a finite number"),
        ("bad4.obj", b"v 0 0 0\nf 1 1\n", "at least 3 corners"),
        ("bad5.obj", b"v 0 0 0\ncurv 1 2\n", "line 2: unknown statement `curv`"),
        ("bad6.obj", b"v 0 0 0\nf 0 1 1\n", "names vertex 0"),
        ("bad1.ply", b"plyx\n", "not a PLY file"),
        ("bad2.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "ends before `end_header`"),
        (
            "bad3.ply",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
            "declares 4000000000 `vertex` records",
        ),
        (
            "bad4.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n3 0 1 2\n",
            "data line 2: face 0 names vertex 1 of 1",
        ),
        (
            "bad5.ply",
            b"ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0\x03\0\0\0\0",
            "byte 183: the file ends inside the data",
        ),
        ("bad6.ply", b"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "header line 3: a property before any element"),
        ("bad7.ply", b"ply\nformat ascii 1.0\nelement vertex 0\nproperty quaternion q\nend_header\n", "unknown property type `quaternion`"),
    ];
    for (name, bytes, expect) in cases {
        let path = scratch(name, bytes);
        let err = read_mesh(&path).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(expect), "{name}: {err}");
    }
    let err = read_mesh(std::path::Path::new("x.stl"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("unknown mesh format"), "{err}");
}
