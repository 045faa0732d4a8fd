"""The target pipeline: retarget, unwrap (joints mode), then filter; invalid frames yield nothing
and skip the filter."""

from __future__ import annotations

import itertools
import math

import pytest
from pydantic import ValidationError

from protocol import Mode
from teleop_server.comau.pipeline import TargetPipeline
from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.filters.value_filter import FilterSettings, MovingAverage
from teleop_server.skeleton import SkeletonFrame
from tests.test_retarget import pose

HALF_PI = math.pi / 2
SIDE = pose(left_hand=(0.0, 0.8, 0.0))
"""q = (-pi/2, 0, -pi/2, 0, 0, 0) (test_retarget: arm out to the side)."""
FORWARD = pose(left_hand=(0.6, 0.0, 0.0))
"""q = (0, 0, -pi/2, 0, 0, 0) (hand straight ahead of the neck)."""
LOST = pose(neck=None, left_hand=(0.0, 0.2, 0.6))
"""No neck: the tracker lost the operator."""


def test_modes_map_to_packet_modes() -> None:
    assert TargetPipeline(RetargetConfig(mode="joints")).mode is Mode.JOINTS
    assert TargetPipeline(RetargetConfig(mode="ik")).mode is Mode.CARTESIAN


def test_joint_values_are_filtered() -> None:
    """Window 2: side pose then forward pose -> q1 = (-pi/2 + 0) / 2 = -pi/4; q3 stays -pi/2."""
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=2)
    first = pipeline.process(SIDE)
    assert first == (Mode.JOINTS, pytest.approx((-HALF_PI, 0.0, -HALF_PI, 0.0, 0.0, 0.0)))
    second = pipeline.process(FORWARD)
    assert second == (Mode.JOINTS, pytest.approx((-HALF_PI / 2, 0.0, -HALF_PI, 0.0, 0.0, 0.0)))


def test_invalid_frame_yields_nothing_and_does_not_enter_the_filter() -> None:
    """Window 2: SIDE, LOST, FORWARD -> the last output is mean(SIDE, FORWARD), q1 = -pi/4; had
    LOST entered the filter, it would be FORWARD's own or a mean with held values."""
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=2)
    pipeline.process(SIDE)
    assert pipeline.process(LOST) is None
    result = pipeline.process(FORWARD)
    assert result is not None
    assert result[1][0] == pytest.approx(-HALF_PI / 2)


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


def test_the_filter_described_is_the_one_that_runs_in_the_packet_s_units() -> None:
    settings = FilterSettings(kind="one-euro")
    joints = TargetPipeline(RetargetConfig(mode="joints"), filter=settings)
    assert joints.running_filter == settings
    assert "beta=3/rad" in joints.describe_filter()
    ik = TargetPipeline(RetargetConfig(mode="ik", ik_scale_mm_per_m=500.0), filter=settings)
    assert ik.filter_settings == settings
    assert ik.running_filter.one_euro.beta == 3.0 / 500.0
    assert "beta=0.006/mm" in ik.describe_filter()


def test_bad_window_is_rejected() -> None:
    with pytest.raises(ValidationError, match="window"):
        TargetPipeline(RetargetConfig(mode="joints"), filter_window=0)


def test_reset_forgets_the_calibration_and_the_filter() -> None:
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=5)
    pipeline.process(SIDE)
    pipeline.reset()
    stepped = pose(neck_shift=(0.2, 0.0, 0.0), left_hand=(0.6, 0.0, 0.0))
    assert pipeline.process(stepped) == (Mode.JOINTS, pytest.approx((0, 0, -HALF_PI, 0, 0, 0)))


# --- continuous angles (SPEC 4) ------------------------------------------------------------------


def behind_the_neck(angle_deg: float, t_s: float = 0.0) -> SkeletonFrame:
    """The hand 0.6 m from the neck where joint 1 is `angle_deg` (0 = towards the camera; joint 1
    turns clockwise, so the hand's azimuth is `-angle_deg`)."""
    a = -math.radians(angle_deg)
    return pose(t_s=t_s, left_hand=(0.6 * math.cos(a), 0.6 * math.sin(a), 0.0))


CIRCLE_DEG = [100.0 + 4.0 * k for k in range(40)]
"""From 100 deg, past 180 deg (behind the neck, where atan2 wraps) to 256 deg."""


def test_hand_circling_behind_the_neck_gives_a_continuous_joint1() -> None:
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=1)
    q1 = []
    for angle in CIRCLE_DEG:
        result = pipeline.process(behind_the_neck(angle))
        assert result is not None
        q1.append(math.degrees(result[1][0]))
    assert q1 == pytest.approx(CIRCLE_DEG)


