#!/usr/bin/env python3
"""Workload 1 (Marschner-Lobb, 512x512) rendered by VTK and by volray in one run.

Not part of CI. `bench/compare_vtk.sh` installs VTK 9.7.2 and numpy into a virtual environment
under target/ and runs this script; offscreen rendering through EGL on a machine without a
display also needs Debian's `libegl1 libegl-mesa0 libgl1-mesa-dri`. By hand, after
`cargo build --release`, from the repository root:

    python3 bench/compare_vtk.py [--frames 7] [--threads 2] [--rounds 1]

It prints the median frame time (frames 2..N) of VTK's vtkFixedPointVolumeRayCastMapper, shaded
and unshaded, of volray (`volray bench`, same run), their ratio, and the PSNR of volray's
unshaded image against VTK's GPU mapper (trilinear, per-sample gradients) and against the
fixed-point mapper. Both renderers use the same conventions: voxel (x,y,z) at world (x,y,z),
the camera of bench/mlobb.toml, opacity per unit length with unit distance 1 voxel, colours
written to the image as they are (no sRGB curve), black background.

With `--rounds R` the two renderers take turns R times (VTK, then volray, then VTK ...), each
round's ratios are printed and so is their median: on a shared machine whose load changes
within a minute, a ratio of timings taken side by side is steadier than one of timings taken
a minute apart.
"""
import argparse, json, math, os, statistics, subprocess, sys, tempfile, time

import numpy as np
import vtk
from vtk.util import numpy_support

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
N = 256
SIZE = 512
OPACITY = [(0, 0), (0.42, 0), (0.5, 0.5), (0.58, 0), (0.8, 0), (1, 0.05)]
COLOR = [(0, (0.23, 0.30, 0.75)), (0.5, (0.87, 0.87, 0.87)), (1, (0.71, 0.02, 0.15))]


def marschner_lobb(n):
    c = -1.0 + 2.0 * np.arange(n) / (n - 1)
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    r = np.sqrt(x * x + y * y)
    rho = np.cos(2 * np.pi * 6.0 * np.cos(np.pi * r / 2))
    v = (1 - np.sin(np.pi * z / 2) + 0.25 * (1 + rho)) / (2 * 1.25)
    return np.clip(np.round(255 * v), 0, 255).astype(np.uint8)


def camera_position():
    c = 127.5
    radius = 255 * math.sqrt(3) / 2
    d = radius / math.sin(math.radians(15))
    el = az = math.radians(30)
    return (c + d * math.cos(el) * math.cos(az), c + d * math.cos(el) * math.sin(az), c + d * math.sin(el))


def make_image(data):
    image = vtk.vtkImageData()
    image.SetDimensions(N, N, N)
    image.SetSpacing(1, 1, 1)
    image.SetOrigin(0, 0, 0)
    arr = numpy_support.numpy_to_vtk(data.ravel(order="C"), deep=True, array_type=vtk.VTK_UNSIGNED_CHAR)
    image.GetPointData().SetScalars(arr)
    return image


def volume_property(shade):
    otf = vtk.vtkPiecewiseFunction()
    for s, a in OPACITY:
        otf.AddPoint(255 * s, a)
    ctf = vtk.vtkColorTransferFunction()
    ctf.SetColorSpaceToRGB()
    for s, rgb in COLOR:
        ctf.AddRGBPoint(255 * s, *rgb)
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetColor(ctf)
    prop.SetInterpolationTypeToLinear()
    prop.SetShade(1 if shade else 0)
    prop.SetAmbient(0.2)
    prop.SetDiffuse(0.7)
    prop.SetSpecular(0.3)
    prop.SetSpecularPower(10)
    return prop


def render_vtk(image, mapper, shade, frames):
    mapper.SetInputData(image)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(volume_property(shade))
    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(SIZE, SIZE)
    win.AddRenderer(ren)
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(127.5, 127.5, 127.5)
    cam.SetPosition(*camera_position())
    cam.SetViewUp(0, 0, 1)
    cam.SetViewAngle(30)
    ren.ResetCameraClippingRange()
    times = []
    for _ in range(frames):
        t0 = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t0)
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    out = grab.GetOutput()
    w, h, _ = out.GetDimensions()
    pix = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 3)[::-1]
    return statistics.median(times[1:]) if frames > 1 else times[0], pix


def fixed_point_mapper():
    m = vtk.vtkFixedPointVolumeRayCastMapper()
    m.SetSampleDistance(0.5)
    m.SetInteractiveSampleDistance(0.5)
    m.AutoAdjustSampleDistancesOff()
    m.SetImageSampleDistance(1.0)
    m.SetMinimumImageSampleDistance(1.0)
    m.SetMaximumImageSampleDistance(1.0)
    return m


