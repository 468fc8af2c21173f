"""mission.html seen in a real browser: headless Chromium opens the replay from disk, with no
network, and the scene draws (coloured pixels in the WebGL canvas, the recording plays, no
console errors, nothing loaded but the page itself).

Needs the Debian packages chromium and chromium-driver (``tests/install_chromium.sh``, which
.ci/run runs) and the Python package selenium (the ``test`` extra). Skipped, with the reason in
pytest's summary, only where those are missing.
"""

import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from drake_mon.viz import replay

from test_animate import write_mission

pytestmark = pytest.mark.browser

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         # WebGL without a GPU: SwiftShader, which Chromium asks for by name.
         "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--window-size=1000,700"]


def _missing():
    if CHROMIUM is None or CHROMEDRIVER is None:
        return ("Chromium could not be found (Debian packages chromium and chromium-driver; "
                "tests/install_chromium.sh installs them where apt-get can)")
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "the Python package selenium is missing (pip install -e '.[test]')"
    return None


@pytest.fixture(scope="module")
def browser():
    reason = _missing()
    if reason:
        pytest.skip(f"browser test skipped: {reason}")
    os.environ.setdefault("SE_OFFLINE", "true")  # Selenium Manager must not go online
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def _wait(driver, script, timeout=60.0):
    """Polls a JS expression until it is truthy (the page loads its data asynchronously)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = driver.execute_script(f"try {{ return {script}; }} catch (e) {{ return null; }}")
        if value:
            return value
        time.sleep(0.25)
    raise AssertionError(f"the page never satisfied: {script}")


def _canvas_pixels(driver, path):
    """The screenshot's pixels inside the WebGL canvas, as an (H, W, 3) array."""
    from PIL import Image
    driver.save_screenshot(str(path))
    rect = driver.execute_script(
        "var r = document.querySelector('canvas').getBoundingClientRect();"
        "return [r.left, r.top, r.width, r.height, window.devicePixelRatio];")
    left, top, width, height, ratio = rect
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB"))
    box = [int(round(v * ratio)) for v in (left, top, left + width, top + height)]
    return rgb[box[1]:box[3], box[0]:box[2]]


def _coloured(pixels):
    rgb = pixels.astype(int)
    return int(((rgb.max(axis=2) - rgb.min(axis=2)) > 50).sum())


def test_mission_html_renders_in_chromium(browser, tmp_path):
    directory = write_mission(tmp_path, t_final=20.0)
    page = replay.render_html(directory, directory / "mission.html", fps=2.0)
    browser.get(page.as_uri())
    assert _wait(browser, "document.querySelector('canvas') !== null")
    webgl = browser.execute_script(
        "var c = document.querySelector('canvas');"
        "return !!(c.getContext('webgl2') || c.getContext('webgl'));")
    assert webgl, "no WebGL context in the canvas"
    # The recording has arrived when the animator holds its actions.
    assert _wait(browser, "viewer.animator.actions.length > 0")
    duration = browser.execute_script(
        "return Math.max(...viewer.animator.actions.map(a => a._clip.duration));")
    assert duration == pytest.approx(20.0, abs=1.0)

    shots = {}
    for when in (0.0, 15.0):
        browser.execute_script(f"viewer.animator.pause(); viewer.animator.seek({when});")
        time.sleep(1.0)
        shots[when] = _canvas_pixels(browser, tmp_path / f"replay_{when:g}s.png")
    first, later = shots[0.0], shots[15.0]
    print(f"screenshots: {tmp_path}/replay_0s.png, replay_15s.png")

    # The scene drew: the canvas is not blank and holds coloured objects (UAVs, footprints,
    # planned paths, target); the grey grid and the white background alone have no colour.
    assert first.shape[0] > 300 and first.shape[1] > 500
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 50
    assert (np.abs(first.astype(int) - 255).sum(axis=2) > 30).mean() > 0.02
    assert _coloured(first) > 300, "no coloured pixels: the mission's objects did not draw"
    # The recording plays: the picture at 15 s differs from the one at 0 s.
    assert np.abs(later.astype(int) - first.astype(int)).sum(axis=2).astype(bool).sum() > 100

    # Nothing but the page and its inlined data was loaded: it works offline.
    resources = browser.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name);")
    remote = [r for r in resources if not r.startswith(("data:", "file:", "blob:"))]
    assert remote == []
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == [], f"console errors: {errors}"
