"""How the robot follows the operator (SPEC 4), checked where the arm points: for random
operator poses, the robot's forearm by its full forward kinematics lies along the operator's
reach and its flange along the hand, in the same heading and mirrored, with either arm; the
bands hold what they should; the ik target moves the same way."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from skeleton.axes import to_camera_frame
from teleop_server.comau.retarget import RetargetConfig, Retargeter, mirrored
from teleop_server.skeleton import SkeletonFrame
from tests.arm_fk import angle_deg, elevation_deg, flange_z, forearm_axis
from tests.test_retarget import NECK, pose

MIRROR = np.array([1.0, -1.0, 1.0])
EXACT_DEG = 1e-5
"""Degrees: float round-off of the camera-frame points 2.5 m away."""
HAND_M = 0.18


def unit(azimuth_deg: float, elevation: float) -> np.ndarray:
    a, e = math.radians(azimuth_deg), math.radians(elevation)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def arm_frame(
    reach: np.ndarray, hand: np.ndarray, arm: Literal["left", "right"] = "left"
) -> SkeletonFrame:
    """The operator with the driving hand point at neck + `reach` and the hand (wrist to
    fingertip) along `hand`, robot-aligned; the wrist 8 cm behind the hand point."""
    d = hand / np.linalg.norm(hand)
    wrist = reach - 0.08 * d
    return pose(
        **{
            f"{arm}_hand": tuple(reach),
            f"{arm}_wrist": tuple(wrist),
            f"{arm}_fingertip": tuple(wrist + HAND_M * d),
        }
    )


directions = st.tuples(st.floats(-180.0, 180.0), st.floats(-75.0, 75.0))
"""(azimuth, elevation) of the reach, outside the 10° shoulder band and where joint 3 reaches
(-170°: 80° below the level with the operator upright)."""


@settings(max_examples=300, deadline=None)
@given(
    reach=directions,
    length=st.floats(0.3, 0.75),
    hand=st.tuples(st.floats(-180.0, 180.0), st.floats(-90.0, 90.0)),
    arm=st.sampled_from(["left", "right"]),
    mirror=st.booleans(),
)
def test_the_forearm_follows_the_reach_and_the_flange_the_hand(
    reach: tuple[float, float],
    length: float,
    hand: tuple[float, float],
    arm: Literal["left", "right"],
    mirror: bool,
) -> None:
    v = length * unit(*reach)
    h = unit(*hand)
    q = Retargeter(RetargetConfig(mode="joints", arm=arm, mirror=mirror)).step(arm_frame(v, h, arm))
    assert q is not None
    want_v, want_h = (v * MIRROR, h * MIRROR) if mirror else (v, h)
    assert angle_deg(forearm_axis(q), want_v) < EXACT_DEG
    bend = angle_deg(forearm_axis(q), want_h)
    # outside the wrist band, and within what joint 5 (±130°) bends
    assume(10.0 <= bend <= 125.0)
    assert angle_deg(flange_z(q), want_h) < EXACT_DEG


@settings(max_examples=100, deadline=None)
@given(reach=directions, hand=st.tuples(st.floats(-180.0, 180.0), st.floats(-90.0, 90.0)))
def test_mirror_is_the_reflection_of_the_same_heading(
    reach: tuple[float, float], hand: tuple[float, float]
) -> None:
    """`--mirror` gives (-q1, q2, q3, -q4, q5, -q6) of the same heading's values, and those
    point the arm along the operator reflected through the XZ plane."""
    frame = arm_frame(0.6 * unit(*reach), unit(*hand))
    same = Retargeter(RetargetConfig(mode="joints")).step(frame)
    mirror = Retargeter(RetargetConfig(mode="joints", mirror=True)).step(frame)
    assert same is not None and mirror is not None
    assert mirror == mirrored(same, ik=False)
    assert forearm_axis(mirror) == pytest.approx(forearm_axis(same) * MIRROR, abs=1e-12)
    assert flange_z(mirror) == pytest.approx(flange_z(same) * MIRROR, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(elevation=st.floats(80.5, 90.0), azimuth=st.floats(-180.0, 180.0), up=st.booleans())
def test_the_shoulder_band_holds_joint_1_and_the_forearm_stays_within_twice_the_band(
    elevation: float, azimuth: float, up: bool
) -> None:
    """After the arm to the side, a reach within the 10° band of the vertical keeps joint 1
    where it was; joint 3 still follows the elevation, so the forearm is within twice the band
    of the reach."""
    retargeter = Retargeter(RetargetConfig(mode="joints"))
    side = retargeter.step(pose(left_hand=(0.0, 0.6, 0.0)))
    v = 0.6 * unit(azimuth, elevation if up else -elevation)
    q = retargeter.step(pose(left_hand=tuple(v)))
    assert side is not None and q is not None
    assert q[0] == side[0]
    assert angle_deg(forearm_axis(q), v) <= 2 * 10.0 + 1e-9


def test_the_wrist_band_holds_joint_4() -> None:
    """A hand within the 10° band of the robot's forearm keeps joint 4; joint 5 bends in its
    plane."""
    retargeter = Retargeter(RetargetConfig(mode="joints"))
    v = np.array([0.6, 0.0, 0.0])
    bent = retargeter.step(arm_frame(v, unit(40.0, 30.0)))
    straight = retargeter.step(arm_frame(v, unit(-100.0, 4.0) * 0.1 + np.array([1.0, 0, 0])))
    assert bent is not None and straight is not None
    assert angle_deg(forearm_axis(straight), (1.0, 0.0, 0.0)) < 1e-9
    assert straight[3] == bent[3]


# --- named poses, each by where the arm points -------------------------------------------------


def q_of(frame: SkeletonFrame, **config: object) -> tuple[float, ...]:
    q = Retargeter(RetargetConfig.model_validate({"mode": "joints", **config})).step(frame)
    assert q is not None
    return q


@pytest.mark.parametrize("arm", ["left", "right"])
def test_arm_forward_at_shoulder_height_points_the_forearm_forward(arm: str) -> None:
    side = 0.2 if arm == "left" else -0.2
    q = q_of(pose(**{f"{arm}_hand": (0.6, side, 0.0)}), arm=arm)
    assert angle_deg(forearm_axis(q), (0.6, side, 0.0)) < 1e-9
    assert forearm_axis(q)[0] > 0.9


@pytest.mark.parametrize("arm", ["left", "right"])
def test_arm_raised_45_degrees_forwards_points_the_forearm_45_degrees_up(arm: str) -> None:
    q = q_of(pose(**{f"{arm}_hand": (0.4, 0.0, 0.4)}), arm=arm)
    assert elevation_deg(forearm_axis(q)) == pytest.approx(45.0)


@pytest.mark.parametrize("arm", ["left", "right"])
@pytest.mark.parametrize(("mirror", "sign"), [(False, 1.0), (True, -1.0)])
def test_arm_to_the_operators_left_points_the_forearm_left_or_mirrored_right(
    arm: str, mirror: bool, sign: float
) -> None:
    """The right arm reaches across the body to the operator's left: the same forearm."""
    q = q_of(pose(**{f"{arm}_hand": (0.0, 0.7, 0.0)}), arm=arm, mirror=mirror)
    assert forearm_axis(q) == pytest.approx((0.0, sign, 0.0), abs=1e-12)


