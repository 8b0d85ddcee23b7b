"""Fixtures of the viewer's end-to-end tests: the `volray serve` process on a free port and a
headless Chromium (Debian's `chromium`, driven by Playwright)."""

import json
import os
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[4]
SHARED = REPO.parent / "shared" / "data"


def volray_binary() -> str:
    path = os.environ.get("VOLRAY_CLI", str(REPO / "target" / "release" / "volray"))
    if not Path(path).exists():
        pytest.exit(f"{path} is missing: build it with `cargo build --release` (or set VOLRAY_CLI)")
    return path


class Server:
    """A running `volray serve`, its address and its `/status`."""

    def __init__(self, scene, *args):
        self.proc = subprocess.Popen(
            [volray_binary(), "serve", str(scene), "--port", "0", "--threads", "2", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        line = self.proc.stdout.readline()
        if not line.startswith("volray serve: "):
            self.proc.kill()
            raise RuntimeError(f"the server did not start: {line!r} {self.proc.stderr.read()}")
        self.url = line.split(": ", 1)[1].strip()
        rest = self.url.split("//", 1)[1].split("/", 1)[0]
        self.host, port = rest.rsplit(":", 1)
        self.port = int(port)
        self.token = self.url.split("token=", 1)[1] if "token=" in self.url else None

    def status(self):
        url = f"http://127.0.0.1:{self.port}/status" + (f"?token={self.token}" if self.token else "")
        with urllib.request.urlopen(url, timeout=5) as r:
            return json.load(r)

    def raw(self, request: bytes, timeout=5.0) -> bytes:
        """Sends raw bytes and returns the whole answer (for requests no client library sends)."""
        with socket.create_connection(("127.0.0.1", self.port), timeout=timeout) as s:
            s.sendall(request)
            chunks = []
            while True:
                try:
                    b = s.recv(65536)
                except socket.timeout:
                    break
                if not b:
                    break
                chunks.append(b)
        return b"".join(chunks)

    def alive(self):
        return self.proc.poll() is None

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()


@pytest.fixture
def serve():
    servers = []

    def start(scene, *args):
        s = Server(scene, *args)
        servers.append(s)
        return s

    yield start
    for s in servers:
        s.stop()


@pytest.fixture(scope="session")
def browser():
    from playwright.sync_api import sync_playwright

    executable = shutil.which("chromium") or shutil.which("chromium-browser")
    if executable is None:
        pytest.exit("chromium is missing: apt install chromium (the browser tests drive it)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture
def context(browser):
    # The page's policy forbids eval; Playwright's waits evaluate strings, so the test context
    # bypasses it (the page itself never evaluates strings).
    c = browser.new_context(viewport={"width": 852, "height": 540}, bypass_csp=True, accept_downloads=True)
    yield c
    c.close()


def wait_final(page, after_seq=0, timeout=30000):
    """Waits for a final frame of a view newer than `after_seq`; fails at once with the
    server's message when it reports an error for such a view instead."""
    page.wait_for_function(
        f"""window.volray && ((window.volray.lastFinal && window.volray.lastFinal.seq > {after_seq})
            || (window.volray.lastError && window.volray.lastError.seq > {after_seq}))""",
        timeout=timeout,
    )
    error = page.evaluate("window.volray.lastError")
    assert not (error and error["seq"] > after_seq), f"the server reported: {error}"
    return page.evaluate("window.volray.lastFinal.seq")


def drag(page, points):
    """Presses the mouse at the first of `points`, moves through the rest a frame (16 ms)
    apart, and lets go."""
    page.mouse.move(*points[0])
    page.mouse.down()
    for p in points[1:]:
        page.mouse.move(*p)
        page.wait_for_timeout(16)
    page.mouse.up()


def canvas_pixels(page):
    """Every fourth pixel of the view as RGBA bytes, and the view's size."""
    return page.evaluate(
        """() => { const c = document.getElementById('frame');
                   const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                   const out = [];
                   for (let i = 0; i < d.length; i += 16) out.push(d[i], d[i + 1], d[i + 2], d[i + 3]);
                   return {w: c.width, h: c.height, data: out}; }"""
    )
