"""The viewer end to end: `volray serve` and its page in a headless Chromium."""

import json
import statistics
import subprocess
import time

import pytest
import math

from conftest import REPO, SHARED, canvas_pixels, drag, volray_binary, wait_final

HEAD = REPO / "examples" / "head.toml"


def open_page(context, server):
    page = context.new_page()
    page.goto(server.url)
    return page


def test_the_page_shows_its_first_frame_within_a_second(serve, context):
    server = serve(HEAD)
    page = open_page(context, server)
    page.wait_for_function("window.volray.frames >= 1", timeout=10000)
    # From the navigation's start, in the page's own clock.
    first = page.evaluate("window.volray.firstFrameAt")
    assert first < 1000, f"first frame after {first:.0f} ms"
    wait_final(page)
    pixels = canvas_pixels(page)
    grey = pixels["data"][0::4]
    assert statistics.pstdev(grey) > 10, "the frame is not a blank picture"


def test_a_drag_turns_the_camera_and_changes_the_picture(serve, context):
    server = serve(HEAD)
    page = open_page(context, server)
    seq = wait_final(page)
    before = canvas_pixels(page)
    eye = page.evaluate("window.volray.camera.eye")
    box = page.locator("#view").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    drag(page, [(x + 12 * i, y + 3 * i) for i in range(11)])
    wait_final(page, seq)
    after = canvas_pixels(page)
    assert page.evaluate("window.volray.camera.eye") != eye
    assert page.evaluate("window.volray.drafts") >= 2
    assert mean_difference(before, after) > 2.0


def test_moving_an_opacity_point_changes_the_picture(serve, context):
    server = serve(HEAD)
    page = open_page(context, server)
    seq = wait_final(page)
    before = canvas_pixels(page)
    handles = page.evaluate("window.volray.editor.handles()")
    points = page.evaluate("window.volray.editor.points")
    # The most opaque point, dragged to the bottom: that tissue turns transparent.
    i = max(range(len(points)), key=lambda k: points[k][4])
    hx, hy = handles[i]
    tf = page.locator("#tf").bounding_box()
    bottom = tf["y"] + tf["height"] - 20
    drag(page, [(hx, hy + (bottom - hy) * k / 5) for k in range(6)])
    wait_final(page, seq)
    moved = page.evaluate("window.volray.editor.points")
    assert min(p[4] for p in moved) < points[i][4] * 0.2
    page.screenshot(path=str(REPO / "target" / "viewer-opacity.png"))
    # Frames of one view are the same bytes every time: any difference is the edit's.
    assert mean_difference(before, canvas_pixels(page)) > 0.2


def test_a_saved_scene_renders_the_final_frame(serve, context, tmp_path):
    server = serve(HEAD)
    page = open_page(context, server)
    seq = wait_final(page)
    # A changed view, so the saved file carries more than the scene as it was.
    page.select_option("#mode", "mip")
    seq = wait_final(page, seq)
    final = bytes(page.evaluate("Array.from(window.volray.lastFinal.png)"))
    with page.expect_download() as download:
        page.click("#save")
    saved = tmp_path / "saved.toml"
    download.value.save_as(saved)
    text = saved.read_text()
    assert 'mode = "mip"' in text
    out = tmp_path / "cli.png"
    subprocess.run([volray_binary(), "render", str(saved), "-o", str(out), "--quiet"], check=True)
    assert out.read_bytes() == final, "the CLI's PNG differs from the final frame's"


def test_two_tabs_render_at_once_each_its_own_view(serve, context):
    server = serve(HEAD)
    a, b = open_page(context, server), open_page(context, server)
    wait_final(a)
    seq_b = wait_final(b)
    assert server.status()["pages"] == 2
    frames_b = b.evaluate("window.volray.frames")
    a.select_option("#mode", "mip")
    wait_final(a, 1)
    b.select_option("#mode", "minip")
    wait_final(b, seq_b)
    assert a.evaluate("window.volray.last.seq") >= 2
    assert b.evaluate("window.volray.frames") > frames_b
    assert mean_difference(canvas_pixels(a), canvas_pixels(b)) > 2.0


