"""``coopadapt view`` in a real browser: headless Chromium loads the page, the robots show.

Debian's Chromium (``apt-get install chromium``; ``.ci/run`` installs it) is driven by
playwright-python with ``executable_path`` (playwright's own browser download is not used).
The assertions are on the screenshot's pixels: the robots' coloured base discs on their
sides, and the region that changes when the robots are hidden.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

import coopadapt as ca
from coopadapt.scenario import load_scenario
from coopadapt.viz.scene import ROBOT_COLOURS, RunScene

ROOT = Path(__file__).resolve().parents[1]
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _chromium() -> str:
    """Debian's Chromium, installed here if missing and possible; else the test skips."""
    found = shutil.which("chromium")
    if found:
        return found
    if os.geteuid() == 0 and shutil.which("apt-get"):
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        subprocess.run(
            ["apt-get", "install", "-y", "-q", "chromium"],
            env=env,
            capture_output=True,
            timeout=600,
            check=False,
        )
        found = shutil.which("chromium")
        if found:
            return found
    pytest.skip("Chromium is not installed and cannot be (apt-get install chromium, as root)")


@pytest.fixture(scope="module")
def viewer(tmp_path_factory):
    from coopadapt.viz.viewer import RunViewer

    data = load_scenario(ROOT / "scenarios" / "default.toml").resolved()
    data["simulation"]["duration"] = 0.04
    data["outputs"] = {"report": False, "animate": False}
    out = tmp_path_factory.mktemp("view") / "run"
    ca.simulate(load_scenario(data), out)
    running = RunViewer(RunScene.from_folder(out))
    yield running
    running.stop()
    with socket.socket() as s:  # the server is gone: its port refuses connections
        assert s.connect_ex(("127.0.0.1", running.port)) != 0


def _screenshot(page, path: Path) -> np.ndarray:
    from PIL import Image

    page.screenshot(path=str(path))
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).astype(int)


def _wait_for_scene(page, seconds: float = 30.0) -> None:
    """Wait until the page is connected and its canvas has stopped changing."""
    page.wait_for_selector("canvas", timeout=seconds * 1000)
    page.get_by_text("Connected").wait_for(timeout=seconds * 1000)
    time.sleep(3.0)  # meshes arrive and SwiftShader draws them (about 1 s measured)


def test_view_page_shows_the_robots_in_chromium(viewer, tmp_path):
    playwright = pytest.importorskip("playwright.sync_api")
    executable = _chromium()
    assert viewer.url.startswith("http://127.0.0.1:")
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch_persistent_context(  # a fresh profile folder
            str(tmp_path / "profile"),
            executable_path=executable,
            args=FLAGS,
            headless=True,
            viewport={"width": 800, "height": 600},
        )
        try:
            page = browser.new_page()
            page.goto(viewer.url)
            _wait_for_scene(page)
            shown = _screenshot(page, tmp_path / "robots.png")
            viewer.set_robots_visible(False)
            time.sleep(2.0)
            hidden = _screenshot(page, tmp_path / "hidden.png")
        finally:
            viewer.set_robots_visible(True)
            browser.close()
    scene_area = np.ones(shown.shape[:2], dtype=bool)
    scene_area[:260, 455:] = False  # viser's control panel (top right)
    scene_area[:150, :320] = False  # the browser's software-rendering notice (top left)
    changed = (np.abs(shown - hidden).sum(axis=2) > 40) & scene_area
    # measured at 800 x 600: the two Pandas change 6 % of the picture over 400 px of its
    # width; their base discs show 130 (the far one) and 1300 pixels of their colours
    assert changed.mean() > 0.02
    columns = np.flatnonzero(changed.any(axis=0))
    assert columns.max() - columns.min() > 200
    for colour in ROBOT_COLOURS[:2]:  # each robot's base disc, in its colour
        disc = np.linalg.norm(shown - 255 * np.array(colour), axis=2) < 60
        assert (disc & scene_area).sum() > 60
