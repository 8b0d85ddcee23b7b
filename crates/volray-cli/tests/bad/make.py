#!/usr/bin/env python3
"""Writes the binary members of this corpus (small NIfTI, NanoVDB and raw files); the text
members are hand-written. Run from anywhere; the files land beside this script."""
import os
import struct

here = os.path.dirname(os.path.abspath(__file__))


def put(name, data):
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)


def nifti(dims, datatype, bitpix):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, 352.0)
    h[344:348] = b"n+1\0"
    return bytes(h) + b"\0\0\0\0"


def nanovdb(bbox, tiles, table_size=None):
    grid_data, root = 672, 672 + 64
    grid = bytearray(root + 64 + 32 * len(tiles))
    grid[0:8] = b"NanoVDB0"
    for a in range(3):
        struct.pack_into("<d", grid, 384 + 8 * (3 * a + a), 1.0)
    struct.pack_into("<I", grid, 636, 1)
    struct.pack_into("<4Q", grid, grid_data, 64, 64, 64, 64)
    struct.pack_into("<6i", grid, root, *bbox)
    n = len(tiles) if table_size is None else table_size
    struct.pack_into("<If", grid, root + 24, n, 0.0)
    for t, (key, active, value) in enumerate(tiles):
        struct.pack_into("<QqIf", grid, root + 64 + 32 * t, key, 0, active, value)
    meta = bytearray(176)
    struct.pack_into("<Q", meta, 0, len(grid))
    struct.pack_into("<I", meta, 32, 1)
    return b"NanoVDB0" + struct.pack("<IHH", 0x00200000, 1, 0) + bytes(meta) + bytes(grid)


put("nifti-claims-16gb.nii", nifti((2048, 2048, 1024), 16, 32))
npy_header = b"{'descr': '<f4', 'fortran_order': False, 'shape': (1024, 2048, 2048), }\n"
put("npy-claims-16gb.npy", b"\x93NUMPY\x01\x00" + struct.pack("<H", len(npy_header)) + npy_header + bytes(16))
put("nvdb-root-tiles-past-the-end.nvdb", nanovdb([0, 0, 0, 7, 7, 7], [], table_size=0x7fffffff))
put("nvdb-bbox-without-nodes.nvdb", nanovdb([-1000000, -1000000, -1000000, 1000000, 1000000, 1000000], []))
put("nvdb-bbox-16gb.nvdb", nanovdb([0, 0, 0, 2047, 2047, 1023], [(0, 1, 1.0)]))
put("all-nan-4x4x4-f32.raw", struct.pack("<f", float("nan")) * 64)
put("extreme-4x4x4-f32.raw", struct.pack("<64f", *([-3.4e38, 3.4e38] * 32)))
put("u8-4x4x4.raw", bytes(range(0, 256, 4)))
put("dicom-garbage.dcm", bytes(128) + b"DICM" + bytes(64))


def dicom_element(group, element, vr, value):
    """An Explicit VR little-endian data element."""
    head = struct.pack("<HH", group, element) + vr
    if vr in (b"OB", b"OW", b"UN", b"SQ", b"UT"):
        return head + b"\0\0" + struct.pack("<I", len(value)) + value
    return head + struct.pack("<H", len(value)) + value


def dicom(transfer_syntax, rows, columns, pixels):
    """A DICOM Part 10 file of one 16-bit slice."""
    ts = transfer_syntax.encode()
    ts += b"\0" * (len(ts) % 2)
    meta = dicom_element(0x0002, 0x0010, b"UI", ts)
    meta = dicom_element(0x0002, 0x0000, b"UL", struct.pack("<I", len(meta))) + meta
    body = (dicom_element(0x0020, 0x000E, b"UI", b"1.2.3.4\0")
            + dicom_element(0x0028, 0x0002, b"US", struct.pack("<H", 1))
            + dicom_element(0x0028, 0x0010, b"US", struct.pack("<H", rows))
            + dicom_element(0x0028, 0x0011, b"US", struct.pack("<H", columns))
            + dicom_element(0x0028, 0x0100, b"US", struct.pack("<H", 16))
            + dicom_element(0x7FE0, 0x0010, b"OW", pixels))
    return bytes(128) + b"DICM" + meta + body


put("dicom-rows-65535.dcm", dicom("1.2.840.10008.1.2.1", 65535, 65535, bytes(8)))
put("dicom-jpeg-lossless.dcm", dicom("1.2.840.10008.1.2.4.70", 2, 2, bytes(8)))
# An OB element claiming 4 GiB, 8 bytes present: refused before the parser allocates it.
put("dicom-element-claims-4gb.dcm", dicom("1.2.840.10008.1.2.1", 2, 2, bytes(8))
    + struct.pack("<HH", 0x0009, 0x1010) + b"OB\0\0" + struct.pack("<I", 0xFFFFFFF0) + bytes(8))
put("openvdb.vdb", b"\x20\x42\x44\x56\0\0\0\0" + bytes(64))
put("some-nan-4x4x4-f32.raw", struct.pack("<64f", *([float("nan")] * 5 + [float("inf")] * 2 + [0.5] * 57)))
