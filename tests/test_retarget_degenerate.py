"""Degenerate and invalid frames (SPEC sections 3-4).

An invalid frame (no neck, a shoulder or the driving hand) yields None and changes nothing. In a
valid frame, a joint whose vectors are missing or degenerate keeps its previous value, 0 before any.
"""

from __future__ import annotations

import math

import pytest

from teleop_server.comau.retarget import RetargetConfig, Retargeter, joint1_rad, joint2_rad
from tests.test_retarget import pose

HALF_PI = math.pi / 2
JOINTS = RetargetConfig(mode="joints", wrist="thesis")
"""The thesis wrist, whose values these cases work out by hand (the continuous wrist's degenerate
frames: `tests/test_wrist_continuous.py`)."""

SIDE = {"left_hand": (0.0, 0.8, 0.0)}
SIDE_HAND_UP = {
    "left_hand": (0.0, 0.8, 0.0),
    "left_wrist": (0.0, 0.72, 0.0),
    "left_fingertip": (0.0, 0.72, 0.18),
}
"""Arm out to the side, hand pointing up: q = (-pi/2, 0, -pi/2, 0, +pi/2, 0).

D = (0, 0, 1): q4 = -asin(0) = 0. a = (0, 0.52, 0) ∥ s, so a × s = 0 and h · 0 = 0 >= 0;
psi' = acos(0) = pi/2: q5 = +pi/2."""


def run(*frames: dict[str, tuple[float, float, float] | None]) -> list[tuple[float, ...] | None]:
    retargeter = Retargeter(JOINTS)
    return [retargeter.step(pose(**points)) for points in frames]


def test_side_pose_with_the_hand_up() -> None:
    (q,) = run(SIDE_HAND_UP)
    assert q == pytest.approx((-HALF_PI, 0.0, -HALF_PI, 0.0, HALF_PI, 0.0), abs=1e-12)


def test_hand_exactly_above_the_neck_holds_joint1() -> None:
    """v = (0, 0, 0.6): v_x = v_y = 0, q1 is undefined and keeps -pi/2 from the side pose;
    phi' = acos(0) = pi/2, so q3 = 0 - pi/2 + pi/2 = 0 still follows (the forearm up)."""
    _, q = run(SIDE, {"left_hand": (0.0, 0.0, 0.6)})
    assert q is not None
    assert q[0] == -HALF_PI
    assert q[2] == pytest.approx(0.0)


def test_hand_exactly_above_the_neck_in_the_first_frame_gives_joint1_zero() -> None:
    (q,) = run({"left_hand": (0.0, 0.0, 0.6)})
    assert q is not None and q[0] == 0.0


def test_hand_at_the_neck_holds_joints_1_and_3() -> None:
    """v = 0: no direction and no elevation; q1 and q3 keep the side pose's -pi/2 and -pi/2."""
    _, q = run(SIDE, {"left_hand": (0.0, 0.0, 0.0)})
    assert q is not None
    assert (q[0], q[2]) == pytest.approx((-HALF_PI, -HALF_PI))


def test_missing_wrist_or_fingertip_holds_joints_4_and_5() -> None:
    """The hand-up frame sets q5 = pi/2; frames without the fingertip, without the wrist or without
    both keep it, while q1..q3 follow the new (raised) arm."""
    no_fingertip = {"left_hand": (0.0, 0.2, 0.6), "left_wrist": (0.0, 0.2, 0.52)}
    no_wrist = {"left_hand": (0.0, 0.2, 0.6), "left_fingertip": (0.0, 0.2, 0.7)}
    results = run(SIDE_HAND_UP, no_fingertip, no_wrist, {"left_hand": (0.0, 0.2, 0.6)})
    for q in results[1:]:
        assert q is not None
        assert (q[3], q[4]) == pytest.approx((0.0, HALF_PI), abs=1e-12)
        assert q[2] == pytest.approx(-HALF_PI + math.atan(3.0))


def test_missing_wrist_and_fingertip_before_any_give_zero() -> None:
    (q,) = run({"left_hand": (0.3, 0.5, 0.1)})
    assert q is not None and (q[3], q[4], q[5]) == (0.0, 0.0, 0.0)


