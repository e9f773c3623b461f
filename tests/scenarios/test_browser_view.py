"""``sea view --web`` in a real headless browser (issue 11, item 7).

A quick passivity run makes a recording; ``sea view --web --port 0`` serves Rerun's web
viewer on 127.0.0.1; Debian's chromium, driven by Playwright (``executable_path``: its
own browser download is not reachable here), opens it with the GPU off (WebGL on
SwiftShader).  Asserted on screenshots: every view name of the blueprint is drawn
(found by tesseract OCR) and each view has drawn content, not only its background (the
series' coloured lines, the actuator's colours).  ``.ci/run`` installs chromium,
tesseract and the ``[browser]`` extra; the test is skipped only where they are missing.
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEWPORT = dict(width=1600, height=1000)
#: A pixel is drawn content when its colour is saturated: the viewer's background, text,
#: grid and frames are grey; the series lines and the actuator are coloured.
SATURATION = 60
MIN_COLOURED = 40


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl")


@pytest.fixture(scope="module")
def browser_ready():
    pytest.importorskip("playwright.sync_api", reason="the [browser] extra (playwright) is not installed")
    if not os.access(CHROMIUM, os.X_OK) or shutil.which("tesseract") is None:
        pytest.skip("needs Debian's chromium and tesseract-ocr (make test installs both as root)")


@pytest.fixture(scope="module")
def passivity_recording(tmp_path_factory, browser_ready):
    out = tmp_path_factory.mktemp("view") / "passivity"
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "passivity", "--quick", "--feedforward",
                        "none,analytic", "--guard", "none", "--strikes", "3", "--sequences", "1", "--out", str(out)],
                       env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


def _serve(out: Path):
    p = subprocess.Popen([sys.executable, "-m", "scenarios.cli", "view", "--web", "--port", "0", str(out)],
                         env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         start_new_session=True)
    deadline = time.monotonic() + 60
    for line in p.stdout:
        m = re.search(r"connect at (http://127\.0\.0\.1:\d+\S*)", line)
        if m:
            return p, m.group(1)
        if time.monotonic() > deadline:
            break
    os.killpg(p.pid, signal.SIGTERM)
    pytest.fail("sea view --web printed no address")


def _ocr_words(png: Path) -> list[tuple[str, float, float]]:
    """(word, x, y) in screenshot pixels: inverted (dark theme), upscaled 2x, sparse text."""
    from PIL import Image, ImageOps

    im = ImageOps.invert(Image.open(png).convert("L"))
    big = png.with_suffix(".ocr.png")
    im.resize((im.width * 2, im.height * 2), Image.LANCZOS).save(big)
    tsv = subprocess.run(["tesseract", str(big), "-", "--psm", "11", "tsv"], capture_output=True, text=True,
                         timeout=120).stdout
    words = []
    for row in tsv.splitlines()[1:]:
        f = row.split("\t")
        if len(f) == 12 and f[11].strip() and float(f[10]) > 30:
            words.append((f[11].strip(), int(f[6]) / 2, int(f[7]) / 2))
    return words


def _find_titles(words, titles) -> dict[str, tuple[float, float]]:
    """Each view title's position: its first word, case-sensitive (the legends say "power",
    the view "Power"), the right-most match (the view's tab, not the blueprint tree or the
    streams list on the left)."""
    found = {}
    for title in titles:
        key = title.split()[0]
        hits = [(x, y) for w, x, y in words if w.rstrip("/") == key]
        if hits:
            found[title] = max(hits)
    return found


def _coloured(img: np.ndarray, x0, x1, y0, y1) -> int:
    region = img[int(y0):int(y1), int(x0):int(x1), :3].astype(int)
    return int(np.sum(region.max(axis=2) - region.min(axis=2) > SATURATION))


def _drawn(shot: Path, found: dict) -> dict:
    """Coloured pixels per view of a screenshot, views located by their OCR'd titles."""
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB"))
    series = sorted((y, x, t) for t, (x, y) in found.items() if t != "Actuator")
    counts = {}
    for k, (y, x, t) in enumerate(series):
        y_end = series[k + 1][0] - 8 if k + 1 < len(series) else y + 90
        # the right part of the plot: the legend (coloured dots) sits at its left
        counts[t] = _coloured(img, x + 180, x + 480, y + 15, y_end)
    if "Actuator" in found:
        ax, ay = found["Actuator"]
        counts["Actuator"] = _coloured(img, ax - 60, ax + 320, ay + 20, ay + 600)  # the link and the rotor
    return counts


def _complete(found: dict, counts: dict, titles) -> bool:
    return (len(found) == len(titles) and counts.get("Actuator", 0) >= 10 * MIN_COLOURED
            and all(n >= MIN_COLOURED for t, n in counts.items() if t != "Actuator"))


def test_the_web_viewer_draws_every_view_of_the_blueprint(passivity_recording, tmp_path):
    from playwright.sync_api import sync_playwright

    from scenarios.report.blueprint import view_titles
    from scenarios.report.rrd_format import scalar_paths

    titles = view_titles(scalar_paths(passivity_recording / "recording.rrd"))
    assert len(titles) == 8  # Actuator, the four physical groups, storage, actuator_power, feedforward
    server, url = _serve(passivity_recording)
    t0 = time.monotonic()
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
            page = browser.new_page(viewport=VIEWPORT)
            page.goto(url)
            found, counts, shot = {}, {}, tmp_path / "viewer.png"
            # the titles may be drawn before the series are (seen in a loaded CI run):
            # wait until every view has content, not only its name
            while time.monotonic() - t0 < 240 and not _complete(found, counts, titles):
                time.sleep(3)
                page.screenshot(path=str(shot), timeout=120_000)  # a loaded machine renders slowly
                found = _find_titles(_ocr_words(shot), titles)
                counts = _drawn(shot, found)
            browser.close()
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)
    assert sorted(found) == sorted(titles), f"view names not drawn: {sorted(set(titles) - set(found))}"
    for t, n in counts.items():
        if t != "Actuator":
            assert n >= MIN_COLOURED, f"view {t!r}: {n} coloured pixels, nothing drawn"
    assert counts["Actuator"] >= 10 * MIN_COLOURED
