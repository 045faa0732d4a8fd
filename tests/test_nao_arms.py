"""NAO arm imitation (paper eqs. 1-4) on canonical poses, in NAO's joint conventions.

Poses are written in the robot-aligned frame (X the operator's front, towards the camera; Y their
left; Z up) as offsets from the neck and turned into camera-frame points, as in test_retarget.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import pytest

from skeleton.axes import to_camera_frame
from teleop_server.nao.arms import HANGING_ARMS_RAD, ArmRetargeter, arm_angles_rad
from teleop_server.skeleton import SkeletonFrame

HALF_PI = math.pi / 2
NECK = (-2.5, 0.0, 0.35)
TOLERANCE_RAD = 0.05
UPPER_M = 0.28
FORE_M = 0.27

LEFT_SHOULDER = (0.0, 0.2, 0.0)
RIGHT_SHOULDER = (0.0, -0.2, 0.0)

DOWN = (0.0, 0.0, -1.0)
FORWARD = (1.0, 0.0, 0.0)
LEFT = (0.0, 1.0, 0.0)
RIGHT = (0.0, -1.0, 0.0)


def arm_points(
    shoulder: Sequence[float], upper: Sequence[float], fore: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    elbow = np.add(shoulder, np.multiply(upper, UPPER_M))
    hand = elbow + np.multiply(fore, FORE_M)
    return elbow, hand


def frame(
    left: tuple[Sequence[float], Sequence[float]] | None,
    right: tuple[Sequence[float], Sequence[float]] | None,
    *,
    t_s: float = 0.0,
) -> SkeletonFrame:
    """A frame with each arm given as (upper arm direction, forearm direction); None drops it."""
    points: dict[str, npt.ArrayLike] = {
        "neck": (0.0, 0.0, 0.0),
        "left_shoulder": LEFT_SHOULDER,
        "right_shoulder": RIGHT_SHOULDER,
    }
    for side, shoulder, arm in (("left", LEFT_SHOULDER, left), ("right", RIGHT_SHOULDER, right)):
        if arm is not None:
            elbow, hand = arm_points(shoulder, *arm)
            points[f"{side}_elbow"] = elbow
            points[f"{side}_hand"] = hand
    joints = {name: to_camera_frame(np.add(NECK, p)) for name, p in points.items()}
    return SkeletonFrame(t_s=t_s, joints=joints)


def angles(
    left: tuple[Sequence[float], Sequence[float]],
    right: tuple[Sequence[float], Sequence[float]],
) -> tuple[float, ...]:
    values = ArmRetargeter().step(frame(left, right))
    assert values is not None
    return values


@pytest.mark.parametrize(
    ("name", "left", "right", "expected"),
    [
        ("arms hanging", (DOWN, DOWN), (DOWN, DOWN), (HALF_PI, 0, 0, HALF_PI, 0, 0)),
        ("arms forward", (FORWARD, FORWARD), (FORWARD, FORWARD), (0, 0, 0, 0, 0, 0)),
        ("T-pose", (LEFT, LEFT), (RIGHT, RIGHT), (0, HALF_PI, 0, 0, -HALF_PI, 0)),
        (
            "upper arm hanging, forearm forward",
            (DOWN, FORWARD),
            (DOWN, FORWARD),
            (HALF_PI, 0, -HALF_PI, HALF_PI, 0, HALF_PI),
        ),
    ],
)
def test_canonical_pose_within_tolerance(
    name: str,
    left: tuple[Sequence[float], Sequence[float]],
    right: tuple[Sequence[float], Sequence[float]],
    expected: Sequence[float],
) -> None:
    got = angles(left, right)
    assert got == pytest.approx(expected, abs=TOLERANCE_RAD), name


def test_arm_raised_overhead_is_negative_pitch() -> None:
    up = (0.0, 0.0, 1.0)
    got = angles((up, up), (DOWN, DOWN))
    assert got[0] == pytest.approx(-HALF_PI, abs=TOLERANCE_RAD)
    assert got[3] == pytest.approx(HALF_PI, abs=TOLERANCE_RAD)


def test_roll_across_the_body_has_the_sign_of_the_other_side() -> None:
    """An arm reaching across the chest: the left roll goes negative, the right positive."""
    across_right = (math.cos(0.3), -math.sin(0.3), 0.0)
    across_left = (math.cos(0.3), math.sin(0.3), 0.0)
    got = angles((across_right, across_right), (across_left, across_left))
    assert got[1] == pytest.approx(-0.3, abs=1e-9)
    assert got[4] == pytest.approx(0.3, abs=1e-9)


def test_elbow_bend_is_negative_left_positive_right_for_any_plane() -> None:
    bent = 1.0
    fore = (math.cos(bent), math.sin(bent), 0.0)  # bent 1 rad, towards the left
    fore_r = (math.cos(bent), -math.sin(bent), 0.0)
    got = angles((FORWARD, fore), (FORWARD, fore_r))
    assert got[2] == pytest.approx(-bent, abs=1e-9)
    assert got[5] == pytest.approx(bent, abs=1e-9)


def test_an_unseen_arm_holds_its_last_values_and_starts_hanging() -> None:
    arms = ArmRetargeter()
    first = arms.step(frame((LEFT, LEFT), None))
    assert first is not None
    assert first[3:] == pytest.approx(HANGING_ARMS_RAD[3:])
    second = arms.step(frame(None, (RIGHT, RIGHT)))
    assert second is not None
    assert second[:3] == pytest.approx(first[:3])
    assert second[4] == pytest.approx(-HALF_PI)


def test_a_frame_without_shoulders_gives_nothing() -> None:
    f = frame((DOWN, DOWN), (DOWN, DOWN))
    joints = {k: v for k, v in f.joints.items() if k != "left_shoulder"}
    assert ArmRetargeter().step(SkeletonFrame(t_s=0.0, joints=joints)) is None


def test_degenerate_forearm_holds() -> None:
    origin = (0.0, 0.0, 0.0)
    got = arm_angles_rad(
        side="left", left_shoulder=(0, 0.2, 0), right_shoulder=(0, -0.2, 0), elbow=origin,
        hand=origin,
    )  # fmt: skip
    assert got is None


def test_reset_goes_back_to_hanging() -> None:
    arms = ArmRetargeter()
    arms.step(frame((LEFT, LEFT), (RIGHT, RIGHT)))
    arms.reset()
    got = arms.step(frame(None, None))
    assert got == pytest.approx(HANGING_ARMS_RAD)
