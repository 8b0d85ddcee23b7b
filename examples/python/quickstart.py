"""volray from Python: numpy arrays to pictures. Run after `pip install ./crates/volray-py`:

    python examples/python/quickstart.py --out pictures

It writes, from numpy arrays made or read here:
  blob.png     a quick look at an array (volray.show)
  head.png     the README's CT head: the shipped raw slices read with numpy, self-shadowed,
               cut away, over a floor (the same image as `volray render examples/head.toml`)
  mip.png      the head as a maximum intensity projection
  shadows.png  a field lit by a point light, casting its shadow on a floor
  scatter.png  the field as a scattering medium under a sky, path traced
  orbit.gif    a turntable of the head (only when imageio is installed)
"""

import argparse
import os
from pathlib import Path

import numpy as np
import volray

HERE = Path(__file__).resolve().parent
HEAD_RAW = HERE.parent / "data" / "headsq_quarter_64x64x93_int16_le.raw"


def head_volume(**settings) -> volray.Volume:
    """The CT head: 93 slices of 64 x 64, int16, read as a (z, y, x) array, z flipped so the
    crown is up; 3.2 x 3.2 mm pixels, 1.5 mm slices; a box 2 units across centred at 0."""
    slices = np.fromfile(HEAD_RAW, dtype="<i2").reshape(93, 64, 64)[::-1]
    return volray.Volume(
        slices,
        spacing=(1.5, 3.2, 3.2),  # (z, y, x), as the array's axes
        center=(0.0, 0.0, 0.0),
        size=2.0,
        **settings,
    )


def head_scene(size=(512, 512)) -> volray.Scene:
    """examples/head.toml, built in code."""
    volume = head_volume(
        transfer="ct-skin-bone",
        cell_step=0.25,
        shading="phong-shadowed",
        ambient=0.25,
        diffuse=0.75,
        specular=0.35,
        shininess=24,
        clip=[[1.0, -1.0, 0.0, 0.0]],  # cut away the front right quarter
    )
    return volray.Scene(
        [volume],
        camera=volray.Camera(eye=(2.6, -3.6, 1.6), lookat=(0.0, 0.0, -0.05), up=(0, 0, 1), fov=36),
        lights=[volray.Light.point((4.0, -1.0, 3.5))],
        materials=[volray.Material("floor", "lambert", diffuse=[0.55, 0.5, 0.45])],
        surfaces=[volray.Surface.plane((0.0, 0.0, -0.72), (0.0, 0.0, 1.0), material="floor")],
        background=(0.05, 0.06, 0.09),
        ambient=(0.15, 0.15, 0.15),
        size=size,
    )


def field(n=96) -> np.ndarray:
    """A smooth field on [-1, 1]^3: two lobes and a ring, float32, (z, y, x)."""
    z, y, x = np.mgrid[-1 : 1 : n * 1j, -1 : 1 : n * 1j, -1 : 1 : n * 1j]
    lobes = np.exp(-12 * (x * x + y * y + (z - 0.35) ** 2)) + np.exp(-12 * (x * x + y * y + (z + 0.35) ** 2))
    ring = np.exp(-60 * (np.sqrt(x * x + y * y) - 0.6) ** 2 - 40 * z * z)
    return (lobes + 0.8 * ring).astype(np.float32)


def field_transfer() -> volray.TransferFunction:
    return volray.TransferFunction.from_points(
        values=[0.0, 0.15, 0.5, 1.0],
        colors=[(0.0, 0.0, 0.0), (0.1, 0.3, 0.9), (0.9, 0.5, 0.1), (1.0, 0.95, 0.8)],
        attenuation=[0.0, 1.0, 6.0, 20.0],
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="pictures", help="folder for the pictures")
    parser.add_argument("--size", type=int, default=512, help="image width and height")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    size = (args.size, args.size)

    # 1. A quick look at an array: framed camera, headlight, a preset.
    volray.show(field(), preset="fire", size=size).save(out / "blob.png")

    # 2. The README's head, from numpy.
    scene = head_scene(size)
    volray.Image(scene.render(progress=None)).save(out / "head.png")

    # 3. The same slices as a maximum intensity projection.
    mip = volray.Scene([head_volume(transfer="grey", mode="mip")], size=size)
    volray.Image(mip.render()).save(out / "mip.png")

    # 4. Shadows: the field over a floor under a point light.
    lit = volray.Volume(field(), spacing=(2 / 95,) * 3, origin=(-1, -1, -1), transfer=field_transfer(),
                        shading="phong-shadowed")
    floor = volray.Material("floor", "lambert", diffuse=[0.6, 0.6, 0.6])
    camera = volray.Camera(eye=(2.8, -3.4, 1.8), lookat=(0, 0, -0.3), up=(0, 0, 1), fov=38)
    shadows = volray.Scene(
        [lit], camera=camera, lights=[volray.Light.point((2.5, -1.0, 3.5), (1.4, 1.4, 1.4))],
        materials=[floor], surfaces=[volray.Surface.plane((0, 0, -1.05), (0, 0, 1), "floor")],
        background=(0.04, 0.04, 0.06), size=size,
    )
    volray.Image(shadows.render()).save(out / "shadows.png")

    # 5. Scattering: the field as a participating medium under a sun and sky, path traced.
    medium = volray.Volume(field(), spacing=(2 / 95,) * 3, origin=(-1, -1, -1), transfer=field_transfer(),
                           shading="scatter", albedo=0.95, g=0.4, density_scale=10.0)
    dark_floor = volray.Material("floor", "lambert", diffuse=[0.3, 0.3, 0.3])
    sky = {"kind": "sky", "up": [0, 0, 1], "zenith": [0.1, 0.18, 0.4], "horizon": [0.35, 0.38, 0.45],
           "ground": [0.2, 0.19, 0.17]}
    scatter = volray.Scene(
        [medium], camera=camera, lights=[volray.Light.directional((-0.5, 0.4, -1.0), (1.6, 1.5, 1.35))],
        materials=[dark_floor], surfaces=[volray.Surface.plane((0, 0, -1.05), (0, 0, 1), "floor")],
        environment=sky, path={"spp": 32, "max_depth": 32}, size=size,
    )
    volray.Image(scatter.render()).save(out / "scatter.png")

    # 6. A turntable, written with imageio when it is installed.
    try:
        volray.write_orbit(head_scene((192, 192)), out / "orbit.gif", n=24)
    except volray.VolrayError as e:
        print(f"skipped orbit.gif: {e}")

    for name in sorted(os.listdir(out)):
        print(out / name)


if __name__ == "__main__":
    main()