def test_a_closed_tab_cancels_its_render(serve, context):
    # A path-traced cloud at many samples per pixel: the final render lasts long enough to
    # be cut short.
    cloud = REPO / "examples" / "cloud.toml"
    server = serve(cloud)
    page = open_page(context, server)
    page.wait_for_function("window.volray.drafts >= 1", timeout=30000)
    deadline = time.monotonic() + 10
    while server.status()["rendering"] == 0:
        assert time.monotonic() < deadline, "no final render started"
        time.sleep(0.05)
    cancelled = server.status()["cancelled"]
    page.close()
    deadline = time.monotonic() + 5
    while True:
        status = server.status()
        if status["rendering"] == 0 and status["pages"] == 0:
            break
        assert time.monotonic() < deadline, f"the render went on: {status}"
        time.sleep(0.05)
    assert status["cancelled"] > cancelled


def test_memory_stays_flat_over_many_frames(serve, context):
    server = serve(HEAD)
    page = open_page(context, server)
    wait_final(page)

    box = page.locator("#view").bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)

    def views(n):
        # Wheel steps in and out as fast as the page takes them; the server cancels what the
        # next one makes stale, and renders the last one to full quality.
        for k in range(n):
            frames = page.evaluate("window.volray.frames")
            page.mouse.wheel(0, 40 if k % 2 else -40)
            page.wait_for_function(f"window.volray.frames > {frames}", timeout=10000)
        wait_final(page, page.evaluate("window.volray.seq") - 1)

    views(40)
    warm = server.status()["rss_bytes"]
    views(200)
    status = server.status()
    grown = status["rss_bytes"] - warm
    print(f"\nserver RSS after warm-up {warm / 2**20:.1f} MiB, after 200 more views "
          f"{status['rss_bytes'] / 2**20:.1f} MiB ({status['frames']} frames)")
    assert grown < 16 * 2**20, f"the server grew by {grown / 2**20:.1f} MiB"


def mean_difference(a, b):
    assert (a["w"], a["h"]) == (b["w"], b["h"])
    return sum(abs(x - y) for x, y in zip(a["data"], b["data"])) / len(a["data"])


@pytest.mark.skipif(not (SHARED / "cthead_256x256x113_uint16_be.raw").exists(),
                    reason="the CT head is in ../shared/data (CI has it)")
def test_interaction_figures_on_the_ct_head(serve, context, tmp_path):
    """Updates per second while dragging, latency from input to the first frame of the new
    view, time to the full-quality frame: measured, printed and written for the docs (not
    asserted: timing claims live in benchmarks)."""
    server = serve(REPO / "bench" / "cthead.toml")
    page = context.new_page()
    page.set_viewport_size({"width": 512 + 341, "height": 512 + 25})
    page.goto(server.url)
    seq = wait_final(page)
    size = page.evaluate("[window.volray.lastFinal.seq, window.volray.last.width, window.volray.last.height]")
    box = page.locator("#view").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.evaluate("window.volray.latencies = []")
    drafts = page.evaluate("window.volray.drafts")
    page.mouse.move(x, y)
    page.mouse.down()
    start = time.monotonic()
    i = 0
    while time.monotonic() - start < 4.0:
        i += 1
        page.mouse.move(x + 120 * math.sin(i / 20), y + 20 * math.cos(i / 30))
        page.wait_for_timeout(16)
    seconds = time.monotonic() - start
    during = page.evaluate("window.volray.drafts") - drafts
    latencies = page.evaluate("window.volray.latencies")
    released = time.monotonic()
    page.mouse.up()
    wait_final(page, seq)
    to_final = time.monotonic() - released
    figures = {
        "full_size": size[1:],
        "updates_per_second": during / seconds,
        "latency_ms_median": statistics.median(latencies) if latencies else None,
        "latency_ms_p90": sorted(latencies)[int(0.9 * (len(latencies) - 1))] if latencies else None,
        "release_to_final_s": to_final,
        "final_render_ms": page.evaluate("window.volray.last.render_ms"),
        "draft_render_ms_median": statistics.median(page.evaluate("window.volray.draftMs")),
        "draft_size": page.evaluate("[window.volray.lastDraft.width, window.volray.lastDraft.height]"),
    }
    print("\nviewer figures, CT head:", json.dumps(figures))
    (REPO / "target").mkdir(exist_ok=True)
    (REPO / "target" / "viewer-figures.json").write_text(json.dumps(figures, indent=1))
    assert during > 0 and latencies