def test_zero_length_hand_holds_joints_4_and_5() -> None:
    """wrist = fingertip: h = 0 and d has no direction; q4 and q5 keep the previous frame's."""
    collapsed = {**SIDE, "left_wrist": (0.0, 0.7, 0.0), "left_fingertip": (0.0, 0.7, 0.0)}
    _, q = run(SIDE_HAND_UP, collapsed)
    assert q is not None and (q[3], q[4]) == pytest.approx((0.0, HALF_PI), abs=1e-12)


def test_wrist_at_the_shoulder_holds_joint5_only() -> None:
    """a = wrist - shoulder = 0: q5 holds pi/2; the hand still has a direction, D = (0, 1, 0):
    q4 = -asin(1) = -pi/2."""
    at_shoulder = {**SIDE, "left_wrist": (0.0, 0.2, 0.0), "left_fingertip": (0.0, 0.38, 0.0)}
    _, q = run(SIDE_HAND_UP, at_shoulder)
    assert q is not None
    assert (q[3], q[4]) == pytest.approx((-HALF_PI, HALF_PI), abs=1e-7)


def test_coincident_shoulders_hold_joints_2_and_5() -> None:
    """w = s = 0: no facing direction for joint 2, no side for joint 5's sign; both hold."""
    stepped = {
        "left_shoulder": (0.0, 0.0, 0.0),
        "right_shoulder": (0.0, 0.0, 0.0),
        "left_hand": (0.0, 0.8, 0.0),
        "left_wrist": (0.0, 0.72, 0.0),
        "left_fingertip": (0.0, 0.72, -0.18),
    }
    _, q = run(SIDE_HAND_UP, stepped)
    assert q is not None
    assert (q[1], q[4]) == (0.0, pytest.approx(HALF_PI))


def test_joint1_behind_the_neck_is_minus_pi_for_either_zero() -> None:
    """q1 = -atan2(v_y, v_x): v = (-0.5, ±0, 0) gives -pi either way, the sign of a hand just
    off to the operator's left, never the sign of a zero."""
    assert joint1_rad((-0.5, 0.0, 0.0)) == -math.pi
    assert joint1_rad((-0.5, -0.0, 0.0)) == -math.pi
    assert joint1_rad((-0.5, 1e-6, 0.0)) == pytest.approx(-math.pi)


def test_the_shoulder_band_holds_joint1_near_the_vertical() -> None:
    """Within 10° of the vertical the reach has no azimuth: joint1_rad gives None (hold); just
    outside, the azimuth."""
    band = math.radians(10.0)
    inside = (math.sin(math.radians(9.9)), 0.0, -math.cos(math.radians(9.9)))
    outside = (0.0, math.sin(math.radians(10.1)), math.cos(math.radians(10.1)))
    assert joint1_rad(inside, band) is None
    assert joint1_rad(outside, band) == pytest.approx(-HALF_PI)
    assert joint1_rad(inside) == pytest.approx(0.0)


def test_shoulders_one_above_the_other_hold_joint2() -> None:
    """w = (0, 0, 0.4): a^2 + b^2 = 0, Rz^-1 does not exist: None from joint2_rad."""
    assert joint2_rad((0.0, 0.0, 0.4), (0.1, 0.0, 0.0), 0.59) is None
    assert joint1_rad((0.0, 0.0, 1.0)) is None


@pytest.mark.parametrize("missing", ["neck", "left_shoulder", "right_shoulder", "left_hand"])
def test_frame_without_a_required_point_is_invalid(missing: str) -> None:
    points: dict[str, tuple[float, float, float] | None] = dict(SIDE_HAND_UP)
    points[missing] = None
    (q,) = run(points)
    assert q is None


def test_invalid_frame_does_not_change_held_values_or_calibration() -> None:
    """side pose, then an invalid frame 0.3 m closer with the hand raised, then the side pose again:
    the last output equals the first (no new calibration, no held value touched)."""
    retargeter = Retargeter(JOINTS)
    first = retargeter.step(pose(**SIDE_HAND_UP))
    invalid = pose(neck_shift=(0.3, 0.0, 0.0), neck=None, left_hand=(0.0, 0.2, 0.6))
    assert retargeter.step(invalid) is None
    assert retargeter.step(pose(**SIDE_HAND_UP)) == first


def test_other_arm_points_are_not_required() -> None:
    (q,) = run({"left_hand": (0.0, 0.8, 0.0), "right_hand": None, "right_elbow": None})
    assert q is not None
