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
put("dicom-file.dcm", bytes(128) + b"DICM" + bytes(64))
put("openvdb.vdb", b"\x20\x42\x44\x56\0\0\0\0" + bytes(64))
put("some-nan-4x4x4-f32.raw", struct.pack("<64f", *([float("nan")] * 5 + [float("inf")] * 2 + [0.5] * 57)))
