"""`teleop-demo --robot nao`: its usage errors and the NAO figures of a run on made-up data (the
demo end to end, its video and MCAP: `tests/test_nao_visual.py`)."""

from __future__ import annotations

import numpy as np
import pytest

from measurement.demo import cli as demo
from measurement.demo import pair as demo_pair
from measurement.demo.nao_run import (
    NAO_DEMO_COMMANDS,
    imitation_lag,
    reference_angles,
    spoken_counts,
    walk_summary,
)
from teleop_server.nao.commands import load_commands

MOCAP = demo_pair.source_spec(demo_pair.BUNDLED_MOCAP)


def test_nao_demo_refuses_ik_mode(capsys: pytest.CaptureFixture[str]) -> None:
    assert demo.main(["--robot", "nao", "--mode", "ik"]) == 2
    assert "--mode does not apply" in capsys.readouterr().err


def test_the_bundled_spoken_script_loads_and_has_repeats() -> None:
    lines = load_commands(NAO_DEMO_COMMANDS)
    answers = [line.command() for line in lines]
    assert answers[0] is not None and answers.count(None) == 2


def test_lag_of_a_delayed_copy_is_its_delay() -> None:
    """Frames every 33 ms; the 'measured' arms are the reference 150 ms late."""
    period_s = 0.01
    frames = 90
    frame_ns = (np.arange(frames) * 33_333_333).astype(np.int64)
    ref = reference_angles(MOCAP, frames)
    tick_ns = (np.arange(300) * 10_000_000).astype(np.int64)
    index = np.searchsorted(frame_ns, tick_ns - 150_000_000, side="right") - 1
    meas = ref[np.clip(index, 0, None)]
    lag = imitation_lag(
        source=MOCAP, frame_ns=frame_ns, tick_ns=tick_ns, meas=meas, period_s=period_s
    )
    assert lag is not None and lag.lag_ms == pytest.approx(150.0, abs=10.0)


def test_walk_summary_and_spoken_counts() -> None:
    t = np.arange(5) * 0.01
    walk = {
        "walk_vx": np.array([0, 0, 0.05, 0.05, 0]),
        "walk_vy": np.zeros(5),
        "walk_omega": np.zeros(5),
        "posture": np.array([0, 1, 1, 1, 1.0]),
        "base_x": np.array([0, 0, 0.0005, 0.001, 0.001]),
        "base_y": np.zeros(5),
        "base_yaw": np.zeros(5),
    }
    got = walk_summary(t, walk)
    assert got["distance_m"] == pytest.approx(0.001)
    assert got["command_changes"] == 3
    assert got["standing_s"] == pytest.approx(0.04)
    log = "x INFO nao: heard 'altxatu' (confidence 1.00): stand_up\n"
    log += "x INFO nao: heard 'kaixo' (confidence 1.00) at 1.00 s: repeat\n"
    assert spoken_counts(log) == {"obeyed": 1, "repeat": 1}
