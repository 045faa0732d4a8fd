"""The target pipeline: retarget, then filter; invalid frames yield nothing and skip the filter."""

from __future__ import annotations

import math

import pytest

from protocol import Mode
from teleop_server.errors import RetargetError
from teleop_server.filter import MovingAverage
from teleop_server.pipeline import TargetPipeline
from teleop_server.retarget import RetargetConfig, Retargeter
from tests.test_retarget import pose

HALF_PI = math.pi / 2
SIDE = pose(left_hand=(0.0, 0.8, 0.0))
"""q = (pi/2, 0, -pi/2, 0, 0, 0) (test_retarget: arm out to the side)."""
FORWARD = pose(left_hand=(0.6, 0.0, 0.0))
"""q = (0, 0, -pi/2, 0, 0, 0) (hand straight ahead of the neck)."""
LOST = pose(neck=None, left_hand=(0.0, 0.2, 0.6))
"""No neck: the tracker lost the operator."""


def test_modes_map_to_packet_modes() -> None:
    assert TargetPipeline(RetargetConfig(mode="joints")).mode is Mode.JOINTS
    assert TargetPipeline(RetargetConfig(mode="ik")).mode is Mode.CARTESIAN


def test_joint_values_are_filtered() -> None:
    """Window 2: side pose then forward pose -> q1 = (pi/2 + 0) / 2 = pi/4; q3 stays -pi/2."""
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=2)
    first = pipeline.process(SIDE)
    assert first == (Mode.JOINTS, pytest.approx((HALF_PI, 0.0, -HALF_PI, 0.0, 0.0, 0.0)))
    second = pipeline.process(FORWARD)
    assert second == (Mode.JOINTS, pytest.approx((HALF_PI / 2, 0.0, -HALF_PI, 0.0, 0.0, 0.0)))


def test_invalid_frame_yields_nothing_and_does_not_enter_the_filter() -> None:
    """Window 2: SIDE, LOST, FORWARD -> the last output is mean(SIDE, FORWARD), q1 = pi/4; had
    LOST entered the filter, it would be FORWARD's own or a mean with held values."""
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=2)
    pipeline.process(SIDE)
    assert pipeline.process(LOST) is None
    result = pipeline.process(FORWARD)
    assert result is not None
    assert result[1][0] == pytest.approx(HALF_PI / 2)


def test_window_one_passes_the_raw_values_through() -> None:
    frames = [SIDE, FORWARD, pose(neck_shift=(0.1, 0.0, 0.0), left_hand=(0.0, 0.2, 0.6))]
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=1)
    raw = Retargeter(RetargetConfig(mode="joints"))
    for frame in frames:
        assert pipeline.process(frame) == (Mode.JOINTS, raw.step(frame))


def test_default_window_is_twenty_and_matches_a_separate_filter() -> None:
    config = RetargetConfig(mode="ik")
    pipeline = TargetPipeline(config)
    raw = Retargeter(config)
    reference = MovingAverage(20)
    for k in range(30):
        frame = pose(neck_shift=(0.01 * k, 0.0, 0.0), left_hand=(0.3, 0.2, 0.01 * k))
        values = raw.step(frame)
        assert values is not None
        assert pipeline.process(frame) == (Mode.CARTESIAN, reference.push(values))


def test_bad_window_is_rejected() -> None:
    with pytest.raises(RetargetError):
        TargetPipeline(RetargetConfig(mode="joints"), filter_window=0)


def test_reset_forgets_the_calibration_and_the_filter() -> None:
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=5)
    pipeline.process(SIDE)
    pipeline.reset()
    stepped = pose(neck_shift=(0.2, 0.0, 0.0), left_hand=(0.6, 0.0, 0.0))
    assert pipeline.process(stepped) == (Mode.JOINTS, pytest.approx((0, 0, -HALF_PI, 0, 0, 0)))
