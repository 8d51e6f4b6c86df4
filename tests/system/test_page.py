"""A run's page, index.html (issue 35), opened as a person opens it: from file://, with no
network, in headless Chromium (Debian's, which `make test` installs; Playwright drives it).
Every file it names is there, nothing it loads comes from elsewhere, no console error, the
video's metadata loads, every picture decodes, the 3-D view draws the models (a pixel test on
a screenshot) and plays (two screenshots differ)."""

from __future__ import annotations

import html.parser
import time
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pytest

from mukade.jobs.runner.cli import main
from mukade.names import PAGE
from mukade.render.images import read_image
from mukade.report.page import VIEWER

CHROMIUM = Path("/usr/bin/chromium")
#: headless Chromium on a machine without a GPU or a network: WebGL by SwiftShader, and none
#: of the browser's own connections (each would be refused)
FLAGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


class _Links(html.parser.HTMLParser):
    """Every src and href of a page."""

    def __init__(self):
        super().__init__()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.links += [v for k, v in attrs if k in ("src", "href") and v]


def links(page: Path) -> list[str]:
    parser = _Links()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser.links


@pytest.fixture(scope="module")
def run(module_job, tmp_path_factory, llvm_variant):
    job = module_job("plots.enabled=true", "job.duration=2.0")
    out = tmp_path_factory.mktemp("page") / "run"
    assert main(["run", str(job), "--out", str(out), "--variant", llvm_variant,
                 "--export-animation", "-q"]) == 0
    return out


def test_every_file_the_page_names_is_there(run):
    page = run / PAGE
    names = links(page)
    local = [n for n in names if not n.startswith("#") and not urlparse(n).scheme]
    assert {"video.mp4", "figure.png", "animation.glb", "manifest.json",
            "plots/distance.svg", "contact_sheet.png"} <= set(local)
    for name in local:
        assert (run / unquote(name)).is_file(), name
    # a page that loads nothing from the network: every src is the run's own
    assert not [n for n in names if urlparse(n).scheme in ("http", "https") and
                f'src="{n}"' in page.read_text()]
    manifest = (run / "manifest.json").read_text()
    assert f'"path": "{PAGE}"' in manifest               # the run's own file, listed


def test_a_run_page_in_chromium(run):
    if not CHROMIUM.exists():
        pytest.skip(f"no {CHROMIUM}: `make test` installs Debian's Chromium (apt-get, as root)")
    if not VIEWER.is_file():
        pytest.skip(f"no {VIEWER}: `make viewer` builds the 3-D viewer")
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=FLAGS)
        try:
            page = browser.new_page(viewport={"width": 1100, "height": 900})
            problems, requests = [], []
            page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            page.on("requestfailed", lambda r: problems.append(f"failed: {r.url}"))
            page.goto((run / PAGE).as_uri())
            page.wait_for_function("document.body.dataset.view === 'playing'", timeout=60000)
            page.wait_for_function("document.querySelector('video').readyState >= 1",
                                   timeout=30000)
            assert abs(page.evaluate("document.querySelector('video').duration") - 2.0) < 0.15
            broken = page.evaluate("[...document.images].filter(i => !(i.complete && "
                                   "i.naturalWidth > 0)).map(i => i.src)")
            assert broken == []
            view = page.locator("#view")
            view.scroll_into_view_if_needed()
            first = _pixels(view.screenshot(), run / "first.png")
            time.sleep(0.8)
            second = _pixels(view.screenshot(), run / "second.png")
        finally:
            browser.close()
    assert problems == []
    assert all(urlparse(u).scheme in ("file", "data", "blob") for u in requests), requests
    # not blank: the ground, its lines and two coloured models make many colours and contrast
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 200
    assert first.std() > 0.05
    # the models walk: the frames differ (the camera follows them, the ground lines move)
    assert np.abs(first - second).mean() > 1e-3


def _pixels(png: bytes, path: Path) -> np.ndarray:
    path.write_bytes(png)
    return read_image(path)[..., :3]
