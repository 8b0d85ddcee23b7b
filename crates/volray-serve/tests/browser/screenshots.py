"""Screenshots of the viewer for docs/viewer.md: the CT head with the transfer-function
editor, and the path-traced cloud while it refines. Run from the repository root after
`cargo build --release`, with playwright installed and ../shared beside the checkout:

    python crates/volray-serve/tests/browser/screenshots.py
"""

import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from conftest import REPO, Server, wait_final  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

OUT = REPO / "docs" / "images"

with sync_playwright() as p:
    browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=["--no-sandbox"])
    context = browser.new_context(viewport={"width": 1000, "height": 600}, bypass_csp=True)

    head = Server(REPO / "bench" / "cthead.toml")
    page = context.new_page()
    page.goto(head.url)
    wait_final(page)
    page.screenshot(path=str(OUT / "viewer-cthead.png"))
    head.stop()

    cloud = Server(REPO / "examples" / "cloud.toml")
    page = context.new_page()
    page.goto(cloud.url)
    page.wait_for_function(
        "window.volray.last && window.volray.last.quality === 'pass' && window.volray.last.spp >= 4",
        timeout=60000,
    )
    page.screenshot(path=str(OUT / "viewer-cloud-refining.png"))
    spp = page.evaluate("window.volray.last.spp")
    wait_final(page, timeout=300000)
    page.screenshot(path=str(OUT / "viewer-cloud-final.png"))
    cloud.stop()
    browser.close()
    print(f"wrote {OUT}/viewer-*.png (the refining cloud at {spp} spp)")
