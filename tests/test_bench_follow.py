"""`benchmarks/bench_follow.py` runs end to end and prints its tables: the values sent, the bound,
the live pair (two real processes, a few seconds each) and glass to robot (a video)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
SCRIPT = REPO_ROOT / "benchmarks" / "bench_follow.py"
RUN_TIMEOUT_S = 600


def _row(out: str, *cells: str) -> list[str]:
    """The cells of the first table row whose leading cells are `cells`."""
    for line in out.splitlines():
        parts = [part.strip() for part in line.strip().strip("|").split("|")]
        if parts[: len(cells)] == list(cells):
            return parts
    raise AssertionError(f"no row {cells} in:\n{out}")


@pytest.mark.slow
def test_the_benchmark_prints_every_table_and_the_robot_follows() -> None:
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--live-s", "4"],
        capture_output=True, text=True, timeout=RUN_TIMEOUT_S, cwd=REPO_ROOT, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    out = done.stdout
    for title in ("## Values sent", "## Bound", "## Live", "## Glass to robot"):
        assert title in out
    # Unfiltered, the mapping is exact outside the bands: p50 of both errors 0.
    for source in ("synthetic", "mocap"):
        cells = _row(out, source, "none", "no")
        assert cells[3].startswith("0.00/") and cells[4].startswith("0.00/"), cells
    # Live, the measured robot follows the operator: its reach RMS is degrees, not the
    # inverted mapping's 124-130°.
    for source in ("synthetic", "mocap"):
        cells = _row(out, source)
        reach_rms = float(_row(out.split("## Live", 1)[1], source)[3])
        assert reach_rms < 30.0, cells
    glass = _row(out, "| **glass to robot**, joint 2 (ms) p50 / p95".strip("| "))
    assert re.fullmatch(r"\d+ / \d+", glass[1]), glass
