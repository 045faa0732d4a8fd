"""`teleop-view` in a real browser: the pair (synthetic operator, client with --state-port) and the
view as real processes, the page loaded twice by headless Chromium; the robot is drawn and moves;
the NAO (`nao-client`, ``--robot nao``) is drawn.

Chromium is Debian's ``chromium`` (`.ci/run` installs it). Outside CI (``CI`` unset) the test
skips when no Chromium is found; in CI it must run.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.conftest import ProcessGroup, free_port
from tests.test_view import start_pair, start_view

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
SCREENSHOT_TIMEOUT_S = 120.0
WINDOW = (900, 600)
VIRTUAL_TIME_MS = 6000
"""Page time Chromium lets pass before the screenshot: the scene arrives over the websocket."""
ROBOT_PIXELS_MIN = 800
"""The robot (Comau blue) covers far more than this at the view's camera: not a blank page."""
MOVED_PIXELS_MIN = 150
"""Pixels that are robot in one screenshot and not in the other: the robot moved."""
NAO_PIXELS_MIN = 800
"""The NAO's orange arms cover more than this at the view's camera, scaled to its height."""
"""Pixels that are robot in one screenshot and not in the other: the robot moved."""


def _chromium() -> str | None:
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def _screenshot(chromium: str, url: str, out: Path, profile: Path) -> None:
    """Chromium's own --screenshot (no driver needed); as root it needs --no-sandbox."""
    done = subprocess.run(
        [
            chromium,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            f"--user-data-dir={profile}",
            f"--window-size={WINDOW[0]},{WINDOW[1]}",
            f"--virtual-time-budget={VIRTUAL_TIME_MS}",
            f"--screenshot={out}",
            url,
        ],
        capture_output=True,
        timeout=SCREENSHOT_TIMEOUT_S,
        check=False,
    )
    assert out.exists(), done.stderr.decode(errors="replace")[-2000:]


def robot_mask(path: Path) -> np.ndarray:
    """Pixels of the robot's Comau blue (URDF rgba 0.05 0.25 0.60, shaded by the lights)."""
    rgb = np.asarray(Image.open(path).convert("RGB")).astype(np.int16)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (b > 90) & (b - r > 60) & (b - g > 30)


@pytest.mark.slow
def test_the_page_draws_the_robot_and_it_moves(processes: ProcessGroup, tmp_path: Path) -> None:
    chromium = _chromium()
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set and no Chromium was found (.ci/run installs Debian's chromium)")
        pytest.skip("no Chromium found (apt-get install chromium); CI runs this test")
    _, state_port = start_pair(processes, tmp_path)
    view_port = free_port()
    start_view(processes, state_port, view_port)
    url = f"http://127.0.0.1:{view_port}/"
    with urllib.request.urlopen(url, timeout=10) as page:
        assert page.status == 200
    shots = []
    for index in range(2):
        shot = tmp_path / f"view_{index}.png"
        _screenshot(chromium, url, shot, tmp_path / f"profile_{index}")
        shots.append(robot_mask(shot))
        time.sleep(1.0)
    first, second = shots
    assert first.sum() > ROBOT_PIXELS_MIN, "the robot is not drawn in the first screenshot"
    assert second.sum() > ROBOT_PIXELS_MIN, "the robot is not drawn in the second screenshot"
    assert np.count_nonzero(first ^ second) > MOVED_PIXELS_MIN, "the robot did not move"


def nao_arm_mask(path: Path) -> np.ndarray:
    """Pixels of the NAO's orange (URDF rgba 1.0 0.42 0.04, shaded by the lights)."""
    rgb = np.asarray(Image.open(path).convert("RGB")).astype(np.int16)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 120) & (r - g > 50) & (g - b > 20)


@pytest.mark.slow
def test_the_page_draws_the_nao(processes: ProcessGroup, tmp_path: Path) -> None:
    """`teleop-view --robot nao` against `nao-client`: the NAO's URDF (its orange arms) drawn."""
    chromium = _chromium()
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set and no Chromium was found (.ci/run installs Debian's chromium)")
        pytest.skip("no Chromium found (apt-get install chromium); CI runs this test")
    _, state_port = start_pair(processes, tmp_path, robot="nao")
    view_port = free_port()
    start_view(processes, state_port, view_port, "--robot", "nao")
    shot = tmp_path / "nao.png"
    _screenshot(chromium, f"http://127.0.0.1:{view_port}/", shot, tmp_path / "profile")
    assert nao_arm_mask(shot).sum() > NAO_PIXELS_MIN, "the NAO is not drawn"
    assert robot_mask(shot).sum() < NAO_PIXELS_MIN, "a Comau is drawn"
