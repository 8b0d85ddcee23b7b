"""volray's path tracer against Mitsuba 3's `scalar_rgb` variant on the same media.

The scenes are bench/box.toml (a homogeneous box, sigma_t = 2) and bench/dense.toml (the smooth
64^3 field, sigma_t = 8 * value), both albedo 0.8, isotropic, under a constant environment of
radiance 1, 256x256. Each renderer renders each scene at the same samples per pixel; the
script reports their CPU seconds (user + system of the whole render, all threads) and the mean
per-pixel difference of the linear radiance with its standard error (the pixels' noise is
independent, so a difference of the expected images shows as a mean many standard errors
from zero).

Run through bench/compare_mitsuba.sh, which installs Mitsuba in a virtual environment under
target/ and builds volray.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "bench"
SIZE = 256
EYE, LOOKAT, UP, FOV = [2.6, 1.9, 4.4], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 40.0
ALBEDO = 0.8


def read_pfm(path):
    """A colour PFM as a (height, width, 3) float32 array, top row first."""
    with open(path, "rb") as f:
        kind = f.readline().strip()
        if kind != b"PF":
            raise ValueError(f"{path}: not a colour PFM")
        width, height = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(height, width, 3)[::-1].astype(np.float32)


def read_nrrd_f32(path):
    """The voxels of an f32 NRRD written by `volray generate`, as (z, y, x)."""
    raw = Path(path).read_bytes()
    header, _, body = raw.partition(b"\n\n")
    fields = dict(
        line.split(": ", 1) for line in header.decode().splitlines()[1:] if ": " in line
    )
    if fields.get("type") != "float" or fields.get("encoding") != "raw":
        raise ValueError(f"{path}: expected raw float voxels")
    nx, ny, nz = map(int, fields["sizes"].split())
    order = "<f4" if fields.get("endian", "little") == "little" else ">f4"
    return np.frombuffer(body, dtype=order, count=nx * ny * nz).reshape(nz, ny, nx)


def ensure_dense(volray):
    path = BENCH / "data" / "dense_64.nrrd"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(
            [volray, "generate", "dense-field", "--size", "64", "-o", str(path)], check=True
        )
    return path


def mitsuba_medium(name, volray):
    import mitsuba as mi

    if name == "box":
        return {"type": "homogeneous", "albedo": ALBEDO, "sigma_t": 2.0}
    values = read_nrrd_f32(ensure_dense(volray))
    n = values.shape[0]
    # Mitsuba's grid holds its values at cell centres of the grid's box; volray's lattice puts
    # them at the corners of [-1, 1]^3. Widening the grid's box by half a cell on each side
    # puts Mitsuba's centres on volray's lattice points, so both interpolate the same voxels
    # the same way inside the cube.
    h = 2.0 / (n - 1)
    to_world = mi.ScalarTransform4f().translate([-1.0 - h / 2] * 3).scale([2.0 + h] * 3)
    return {
        "type": "heterogeneous",
        "albedo": ALBEDO,
        "scale": 8.0,
        "sigma_t": {
            "type": "gridvolume",
            "grid": mi.VolumeGrid(np.ascontiguousarray(values[..., None])),
            "filter_type": "trilinear",
            "to_world": to_world,
        },
    }


def mitsuba_render(name, spp, volray):
    import mitsuba as mi

    scene = mi.load_dict(
        {
            "type": "scene",
            "integrator": {"type": "volpath", "max_depth": 65},
            "sensor": {
                "type": "perspective",
                "fov": FOV,
                "fov_axis": "y",
                "to_world": mi.ScalarTransform4f().look_at(origin=EYE, target=LOOKAT, up=UP),
                "film": {
                    "type": "hdrfilm",
                    "width": SIZE,
                    "height": SIZE,
                    "rfilter": {"type": "box"},
                    "pixel_format": "rgb",
                },
                "sampler": {"type": "independent", "sample_count": spp},
            },
            "emitter": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
            "medium": mitsuba_medium(name, volray),
            "cube": {
                "type": "cube",
                "bsdf": {"type": "null"},
                "interior": {"type": "ref", "id": "medium"},
            },
        }
    )
    cpu, wall = time.process_time(), time.perf_counter()
    image = np.array(mi.render(scene, spp=spp), dtype=np.float32)[..., :3]
    return image, time.process_time() - cpu, time.perf_counter() - wall


def volray_render(name, spp, volray, threads):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / f"{name}.pfm"
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        wall = time.perf_counter()
        subprocess.run(
            [
                volray, "render", str(BENCH / f"{name}.toml"), "--spp", str(spp),
                "--threads", str(threads), "--output", str(out), "--quiet",
            ],
            check=True,
        )
        wall = time.perf_counter() - wall
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return read_pfm(out), cpu, wall


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--volray", default=str(ROOT / "target" / "release" / "volray"))
    parser.add_argument("--scenes", nargs="+", default=["box", "dense"])
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args()
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    ensure_dense(args.volray)
    rows = []
    print(f"Mitsuba {mi.__version__} scalar_rgb against volray, {SIZE}x{SIZE}, {args.spp} spp")
    print(f"{'scene':<6} {'mitsuba cpu s':>13} {'volray cpu s':>12} {'ratio':>7} "
          f"{'mean radiance':>13} {'rel. diff':>10} {'diff / se':>9}")
    for name in args.scenes:
        mi_image, mi_cpu, mi_wall = mitsuba_render(name, args.spp, args.volray)
        vr_image, vr_cpu, vr_wall = volray_render(name, args.spp, args.volray, args.threads)
        if mi_image.shape != vr_image.shape:
            sys.exit(f"{name}: image shapes differ: {mi_image.shape} vs {vr_image.shape}")
        diff = (vr_image - mi_image).mean(axis=2).ravel()
        mean = float(mi_image.mean())
        se = float(diff.std(ddof=1) / np.sqrt(diff.size))
        row = {
            "scene": name,
            "spp": args.spp,
            "mitsuba_cpu_s": mi_cpu,
            "mitsuba_wall_s": mi_wall,
            "volray_cpu_s": vr_cpu,
            "volray_wall_s": vr_wall,
            "cpu_ratio": mi_cpu / vr_cpu,
            "mitsuba_mean": mean,
            "volray_mean": float(vr_image.mean()),
            "mean_difference": float(diff.mean()),
            "standard_error": se,
        }
        rows.append(row)
        print(f"{name:<6} {mi_cpu:>13.2f} {vr_cpu:>12.2f} {mi_cpu / vr_cpu:>6.1f}x "
              f"{mean:>13.5f} {diff.mean() / mean:>+10.5f} {diff.mean() / se:>+9.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
