#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/corpus/<target>/: small valid inputs
of each kind (the examples' scenes and colormaps, tiny NRRD, NIfTI and NanoVDB files built
here), from which libFuzzer mutates."""
import gzip
import os
import struct
import sys

here = os.path.dirname(os.path.abspath(__file__))
repo = os.path.dirname(here)


def put(target, name, data):
    folder = os.path.join(here, "corpus", target)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


head = "NRRD0004\ntype: {t}\ndimension: 3\nsizes: 2 2 2\n"
put("nrrd", "raw-u8", (head.format(t="uint8") + "encoding: raw\n\n").encode() + bytes(range(8)))
put("nrrd", "raw-i16-big", (head.format(t="short") + "endian: big\nencoding: raw\nspacings: 1 2 3\n\n").encode()
    + b"".join(struct.pack(">h", v * 100) for v in range(8)))
put("nrrd", "gzip-f32", (head.format(t="float") + "endian: little\nencoding: gzip\nspace: LPS\n"
    "space origin: (1,2,3)\nspace directions: (1,0,0) (0,1,0) (0,0,2)\n\n").encode()
    + gzip.compress(struct.pack("<8f", *range(8))))
put("nrrd", "ascii-skip", head.format(t="double") + "encoding: ascii\nline skip: 1\nbyte skip: 2\n\nskip\nxx1 2 3 4 5 6 7 8\n")

def nifti(datatype, bitpix, payload, sform=True):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, 2, 2, 2, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1, 1.5, 1, 2, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, 352.0)
    struct.pack_into("<ff", h, 112, 2.0, -1.0)
    if sform:
        struct.pack_into("<hh", h, 252, 1, 1)
        struct.pack_into("<12f", h, 280, 1.5, 0, 0, 10, 0, 1, 0, 20, 0, 0, 2, 30)
    else:
        struct.pack_into("<hh", h, 252, 1, 0)
        struct.pack_into("<6f", h, 256, 0.0, 0.0, 0.7071, 1, 2, 3)
    h[344:348] = b"n+1\0"
    return bytes(h) + b"\0\0\0\0" + payload

put("nifti", "u8-sform", nifti(2, 8, bytes(range(8))))
put("nifti", "i16-qform.gz", gzip.compress(nifti(4, 16, struct.pack("<8h", *range(8)), sform=False)))
put("nifti", "f32", nifti(16, 32, struct.pack("<8f", *range(8))))

def nanovdb(bbox, tiles, codec=0):
    grid_data, root = 672, 672 + 64
    grid = bytearray(root + 64 + 32 * len(tiles))
    grid[0:8] = b"NanoVDB0"
    for a in range(3):
        struct.pack_into("<d", grid, 384 + 8 * (3 * a + a), 0.5)
        struct.pack_into("<d", grid, 528 + 8 * a, 1.0)
    struct.pack_into("<I", grid, 636, 1)
    struct.pack_into("<4Q", grid, grid_data, 64, 64, 64, 64)
    struct.pack_into("<6i", grid, root, *bbox)
    struct.pack_into("<If", grid, root + 24, len(tiles), 0.25)
    for t, (key, active, value) in enumerate(tiles):
        struct.pack_into("<QqIf", grid, root + 64 + 32 * t, key, 0, active, value)
    meta = bytearray(176)
    struct.pack_into("<Q", meta, 0, len(grid))
    struct.pack_into("<I", meta, 32, 1)
    struct.pack_into("<I", meta, 136, 4)
    struct.pack_into("<H", meta, 168, codec)
    body = bytes(grid)
    if codec == 1:
        import zlib
        z = zlib.compress(body)
        body = struct.pack("<Q", len(z)) + z
    return b"NanoVDB0" + struct.pack("<IHH", 0x00200000, 1, codec) + bytes(meta) + b"den\0" + body

put("nanovdb", "root-tile", nanovdb([0, 0, 0, 3, 4, 5], [(0, 1, 2.0)]))
put("nanovdb", "two-tiles-zip", nanovdb([0, 0, 0, 7, 3, 3], [(0, 1, 2.0), (1, 0, 5.0)], codec=1))

def nanovdb_tree():
    """A root tile pointing to an upper node, whose first child is a lower node with an active
    tile of 3.0 and, at entry 258, the leaf at (8, 0, 16); leaves last, as NanoVDB lays them."""
    def internal(log2dim):
        return 32 + 2 * (1 << (3 * log2dim)) // 8 + 32 + 8 * (1 << (3 * log2dim))
    def entry(node, log2dim, i):
        return node + 32 + 2 * (1 << (3 * log2dim)) // 8 + 32 + 8 * i
    root = 672 + 64
    upper = root + 64 + 32
    lower = upper + internal(5)
    leaf = lower + internal(4)
    grid = bytearray(leaf + 96 + 4 * 512)
    grid[0:8] = b"NanoVDB0"
    for a in range(3):
        struct.pack_into("<d", grid, 384 + 8 * (3 * a + a), 1.0)
    struct.pack_into("<I", grid, 636, 1)
    struct.pack_into("<4Q3I", grid, 672, leaf - 672, lower - 672, upper - 672, root - 672, 1, 1, 1)
    struct.pack_into("<6iIf", grid, root, 0, 0, 0, 15, 7, 23, 1, 0.25)
    struct.pack_into("<Qq", grid, root + 64, 0, upper - root)
    for i in range(4096):
        struct.pack_into("<f", grid, entry(lower, 4, i), 0.25)
    struct.pack_into("<f", grid, entry(lower, 4, 0), 3.0)
    grid[lower + 32] = 1
    for node, log2dim, i, child in [(upper, 5, 0, lower), (lower, 4, 258, leaf)]:
        grid[node + 32 + (1 << (3 * log2dim)) // 8 + i // 8] |= 1 << (i % 8)
        struct.pack_into("<q", grid, entry(node, log2dim, i), child - node)
    struct.pack_into("<3i", grid, leaf, 8, 0, 16)
    struct.pack_into("<512f", grid, leaf + 96, *range(512))
    meta = bytearray(176)
    struct.pack_into("<Q", meta, 0, len(grid))
    struct.pack_into("<I", meta, 32, 1)
    return b"NanoVDB0" + struct.pack("<IHH", 0x00200000, 1, 0) + bytes(meta) + bytes(grid)

put("nanovdb", "tree", nanovdb_tree())

mha = "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementSpacing = 1 1 2\n"
put("metaimage", "local-u8", (mha + "ElementType = MET_UCHAR\nOffset = 1 2 3\n"
    "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nElementDataFile = LOCAL\n").encode() + bytes(range(8)))
put("metaimage", "zlib-i16-msb", (mha + "ElementType = MET_SHORT\nBinaryDataByteOrderMSB = True\n"
    "CompressedData = True\nElementDataFile = LOCAL\n").encode()
    + __import__("zlib").compress(struct.pack(">8h", *range(8))))
put("metaimage", "ascii-f32", mha + "ElementType = MET_FLOAT\nBinaryData = False\nElementDataFile = LOCAL\n1 2 3 4 5 6 7 8\n")

vtk = "# vtk DataFile Version 3.0\nseed\n{enc}\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nSPACING 1 1 2\nORIGIN 0 0 1\n"
put("vtk_legacy", "binary-two-arrays", (vtk.format(enc="BINARY") + "POINT_DATA 8\nSCALARS a unsigned_char\nLOOKUP_TABLE default\n").encode()
    + bytes(range(8)) + b"\nSCALARS b short 1\nLOOKUP_TABLE default\n" + struct.pack(">8h", *range(8)) + b"\n")
put("vtk_legacy", "ascii-field", vtk.format(enc="ASCII") + "CELL_DATA 1\nSCALARS c float\nLOOKUP_TABLE default\n5\n"
    "POINT_DATA 8\nVECTORS v float\n" + "0 " * 24 + "\nFIELD f 1\nd 1 8 double\n1 2 3 4 5 6 7 8\n")

def b64(b):
    return __import__("base64").b64encode(b).decode()

vti = ('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" {attrs}>\n'
       '<ImageData WholeExtent="0 1 0 1 0 1" Origin="0 0 0" Spacing="1 1 1" Direction="1 0 0 0 1 0 0 0 1">\n'
       '<Piece Extent="0 1 0 1 0 1"><PointData Scalars="d">\n{array}</PointData><CellData/></Piece></ImageData>\n{appended}</VTKFile>\n')
floats = struct.pack("<8f", *range(8))
z = __import__("zlib").compress(floats)
put("vti", "ascii", vti.format(attrs="", array='<DataArray type="Float32" Name="d" format="ascii">0 1 2 3 4 5 6 7</DataArray>\n', appended=""))
put("vti", "binary", vti.format(attrs='header_type="UInt32"', array='<DataArray type="Float32" Name="d" format="binary">'
    + b64(struct.pack("<I", 32) + floats) + '</DataArray>\n', appended=""))
put("vti", "binary-zlib", vti.format(attrs='compressor="vtkZLibDataCompressor"', array='<DataArray type="Float32" Name="d" format="binary">'
    + b64(struct.pack("<4I", 1, 32, 32, len(z))) + b64(z) + '</DataArray>\n', appended=""))
put("vti", "appended-raw-u64", vti.format(attrs='header_type="UInt64"', array='<DataArray type="Float32" Name="d" format="appended" offset="0"/>\n',
    appended='<AppendedData encoding="raw">_').encode().replace(b"</VTKFile>\n", b"") + struct.pack("<Q", 32) + floats
    + b"\n</AppendedData>\n</VTKFile>\n")

def npy(header, payload, major=1):
    h = header.encode()
    size = struct.pack("<H", len(h)) if major == 1 else struct.pack("<I", len(h))
    return b"\x93NUMPY" + bytes([major, 0]) + size + h + payload

put("npy", "c-u8", npy("{'descr': '|u1', 'fortran_order': False, 'shape': (2, 2, 2), }\n", bytes(range(8))))
put("npy", "f-f8-big-v2", npy("{'descr': '>f8', 'fortran_order': True, 'shape': (2, 2, 2), }\n", struct.pack(">8d", *range(8)), 2))

put("obj", "square", b"# square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf 1//1 2//1 3//1 4//1\nf -4 -3 -2\n")
ply_head = ("ply\nformat {} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n")
put("ply", "ascii", (ply_head.format("ascii") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").encode())
put("ply", "binary-le", ply_head.format("binary_little_endian").encode() + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    + b"\x03" + struct.pack("<3i", 0, 1, 2))
put("ply", "binary-be", ply_head.format("binary_big_endian").encode() + struct.pack(">9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    + b"\x03" + struct.pack(">3i", 0, 1, 2))

# DICOM seeds: one small slice in each uncompressed transfer syntax, without the preamble and
# magic (the fuzz target adds those 132 bytes back).
def dicom_element(group, element, vr, value, explicit=True):
    if len(value) % 2:
        value += b"\0" if vr == b"UI" else b" "
    head = struct.pack("<HH", group, element)
    if not explicit:
        return head + struct.pack("<I", len(value)) + value
    if vr in (b"OB", b"OW", b"UN", b"SQ", b"UT"):
        return head + vr + b"\0\0" + struct.pack("<I", len(value)) + value
    return head + vr + struct.pack("<H", len(value)) + value


def dicom(ts, explicit):
    meta = dicom_element(0x0002, 0x0010, b"UI", ts.encode())
    meta = dicom_element(0x0002, 0x0000, b"UL", struct.pack("<I", len(meta))) + meta
    e = lambda g, n, vr, v: dicom_element(g, n, vr, v, explicit)
    body = (e(0x0008, 0x0060, b"CS", b"CT") + e(0x0020, 0x000E, b"UI", b"1.2.3")
            + e(0x0020, 0x0032, b"DS", b"1\\2\\3") + e(0x0020, 0x0037, b"DS", b"1\\0\\0\\0\\1\\0")
            + e(0x0028, 0x0002, b"US", struct.pack("<H", 1)) + e(0x0028, 0x0010, b"US", struct.pack("<H", 2))
            + e(0x0028, 0x0011, b"US", struct.pack("<H", 3)) + e(0x0028, 0x0030, b"DS", b"0.5\\0.5")
            + e(0x0028, 0x0100, b"US", struct.pack("<H", 16)) + e(0x0028, 0x0101, b"US", struct.pack("<H", 12))
            + e(0x0028, 0x1052, b"DS", b"-1024") + e(0x0028, 0x1053, b"DS", b"1")
            + e(0x7FE0, 0x0010, b"OW", struct.pack("<6H", *range(6))))
    return meta + body

put("dicom", "explicit-le", dicom("1.2.840.10008.1.2.1", True))
put("dicom", "implicit-le", dicom("1.2.840.10008.1.2", False))

put("raw", "u8", bytes([2, 0, 2, 0, 2, 0, 0, 0]) + bytes(range(8)))
put("raw", "f64-big", bytes([2, 0, 1, 0, 2, 0, 7, 1]) + struct.pack(">4d", 1, 2, 3, 4))

for name in sorted(os.listdir(os.path.join(repo, "examples"))):
    path = os.path.join(repo, "examples", name)
    if name.endswith(".toml"):
        put("scene", name, open(path, "rb").read())
    if name.endswith(".colormap.txt"):
        put("colormap", name, open(path, "rb").read())
put("colormap", "rows", "# value r g b attenuation\n0 0 0 0 0\n0.5 1 0.5 0 2\n1 1 1 1 8\n")

put("expression", "sphere", "smoothstep(0, 0.1, sphere(0.6) - 0.25 * turbulence(1.5, 4))")
put("expression", "noise", "smoothstep(0, 0.02, box(0.7)) * (0.55 + 0.45 * fbm(8, 5))")
put("expression", "ops", "clamp(pow(abs(x), 2) - min(y, r) / (1 + z), 0, 1) * bias(0.3, gain(0.7, r))")
put("expression", "torus", "-(torus(0.55, 0.25) + noise(4)) * 1e38 * 1e38")
print("seeds written to", os.path.join(here, "corpus"), file=sys.stderr)
