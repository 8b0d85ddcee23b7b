"""The cost of the Python call: `Scene.render` wall time against the library's own render time
(`render_into`, timed inside the extension) on the Marschner-Lobb workload (bench/mlobb.toml,
512x512, 256^3 u8). Frames alternate nothing else; the ratio is per frame, so machine noise
that slows a whole frame cancels.

    python crates/volray-py/bench/overhead.py [--frames 20] [--threads N]
"""

import argparse
import statistics
import subprocess
import time
from pathlib import Path

import volray

REPO = Path(__file__).resolve().parents[3]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--cli", default=str(REPO / "target/release/volray"))
    args = parser.parse_args()
    data = REPO / "bench/data/mlobb_256.nrrd"
    if not data.exists():
        data.parent.mkdir(exist_ok=True)
        subprocess.run([args.cli, "generate", "marschner-lobb", "-o", str(data)], check=True)
    scene = volray.Scene.load(REPO / "bench/mlobb.toml")
    built = scene.build()
    scene.render(threads=args.threads)  # warm: light grids, caches, page faults
    overheads, walls, libs = [], [], []
    for _ in range(args.frames):
        start = time.perf_counter()
        scene.render(threads=args.threads)
        wall = time.perf_counter() - start
        lib = built.last_render_seconds
        walls.append(wall)
        libs.append(lib)
        overheads.append((wall - lib) / lib)
    overheads.sort()
    print(f"frames {args.frames}, library median {statistics.median(libs) * 1e3:.1f} ms, "
          f"call median {statistics.median(walls) * 1e3:.1f} ms")
    print(f"overhead of the Python call: median {statistics.median(overheads) * 100:.2f} %, "
          f"range {overheads[0] * 100:.2f} .. {overheads[-1] * 100:.2f} %")


if __name__ == "__main__":
    main()
