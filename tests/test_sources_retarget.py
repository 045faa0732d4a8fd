"""Sources through the real retargeter: the synthetic operator exercises every remapped joint,
and the bundled recording gives valid targets in both modes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.sources import DEFAULT_BVH_PATH, open_source
from teleop_server.sources.recordings.synthetic import CYCLE_S

SENSIBLE_RANGES_DEG = {
    # q1: the hand around the neck, from across the body (-45) to behind the shoulder (+135)
    "q1": 180.0,
    # q2: a step of up to half a metre towards or away from the camera: asin(0.5 / 0.59) = +-58
    "q2": 116.0,
    # q3: the robot's axis 3 range, -170..0
    "q3": 170.0,
    # q4: the hand's turn about the robot's forearm
    "q4": 180.0,
    # q5: wrist flexion and extension, -90..90
    "q5": 180.0,
}
SWEEP_FRACTION = 0.4


@pytest.mark.parametrize("arm", ["left", "right"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_synthetic_cycle_sweeps_every_remapped_joint(seed: int, arm: str) -> None:
    source = open_source("synthetic", duration_s=CYCLE_S, rate_hz=30.0, seed=seed)
    retargeter = Retargeter(RetargetConfig.model_validate({"mode": "joints", "arm": arm}))
    values = [retargeter.step(frame) for frame in source.frames()]
    assert all(v is not None for v in values)
    q = np.degrees(np.array(values))
    assert np.all(np.isfinite(q))
    for i, (name, range_deg) in enumerate(SENSIBLE_RANGES_DEG.items()):
        span = np.ptp(q[:, i])
        assert span >= SWEEP_FRACTION * range_deg, f"{name} sweeps only {span:.0f} deg"
    assert np.all(q[:, 5] == 0.0)  # joint 6 is not remapped


def test_synthetic_start_is_the_calibration_pose() -> None:
    """Frame 0 is the rest pose: joint 2 starts at 0 (neck at neck_0)."""
    frame = next(open_source("synthetic").frames())
    values = Retargeter(RetargetConfig(mode="joints")).step(frame)
    assert values is not None
    assert values[1] == 0.0


@pytest.mark.parametrize("mode", ["joints", "ik"])
def test_bundled_bvh_gives_valid_targets_for_every_frame(mode: str) -> None:
    retargeter = Retargeter(RetargetConfig.model_validate({"mode": mode}))
    values = [retargeter.step(frame) for frame in open_source(str(DEFAULT_BVH_PATH)).frames()]
    assert len(values) == 455
    assert all(v is not None and len(v) == 6 for v in values)
    array = np.array(values)
    assert np.all(np.isfinite(array))
    if mode == "joints":
        # standing at rest with the arms down: joint 2 at its calibration value
        assert array[0, 1] == 0.0
        assert np.all(np.abs(array[:, :3]) <= math.pi + 1e-12)
        assert np.all(np.abs(array[:, 3]) <= math.radians(210.0) + 1e-12)  # joint 4's stroke
        assert np.all(np.abs(array[:, 4]) <= math.radians(130.0) + 1e-12)  # joint 5's
    else:
        # the hand in front of the robot's base: x = 1000 X + 2000 with X = -z about -2.3 m
        assert -600.0 < array[0, 0] < 0.0
        assert array[0, 1] > 0.0  # the left hand is at +Y (operator's left): y = 1000 Y