def gpu_mapper():
    m = vtk.vtkOpenGLGPUVolumeRayCastMapper()
    m.SetSampleDistance(0.5)
    m.AutoAdjustSampleDistancesOff()
    return m


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4").reshape(h, w, 3)
    return data[::-1]


def psnr(a, b):
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


def save_png(path, pix):
    img = vtk.vtkImageData()
    h, w, _ = pix.shape
    img.SetDimensions(w, h, 1)
    img.GetPointData().SetScalars(numpy_support.numpy_to_vtk(pix[::-1].reshape(-1, 3).copy(), deep=True, array_type=vtk.VTK_UNSIGNED_CHAR))
    wr = vtk.vtkPNGWriter()
    wr.SetFileName(path)
    wr.SetInputData(img)
    wr.Write()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "compare_vtk"))
    args = ap.parse_args()
    if args.rounds < 1 or args.frames < 2:
        ap.error("--rounds must be at least 1 and --frames at least 2")
    os.makedirs(args.out, exist_ok=True)
    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(args.threads)
    volray = os.path.join(ROOT, "target", "release", "volray")

    data = marschner_lobb(N)
    image = make_image(data)
    js = os.path.join(args.out, "volray_bench.json")
    print(f"threads {args.threads}, median of frames 2..{args.frames}")
    shaded_ratios, unshaded_ratios = [], []
    for r in range(args.rounds):
        fp_shaded, fp_shaded_pix = render_vtk(image, fixed_point_mapper(), True, args.frames)
        fp_unshaded, fp_unshaded_pix = render_vtk(image, fixed_point_mapper(), False, args.frames)
        subprocess.run([volray, "bench", "mlobb", "mlobb-unshaded", "--frames", str(args.frames - 1), "--reference-frames", "0", "--threads", str(args.threads), "--json", js, "--bench-dir", os.path.join(ROOT, "bench")], check=True, stdout=subprocess.DEVNULL)
        rows = {row["workload"]: row for row in json.load(open(js))}
        vs, vu = rows["mlobb"]["median_ms"] / 1e3, rows["mlobb-unshaded"]["median_ms"] / 1e3
        shaded_ratios.append(vs / fp_shaded)
        unshaded_ratios.append(vu / fp_unshaded)
        print(f"round {r + 1}")
        print(f"VTK fixed point shaded   {fp_shaded * 1e3:8.1f} ms   volray {vs * 1e3:8.1f} ms   volray/VTK {vs / fp_shaded:.3f}")
        print(f"VTK fixed point unshaded {fp_unshaded * 1e3:8.1f} ms   volray {vu * 1e3:8.1f} ms   volray/VTK {vu / fp_unshaded:.3f}")
    if args.rounds > 1:
        print(f"median of {args.rounds} rounds: volray/VTK {statistics.median(shaded_ratios):.3f} shaded, {statistics.median(unshaded_ratios):.3f} unshaded")
    gpu_unshaded, gpu_pix = render_vtk(image, gpu_mapper(), False, 3)
    for name, pix in [("vtk_fixed_point_shaded", fp_shaded_pix), ("vtk_fixed_point_unshaded", fp_unshaded_pix), ("vtk_gpu_unshaded", gpu_pix)]:
        save_png(os.path.join(args.out, name + ".png"), pix)

    pfm = os.path.join(args.out, "volray_unshaded.pfm")
    subprocess.run([volray, "render", os.path.join(ROOT, "bench", "mlobb-unshaded.toml"), "-o", pfm, "--quiet", "--threads", str(args.threads)], check=True)
    ours = np.clip(np.round(read_pfm(pfm) * 255), 0, 255).astype(np.uint8)
    save_png(os.path.join(args.out, "volray_unshaded.png"), ours)

    print(f"VTK GPU mapper (Mesa llvmpipe) unshaded {gpu_unshaded * 1e3:.1f} ms")
    print(f"PSNR volray unshaded vs VTK GPU unshaded:         {psnr(ours, gpu_pix):.2f} dB")
    print(f"PSNR volray unshaded vs VTK fixed point unshaded: {psnr(ours, fp_unshaded_pix):.2f} dB")
    print(f"PSNR VTK fixed point vs VTK GPU (unshaded):       {psnr(fp_unshaded_pix, gpu_pix):.2f} dB")
    print(f"images in {args.out}")


if __name__ == "__main__":
    sys.exit(main())
