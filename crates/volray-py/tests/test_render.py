"""Python renders equal the CLI's, read numpy memory in place and behave as a Python library
should: the GIL released, Ctrl-C honoured, progress reported, errors named, no leaks."""

import _thread
import os
import subprocess
import threading
import time

import numpy as np
import pytest
import volray
from conftest import REPO, blob, read_pfm


def phong_scene(array, **settings) -> volray.Scene:
    tf = volray.TransferFunction.from_points(
        [(0.0, 0.0, 0.0, 0.0, 0.0), (0.3, 0.9, 0.5, 0.2, 0.0), (1.0, 1.0, 1.0, 0.9, 0.15)]
    )
    volume = volray.Volume(array, spacing=(1.0, 1.0, 1.0), transfer=tf, shading="phong", **settings)
    return volray.Scene([volume], size=(48, 40))


def cli_render(volray_cli, scene_file, out, *args):
    result = subprocess.run(
        [volray_cli, "render", str(scene_file), "-o", str(out), *args],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    return read_pfm(out)


def test_a_numpy_scene_renders_as_the_cli_renders_its_saved_file(tmp_path, volray_cli):
    scene = phong_scene(blob(24))
    image = scene.render()
    assert image.shape == (40, 48, 4) and image.dtype == np.float32
    assert image[..., :3].max() > 0.1, "the volume shows"
    scene.to_toml(tmp_path / "scene.toml")
    assert (tmp_path / "scene.volume0.npy").exists()
    cli = cli_render(volray_cli, tmp_path / "scene.toml", tmp_path / "cli.pfm")
    assert np.abs(cli - image[..., :3]).max() <= 1e-6
    assert np.all(image[..., 3] == 1.0)


def test_a_loaded_scene_file_renders_as_the_cli_renders_it(tmp_path, volray_cli):
    example = REPO / "examples" / "hydrogen.toml"
    scene = volray.Scene.load(example)
    image = scene.render(40, 32)
    cli = cli_render(volray_cli, example, tmp_path / "h.pfm", "--width", "40", "--height", "32")
    assert np.abs(cli - image[..., :3]).max() <= 1e-6
    saved = tmp_path / "copy" / "hydrogen.toml"
    saved.parent.mkdir()
    scene.to_toml(saved)
    again = cli_render(volray_cli, saved, tmp_path / "h2.pfm", "--width", "40", "--height", "32")
    assert np.array_equal(again, cli)


def test_a_loaded_volume_renders_as_its_file(tmp_path, volray_cli):
    volume = volray.load(REPO / "examples" / "data" / "hydrogen.nrrd", "fire", shading="emission")
    assert volume.array.dtype.name in volray.VOXEL_DTYPES and volume.array.shape == (64, 64, 64)
    assert volume.data_address == volume.array.ctypes.data
    scene = volray.Scene([volume], size=(32, 32))
    image = scene.render()
    scene.to_toml(tmp_path / "v.toml")
    cli = cli_render(volray_cli, tmp_path / "v.toml", tmp_path / "v.pfm")
    assert np.abs(cli - image[..., :3]).max() <= 1e-6


def test_a_contiguous_array_is_read_in_place():
    for dtype in (np.uint8, np.uint16, np.int16, np.float32):
        array = blob(16, dtype)
        volume = volray.Volume(array)
        assert volume.data_address == array.ctypes.data, dtype
    fortran = np.asfortranarray(blob(16).transpose(2, 1, 0))  # (x, y, z), x fastest in memory
    assert volray.Volume(fortran, order="xyz").data_address == fortran.ctypes.data


def test_other_arrays_are_copied_once_and_render_the_same():
    array = blob(16)
    strided = np.ascontiguousarray(np.repeat(array, 2, axis=2))[:, :, ::2]
    assert not strided.flags.c_contiguous
    copied = volray.Volume(strided)
    assert copied.data_address != strided.ctypes.data
    same = phong_scene(array).render()
    assert np.array_equal(phong_scene(strided).render(), same)
    xyz = volray.Volume(array.transpose(2, 1, 0).copy(), order="xyz")
    assert xyz.shape_xyz == (16, 16, 16)
    as_f64 = phong_scene(array.astype(np.float64)).render()
    assert np.abs(as_f64 - same).max() < 1e-5


def test_the_volume_reads_changes_made_through_the_array():
    array = blob(20)
    scene = phong_scene(array)
    before = scene.render()
    array[:, :, :10] = 0.0  # through the memory the volume reads
    seen = scene.render()
    assert np.abs(seen - before).max() > 0.05, "the render reads the array itself"
    scene.volumes[0].modified()
    rebuilt = scene.render()
    fresh = phong_scene(array.copy()).render()
    assert np.array_equal(rebuilt, fresh)


def test_the_gil_is_released_while_rendering():
    scene = phong_scene(blob(48))
    scene.render(16, 16)  # built before timing
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1

    worker = threading.Thread(target=count)
    worker.start()
    start = time.perf_counter()
    renders = 0
    while time.perf_counter() - start < 0.5:
        scene.render(160, 160, threads=1)
        renders += 1
    stop.set()
    worker.join()
    # A thread that kept the GIL would leave the counter near zero (it runs only between
    # renders' Python lines); released, it counts for the whole half second.
    assert counter[0] > 100_000, (counter[0], renders)


def test_ctrl_c_stops_a_long_render_within_a_second():
    scatter = volray.Volume(blob(32), shading="scatter", density_scale=40.0)
    scene = volray.Scene([scatter], size=(256, 256), path={"spp": 4096, "max_depth": 64})
    scene.build()
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        scene.render()
    elapsed = time.perf_counter() - start
    timer.join()
    assert elapsed < 0.3 + 1.0, elapsed


def test_progress_is_reported_up_to_one():
    seen = []
    phong_scene(blob(32)).render(200, 200, progress=seen.append)
    assert seen and seen[-1] == 1.0
    assert all(0.0 <= f <= 1.0 for f in seen) and seen == sorted(seen)


def test_an_exception_in_progress_stops_the_render():
    def fail(fraction):
        raise RuntimeError("stop here")

    scatter = volray.Volume(blob(32), shading="scatter", density_scale=40.0)
    scene = volray.Scene([scatter], size=(256, 256), path={"spp": 4096})
    start = time.perf_counter()
    with pytest.raises(RuntimeError, match="stop here"):
        scene.render(progress=fail)
    assert time.perf_counter() - start < 5.0


def test_one_and_two_threads_give_the_same_bytes():
    scene = phong_scene(blob(24))
    assert np.array_equal(scene.render(threads=1), scene.render(threads=2))


@pytest.mark.parametrize(
    "make, names",
    [
        (lambda: volray.Volume(np.zeros((4, 4))), "array"),
        (lambda: volray.Volume(np.zeros((1, 4, 4))), "array"),
        (lambda: volray.Volume("not an array"), "array"),
        (lambda: volray.Volume(blob(8), order="yxz"), "order"),
        (lambda: volray.Volume(blob(8), spacing=(1, 0, 1)), "spacing"),
        (lambda: volray.Volume(blob(8), spacing=(1, 1)), "spacing"),
        (lambda: volray.Volume(blob(8), origin=(0, float("nan"), 0)), "origin"),
        (lambda: volray.Volume(blob(8), shading="phongg"), "shading"),
        (lambda: volray.Volume(blob(8), colour=1), "colour"),
        (lambda: volray.Volume(blob(8), cell_step=-1), "cell_step"),
        (lambda: volray.Volume(blob(8), mode="mipp"), "mode"),
        (lambda: volray.Volume(blob(8), clip=[[0, 0, 0, 1]]), "clip"),
        (lambda: volray.Volume(blob(8), transfer="no-such-preset"), "no-such-preset"),
        (lambda: volray.TransferFunction.from_points([(1, 1, 1, 1, 1), (0, 1, 1, 1, 1)]), "colormap"),
        (lambda: volray.TransferFunction.from_points([(0, 1, 1)]), "points"),
        (lambda: volray.TransferFunction.preset("no-such"), "preset"),
        (lambda: volray.Camera((0, 0, 1), (0, 0, 1)).__class__(eye=(0, 0), lookat=(0, 0, 0)), "camera.eye"),
        (lambda: phong_scene(blob(8)).render(0, 10), "width"),
        (lambda: phong_scene(blob(8)).render(10, 10, spp=0), "spp"),
        (lambda: phong_scene(blob(8)).render(10, 10, threads=-1), "threads"),
        (lambda: phong_scene(blob(8)).render(10, 10, progress=3), "progress"),
        (lambda: volray.Scene([blob(8)]), "volumes[0]"),
        (lambda: volray.Scene([volray.Volume(blob(8))], camera=volray.Camera((1, 1, 1), (1, 1, 1))).render(8, 8), "camera"),
        (lambda: list(volray.orbit(phong_scene(blob(8)), 0)), "n"),
        (lambda: volray.to_srgb8(np.zeros((4, 4, 3), np.float32)), "image"),
        (lambda: volray.Volume.hypertexture("sphere(0.7", resolution=(8, 8, 8)), "density"),
        (lambda: volray.Volume.hypertexture("sphere(0.7)", min=(0, 0, 0), max=(0, 1, 1)), "max"),
        (lambda: volray.Volume.hypertexture("sphere(0.7)", shading="glossy"), "shading"),
        (lambda: volray.Scene([volray.Volume(blob(8))], lights=[volray.Light("spot")]).render(8, 8), "light[0].kind"),
        (lambda: volray.Scene([volray.Volume(blob(8))], surfaces=[volray.Surface.sphere((0, 0, 0), 1, "nope")]).render(8, 8), "object[0].material"),
        (lambda: volray.Scene([volray.Volume(blob(8), iso_material=["gold"], mode="isosurface", iso=[0.5])]).render(8, 8), "iso_material"),
        (lambda: volray.Scene([volray.Volume(blob(8))], path={"spp": 0}).render(8, 8), "path.spp"),
    ],
)
def test_every_bad_argument_raises_naming_it(make, names):
    with pytest.raises(ValueError) as raised:
        make()
    assert names in str(raised.value)
    assert isinstance(raised.value, volray.VolrayError)


def test_a_bad_setting_assigned_later_raises_and_keeps_the_old_one():
    volume = volray.Volume(blob(8), shading="phong")
    with pytest.raises(ValueError, match="shading"):
        volume.shading = "glossy"
    assert volume.shading == "phong"
    volume.shading = "emission"
    assert volume.shading == "emission"
    with pytest.raises(AttributeError, match="colour"):
        volume.colour = 3


def test_missing_files_raise_file_not_found():
    with pytest.raises(FileNotFoundError, match="nowhere.nrrd"):
        volray.load("nowhere.nrrd")
    with pytest.raises(FileNotFoundError, match="nowhere.toml"):
        volray.Scene.load("nowhere.toml")
    with pytest.raises(FileNotFoundError):
        volray.TransferFunction.from_file("nowhere.txt")


def test_a_damaged_file_raises_a_volray_error(tmp_path):
    bad = tmp_path / "bad.nrrd"
    bad.write_bytes(b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n\x00\x01")
    with pytest.raises(volray.VolrayError, match="bad.nrrd"):
        volray.load(bad)


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="reads Linux /proc for memory")
def test_a_thousand_renders_do_not_grow_memory():
    array = blob(16)
    scene = phong_scene(array)
    refs = __import__("sys").getrefcount(array)
    for _ in range(100):
        scene.render(16, 16)
    base = rss_bytes()
    for i in range(1000):
        scene.render(16, 16)
        if i % 100 == 0:
            scene.volumes[0].modified()  # rebuilds too
    grown = rss_bytes() - base
    assert grown < 8 << 20, f"memory grew by {grown} bytes over 1000 renders"
    del scene
    assert __import__("sys").getrefcount(array) <= refs


def test_show_frames_the_volume_and_displays_as_png(tmp_path):
    image = volray.show(blob(24), preset="fire", size=(64, 48))
    assert image.shape == (48, 64, 4)
    png = image._repr_png_()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    rgb = np.asarray(image)[..., :3]
    # Framed: the volume covers the centre, the corners are background.
    assert rgb[24, 32].max() > 0.05 and rgb[0, 0].max() == 0.0
    image.save(tmp_path / "look.png")
    assert (tmp_path / "look.png").read_bytes() == png


def test_orbit_turns_the_camera_as_the_cli_does():
    scene = phong_scene(blob(24))
    frames = list(volray.orbit(scene, 4))
    assert len(frames) == 4
    assert np.array_equal(frames[0], scene.render())
    assert np.abs(frames[1] - frames[0]).max() > 0.01


def test_srgb8_matches_the_cli_png_encoding():
    pixels = np.array([[[0.0, 0.5, 1.0, 1.0], [0.25, 0.1, 0.0, 0.5]]], dtype=np.float32)
    out = volray.to_srgb8(pixels)
    assert out.dtype == np.uint8 and out.shape == (1, 2, 4)
    assert list(out[0, 0]) == [0, 188, 255, 255]  # sRGB(0.5) = 0.7354 -> 188
    # Straight alpha: (0.25, 0.1, 0) / 0.5 = (0.5, 0.2, 0); sRGB(0.2) = 0.4845 -> 124.
    assert list(out[0, 1]) == [188, 124, 0, 128]


def test_inline_points_equal_a_colormap_file(tmp_path):
    points = [(0.0, 0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 0.6, 0.2, 0.2)]
    (tmp_path / "tf.txt").write_text("\n".join(" ".join(str(v) for v in p) for p in points))
    inline = volray.Scene([volray.Volume(blob(16), transfer=points)], size=(24, 24)).render()
    filed = volray.Scene(
        [volray.Volume(blob(16), transfer=volray.TransferFunction.from_file(tmp_path / "tf.txt"))],
        size=(24, 24),
    ).render()
    assert np.array_equal(inline, filed)


def test_every_setting_name_is_a_scene_key():
    for key in volray.SETTINGS:
        with pytest.raises(ValueError) as raised:
            volray.Volume(blob(8), **{key: object()})
        assert "unknown setting" not in str(raised.value), key


def test_the_readme_head_built_from_numpy_equals_the_cli_render(tmp_path, volray_cli):
    import importlib.util

    spec = importlib.util.spec_from_file_location("quickstart", REPO / "examples/python/quickstart.py")
    quickstart = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(quickstart)
    scene = quickstart.head_scene((96, 80))
    image = scene.render()
    cli = cli_render(
        volray_cli, REPO / "examples/head.toml", tmp_path / "head.pfm", "--width", "96", "--height", "80"
    )
    assert np.abs(cli - image[..., :3]).max() <= 1e-6
    assert image[..., :3].std() > 0.02, "not a flat image"


def test_presets_of_every_family_and_hypertextures_render():
    field = blob(24)
    for transfer, values in (
        (volray.TransferFunction.preset("fire"), field),
        (volray.TransferFunction.preset("paraview:Viridis", range=(0, 1), opacity=[(0, 0), (1, 8)]), field),
        # Slicer's presets are in absolute values (MR intensities here), per millimetre.
        (volray.TransferFunction.preset("slicer:MR-Default"), field * 500),
    ):
        image = volray.Scene([volray.Volume(values, transfer=transfer)], size=(24, 24)).render()
        assert image[..., :3].max() > 0.01, transfer
    puff = volray.Volume.hypertexture(
        "smoothstep(0, 0.1, sphere(0.7))", transfer=[(0, 0, 0, 0, 0), (1, 1, 1, 1, 10)], resolution=(24, 24, 24)
    )
    image = volray.Scene([puff], size=(24, 24)).render()
    assert image[12, 12, :3].max() > 0.1 and image[0, 0, :3].max() == 0.0


def test_a_loaded_scene_takes_a_new_camera():
    scene = volray.Scene.load(REPO / "examples" / "hydrogen.toml")
    before = scene.render(24, 24)
    scene.camera = volray.Camera((0.0, 0.0, 3.0), (0.0, 0.0, 0.0))
    assert np.abs(scene.render(24, 24) - before).max() > 0.05


def test_write_orbit_writes_a_movie(tmp_path):
    pytest.importorskip("imageio", reason="write_orbit needs imageio (pip install imageio)")
    scene = phong_scene(blob(16))
    volray.write_orbit(scene, tmp_path / "turn.gif", n=3, width=24, height=20)
    assert (tmp_path / "turn.gif").read_bytes().startswith(b"GIF")


def test_two_threads_rendering_one_scene_both_finish_with_the_same_image():
    scene = phong_scene(blob(24))
    results = [None, None]

    def render(i):
        results[i] = scene.render(96, 80)

    workers = [threading.Thread(target=render, args=(i,), daemon=True) for i in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(timeout=60)
    assert not any(w.is_alive() for w in workers), "deadlocked"
    assert np.array_equal(results[0], results[1])


SHARED = REPO.parent / "shared" / "data"


@pytest.mark.skipif(not (SHARED / "dicom_ct_series").is_dir(), reason="needs ../shared/data (CI has it)")
def test_a_dicom_folder_loads_in_hounsfield_units_and_renders_as_the_cli(tmp_path, volray_cli):
    volume = volray.load(SHARED / "dicom_ct_series", "slicer:CT-Bone", shading="phong")
    assert volume.array.shape == (28, 512, 512)
    assert int(volume.array.min()) == -1024 and int(volume.array.max()) == 782
    lo, hi = volume.bounds
    assert abs((hi[2] - lo[2]) - 27 * 5.0) < 1e-3, "27 gaps of 5 mm"
    scene = volray.Scene([volume], size=(40, 32))
    image = scene.render()
    assert image[..., :3].max() > 0.05
    scene.to_toml(tmp_path / "ct.toml")
    cli = cli_render(volray_cli, tmp_path / "ct.toml", tmp_path / "ct.pfm")
    assert np.abs(cli - image[..., :3]).max() <= 1e-6


def test_an_invisible_volume_warns_as_the_cli_does():
    invisible = [(0.0, 1.0, 1.0, 1.0, 0.0), (1.0, 1.0, 1.0, 1.0, 0.0)]
    scene = volray.Scene([volray.Volume(blob(8), transfer=invisible)], size=(8, 8))
    with pytest.warns(volray.VolrayWarning, match="zero opacity"):
        scene.render()
    assert any("zero opacity" in w for w in scene.warnings)