def test_a_volume_file_is_framed_as_volray_view_frames_it(serve, context):
    server = serve(REPO / "examples" / "data" / "hydrogen.nrrd")
    page = open_page(context, server)
    wait_final(page)
    hello = page.evaluate("window.volray.hello")
    assert hello["volume"]["histogram"] and hello["camera"]["fov"] == 30
    grey = canvas_pixels(page)["data"][0::4]
    assert statistics.pstdev(grey) > 5, "the framed volume shows"


def test_a_preset_replaces_the_points_and_the_picture(serve, context):
    server = serve(HEAD)
    page = open_page(context, server)
    seq = wait_final(page)
    before = canvas_pixels(page)
    points = page.evaluate("window.volray.editor.points")
    page.select_option("#preset", "ct-bone-hu")
    seq = wait_final(page, seq)
    assert page.evaluate("window.volray.editor.points") != points
    assert mean_difference(before, canvas_pixels(page)) > 0.2


def test_every_control_renders_a_final_frame(serve, context):
    server = serve(HEAD)
    page = open_page(context, server)
    seq = wait_final(page)
    pictures = [canvas_pixels(page)]
    steps = [("#shadows", "exact"), ("#clip-axis", "z"), ("#step", "1.5"), ("#shading", "emission"),
             ("#mode", "average"), ("#mode", "composite"), ("#shading", "scatter")]
    for control, value in steps:
        if control == "#step":
            # The step of a path-traced volume is unused (tracking samples free flights), so
            # it is changed while the volume is ray cast.
            page.locator(control).fill(value)
            page.locator(control).dispatch_event("change")
        else:
            page.select_option(control, value)
        seq = wait_final(page, seq, timeout=60000)
        pictures.append(canvas_pixels(page))
    assert page.evaluate("window.volray.errors") == []
    for (control, value), a, b in zip(steps, pictures, pictures[1:]):
        assert mean_difference(a, b) > 0.05, f"{control} = {value}"


def test_touch_orbits_with_one_finger_and_zooms_with_two(serve, browser):
    server = serve(HEAD)
    context = browser.new_context(viewport={"width": 852, "height": 540}, bypass_csp=True, has_touch=True)
    try:
        page = context.new_page()
        page.goto(server.url)
        seq = wait_final(page)
        cdp = context.new_cdp_session(page)
        box = page.locator("#view").bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2

        def touch(kind, points):
            cdp.send("Input.dispatchTouchEvent",
                     {"type": kind, "touchPoints": [{"x": px, "y": py, "id": i} for i, (px, py) in enumerate(points)]})

        eye = page.evaluate("window.volray.camera.eye")
        touch("touchStart", [(x, y)])
        for k in range(1, 8):
            touch("touchMove", [(x + 15 * k, y)])
            page.wait_for_timeout(16)
        touch("touchEnd", [])
        seq = wait_final(page, seq)
        turned = page.evaluate("window.volray.camera.eye")
        assert turned != eye

        distance = "Math.hypot(...window.volray.camera.eye.map((e, i) => e - window.volray.camera.lookat[i]))"
        before = page.evaluate(distance)
        touch("touchStart", [(x - 20, y), (x + 20, y)])
        for k in range(1, 8):
            touch("touchMove", [(x - 20 - 10 * k, y), (x + 20 + 10 * k, y)])
            page.wait_for_timeout(16)
        touch("touchEnd", [])
        wait_final(page, seq)
        # Fingers spread apart: the camera comes closer.
        assert page.evaluate(distance) < before * 0.8
    finally:
        context.close()