@pytest.mark.parametrize(
    "settings",
    [FilterSettings(), FilterSettings(kind="one-euro"), FilterSettings(kind="none")],
    ids=lambda s: s.kind,
)
def test_the_filter_never_sweeps_through_the_opposite_side(settings: FilterSettings) -> None:
    """Across the wrap each filtered joint 1 stays within the hand's own range (100..256 deg) and
    never moves by more than twice the hand's 4 deg a frame (a filter catching up); averaging +180
    and -180 deg would have given 0 (the front), a jump of 180."""
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter=settings)
    q1 = []
    for k, angle in enumerate(CIRCLE_DEG):
        result = pipeline.process(behind_the_neck(angle, t_s=k / 30.0))
        assert result is not None
        q1.append(math.degrees(result[1][0]))
    assert min(q1) >= 100.0 - 1e-9 and max(q1) <= 256.0 + 1e-9
    assert max(abs(b - a) for a, b in itertools.pairwise(q1)) <= 8.0


def test_ik_values_are_not_unwrapped() -> None:
    """In ik mode the values are mm and fixed degrees: a jump of more than pi is kept."""
    pipeline = TargetPipeline(RetargetConfig(mode="ik"), filter_window=1)
    first = pipeline.process(pose(left_hand=(0.6, 0.0, 0.0)))
    second = pipeline.process(pose(left_hand=(0.6, 0.0, 0.5)))
    assert first is not None and second is not None
    assert second[1][2] - first[1][2] == pytest.approx(500.0)


def test_reset_forgets_the_unwrapping() -> None:
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter_window=1)
    pipeline.process(behind_the_neck(170.0))
    pipeline.reset()
    result = pipeline.process(behind_the_neck(190.0))
    assert result is not None
    assert math.degrees(result[1][0]) == pytest.approx(-170.0)


def test_ik_mode_one_euro_filters_the_hand_whatever_the_scale() -> None:
    """In ik mode the One Euro's beta is per m/s of the hand: the filtered target at scale 500
    is eq. 4.14's affine image of the one at scale 1000 (the filter sees the same hand)."""
    outputs = {}
    for scale in (1000.0, 500.0):
        config = RetargetConfig(mode="ik", ik_scale_mm_per_m=scale, ik_offset_mm=(0.0, 0.0, 0.0))
        pipeline = TargetPipeline(config, filter=FilterSettings(kind="one-euro"))
        rows = []
        for k in range(30):
            frame = pose(t_s=k / 30.0, left_hand=(0.3 + 0.02 * k, 0.2, 0.01 * k * k))
            result = pipeline.process(frame)
            assert result is not None
            rows.append(result[1][:3])
        outputs[scale] = rows
    for full, half in zip(outputs[1000.0], outputs[500.0], strict=True):
        assert half == pytest.approx(tuple(0.5 * v for v in full))


# --- the wrist's One Euro group ------------------------------------------------------------------


@pytest.mark.parametrize("wrist", ["continuous", "thesis"])
def test_joints_4_and_5_of_the_continuous_wrist_have_a_filter_group_of_their_own(
    wrist: str,
) -> None:
    """One Euro in joints mode: with the continuous wrist joints 4 and 5 are filtered with
    `one_euro_wrist` and joints 1-3 and 6 with `one_euro`, each exactly as a filter of its own
    on the unwrapped values would; the thesis wrist's joints take `one_euro` like the others
    (eqs. 4.9-4.12 and their filter as they were)."""
    from teleop_server.filters.continuous import ContinuousAngles
    from teleop_server.filters.one_euro import OneEuroFilter
    from teleop_server.sources import SYNTHETIC_SPEC, open_source

    settings = FilterSettings(kind="one-euro")
    config = RetargetConfig(mode="joints", wrist=wrist)  # type: ignore[arg-type]
    pipeline = TargetPipeline(config, filter=settings)
    raw, unwrap = Retargeter(config), ContinuousAngles()
    arm, hand = OneEuroFilter(settings.one_euro), OneEuroFilter(settings.one_euro_wrist)
    grouped = wrist == "continuous"
    for frame in open_source(SYNTHETIC_SPEC, duration_s=4.0).frames():
        values = raw.step(frame)
        result = pipeline.process(frame)
        assert values is not None and result is not None
        unwrapped = unwrap.push(values)
        expected = list(arm.push(unwrapped, frame.t_s))
        if grouped:
            expected[3:5] = hand.push(unwrapped, frame.t_s)[3:5]
        assert result[1] == tuple(expected)
    assert ("joints 4-5: min_cutoff=3 Hz" in pipeline.describe_filter()) is grouped


def test_ik_mode_has_no_wrist_group() -> None:
    settings = FilterSettings(kind="one-euro")
    ik = TargetPipeline(RetargetConfig(mode="ik"), filter=settings)
    assert "joints 4-5" not in ik.describe_filter()
