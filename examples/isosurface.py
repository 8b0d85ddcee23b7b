#!/usr/bin/env python3
"""Extract an isosurface of the shipped CT head as a triangle mesh (Wavefront OBJ).

    python3 examples/isosurface.py [--level 1350] [-o examples/data/head-bone.obj]

Marching tetrahedra over the 64 x 64 x 93 quarter-resolution CT head: each cell is split into the
six tetrahedra of its Kuhn triangulation (every one around the diagonal from its lowest to its
highest corner, so neighbouring cells agree on their shared faces and the surface is closed),
and each tetrahedron whose corners straddle the level gets one or two triangles. Vertices on a
shared edge are welded; vertex normals point down the value gradient (out of the bone), and
every triangle is wound counter-clockwise seen from outside.

Coordinates are millimetres, x and y along the columns and rows and z up (the file's slices run
from the top of the head down, so slice k sits at z = (92 - k) * 1.5), as a segmentation exported
from 3D Slicer comes; examples/mesh-in-volume.toml places the mesh with a `transform`. Needs
NumPy only.
"""

import argparse
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
DIMS = (64, 64, 93)  # x, y, z
SPACING = np.array([3.2, 3.2, 1.5])

# Corner c of a cell sits at offset (c & 1, c >> 1 & 1, c >> 2 & 1).
CORNERS = np.array([[c & 1, (c >> 1) & 1, (c >> 2) & 1] for c in range(8)])
# The six tetrahedra 0 -> e_a -> e_a + e_b -> 7 for the orders of the axes a, b.
TETS = []
for a, b in [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]:
    first = 1 << a
    TETS.append([0, first, first | (1 << b), 7])
TETS = np.array(TETS)
# The edges of a tetrahedron, as pairs of its corners (0..3).
EDGES = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]


def edge_index(i, j):
    return EDGES.index((min(i, j), max(i, j)))


def case_triangles():
    """For each of the 16 inside/outside cases, triangles as triples of edge numbers."""
    table = []
    for case in range(16):
        inside = [k for k in range(4) if case >> k & 1]
        outside = [k for k in range(4) if not case >> k & 1]
        if len(inside) in (0, 4):
            table.append([])
        elif len(inside) == 1 or len(outside) == 1:
            lone = inside[0] if len(inside) == 1 else outside[0]
            others = [k for k in range(4) if k != lone]
            table.append([[edge_index(lone, k) for k in others]])
        else:
            (a, b), (c, d) = inside, outside
            quad = [edge_index(a, c), edge_index(a, d), edge_index(b, d), edge_index(b, c)]
            table.append([[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]])
    return table


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", type=float, default=1350.0,
                        help="the iso-value (CT number; bone is above about 1250)")
    parser.add_argument("--input", type=pathlib.Path,
                        default=HERE / "data/headsq_quarter_64x64x93_int16_le.raw")
    parser.add_argument("-o", "--output", type=pathlib.Path, default=HERE / "data/head-bone.obj")
    args = parser.parse_args()

    nx, ny, nz = DIMS
    volume = np.fromfile(args.input, dtype="<i2").astype(np.float32)
    if volume.size != nx * ny * nz:
        raise SystemExit(f"{args.input}: {volume.size} voxels, expected {nx * ny * nz}")
    # Index as [x, y, z] with z up (the slices run downwards).
    v = volume.reshape(nz, ny, nx).transpose(2, 1, 0)[:, :, ::-1]
    gradient = np.stack(np.gradient(v, *SPACING), axis=-1)

    # Every cell's lowest corner, and the flat index of each of its corners.
    cells = np.stack(np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), np.arange(nz - 1),
                                 indexing="ij"), axis=-1).reshape(-1, 3)
    flat = lambda p: (p[..., 0] * ny + p[..., 1]) * nz + p[..., 2]
    corner_ids = flat(cells[:, None, :] + CORNERS[None, :, :])  # (cells, 8)
    tet_ids = corner_ids[:, TETS].reshape(-1, 4)  # (cells * 6, 4)
    values = v.reshape(-1)[tet_ids]
    case = ((values > args.level) * (1 << np.arange(4))).sum(axis=1)
    active = (case != 0) & (case != 15)
    tet_ids, values, case = tet_ids[active], values[active], case[active]

    table = case_triangles()
    triangles = []  # per triangle: three (lattice id a, lattice id b) edges
    for c in range(1, 15):
        chosen = case == c
        if not chosen.any():
            continue
        ids = tet_ids[chosen]
        for tri in table[c]:
            ends = [(ids[:, EDGES[e][0]], ids[:, EDGES[e][1]]) for e in tri]
            triangles.append(np.stack([np.stack([a, b], axis=-1) for a, b in ends], axis=1))
    edges = np.concatenate(triangles)  # (triangles, 3, 2)
    edges.sort(axis=-1)
    keys = edges[..., 0].astype(np.int64) * (nx * ny * nz) + edges[..., 1]
    unique, inverse = np.unique(keys.reshape(-1), return_inverse=True)
    faces = inverse.reshape(-1, 3)

    # Vertices where the level crosses each welded edge.
    a, b = unique // (nx * ny * nz), unique % (nx * ny * nz)
    va, vb = v.reshape(-1)[a], v.reshape(-1)[b]
    f = ((args.level - va) / (vb - va))[:, None]
    grid = lambda i: np.stack([i // (ny * nz), i // nz % ny, i % nz], axis=-1).astype(np.float64)
    positions = (grid(a) * (1 - f) + grid(b) * f) * SPACING
    g = gradient.reshape(-1, 3)
    normals = -(g[a] * (1 - f) + g[b] * f)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)

    # Wind every triangle counter-clockwise seen from outside (along its vertex normals).
    p = positions[faces]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = (cross * normals[faces].sum(axis=1)).sum(axis=1) < 0
    faces[flip] = faces[flip][:, ::-1]
    area = np.linalg.norm(cross, axis=1)
    faces = faces[area > 1e-9]

    args.output.parent.mkdir(parents=True, exist_ok=True)
    with open(args.output, "w") as out:
        out.write(f"# isosurface at {args.level} of {args.input.name} (examples/isosurface.py)\n")
        out.write(f"# {len(positions)} vertices, {len(faces)} triangles, millimetres, z up\n")
        np.savetxt(out, positions, fmt="v %.4f %.4f %.4f")
        np.savetxt(out, normals, fmt="vn %.4f %.4f %.4f")
        corners = faces + 1
        np.savetxt(out, np.repeat(corners, 2, axis=1), fmt="f %d//%d %d//%d %d//%d")
    print(f"{args.output}: {len(positions)} vertices, {len(faces)} triangles")


if __name__ == "__main__":
    main()