@pytest.mark.parametrize("arm", ["left", "right"])
def test_arm_hanging_points_the_forearm_down_inside_joint_3s_limit(arm: str) -> None:
    """The hand 0.6 m under the shoulder (0.2 m beside the neck): the forearm 71.6° down, joint 3
    at -161.6°, inside its -170° limit."""
    side = 0.2 if arm == "left" else -0.2
    q = q_of(pose(**{f"{arm}_hand": (0.0, side, -0.6)}), arm=arm)
    assert elevation_deg(forearm_axis(q)) == pytest.approx(-math.degrees(math.atan(3.0)))
    assert -170.0 < math.degrees(q[2]) < 0.0


@pytest.mark.parametrize("arm", ["left", "right"])
def test_a_hand_bent_up_at_the_wrist_points_the_flange_up(arm: str) -> None:
    side = 0.2 if arm == "left" else -0.2
    v, h = np.array([0.6, side, 0.0]), np.array([0.0, 0.0, 1.0])
    q = q_of(arm_frame(v, h, arm), arm=arm)
    assert flange_z(q) == pytest.approx((0.0, 0.0, 1.0), abs=1e-9)


def test_a_step_towards_the_camera_leans_the_robot_forward_and_keeps_the_forearm() -> None:
    retargeter = Retargeter(RetargetConfig(mode="joints"))
    first = retargeter.step(pose(left_hand=(0.6, 0.2, 0.0)))
    q = retargeter.step(pose(neck_shift=(0.15, 0.0, 0.0), left_hand=(0.6, 0.2, 0.0)))
    assert first is not None and q is not None
    assert q[1] > 0.2  # joint 2 leans towards +x
    assert angle_deg(forearm_axis(q), (0.6, 0.2, 0.0)) < 1e-9


# --- ik mode -----------------------------------------------------------------------------------


@pytest.mark.parametrize("arm", ["left", "right"])
@pytest.mark.parametrize("mirror", [False, True])
def test_the_ik_target_moves_with_the_hand_the_same_way(arm: str, mirror: bool) -> None:
    """A hand moved by (dx, dy, dz) moves the flange target by 1000 times it, y negated with
    mirror: up is up, the operator's left is the robot's left (or right, mirrored)."""
    config = RetargetConfig(mode="ik", arm=arm, mirror=mirror)  # type: ignore[arg-type]
    start = Retargeter(config).step(pose(**{f"{arm}_hand": (0.3, 0.1, 0.0)}))
    moved = Retargeter(config).step(pose(**{f"{arm}_hand": (0.4, 0.3, 0.2)}))
    assert start is not None and moved is not None
    step = np.subtract(moved[:3], start[:3])
    assert step == pytest.approx((100.0, -200.0 if mirror else 200.0, 200.0))
    assert moved[3:] == start[3:] == (0.0, 135.0, 0.0)


def test_the_neck_offset_of_the_tests_is_in_front_of_the_camera() -> None:
    """The helper's frames are real camera points (z > 0: in front of the lens)."""
    assert to_camera_frame(np.asarray(NECK))[2] > 0.0
