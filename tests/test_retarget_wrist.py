"""The thesis wrist (eqs. 4.9-4.12, `--wrist thesis`): joints 4 and 5 from the wrist and fingertip
points, on hand poses worked out by hand.

Arm straight forward: shoulder at neck + (0, 0.2, 0), wrist 0.52 m in front of it, so
a = wrist - shoulder = (0.52, 0, 0); the shoulder line s = (0, 0.4, 0); a × s = (0, 0, 0.208) points
up. The fingertip is 0.18 m from the wrist along the robot-aligned hand direction D; the camera
direction is d = (D_Y, -D_Z, -D_X).

Joint 4 closed form (derived in `joint4_rad`'s docstring): q4 = -asin(D_Y) when
atan2(D_Z, D_X) >= 0, else +asin(D_Y). Joint 5: q5 = ±acos(a·h / |a||h|), + when h·(a × s) >= 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from teleop_server.comau.hand import wrist_quaternion
from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.comau.thesis_wrist import joint4_rad, joint5_rad
from tests.test_retarget import pose

HALF_PI = math.pi / 2
WRIST_FORWARD = (0.52, 0.2, 0.0)
HAND_LENGTH_M = 0.18


def wrist_q(
    direction: Sequence[float], wrist: Sequence[float] = WRIST_FORWARD, arm: str = "left"
) -> tuple[float, float]:
    """(q4, q5) for a hand along the robot-aligned `direction` from `wrist` (neck offsets)."""
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    wrist_point = np.asarray(wrist, dtype=float)
    fingertip = wrist_point + HAND_LENGTH_M * d
    hand = wrist_point + 0.08 * d
    frame = pose(
        **{
            f"{arm}_hand": tuple(hand),
            f"{arm}_wrist": tuple(wrist_point),
            f"{arm}_fingertip": tuple(fingertip),
        }
    )
    q = Retargeter(RetargetConfig(mode="joints", arm=arm, wrist="thesis")).step(frame)
    assert q is not None
    return q[3], q[4]


def test_hand_along_the_forearm_pointing_forward() -> None:
    """D = (1, 0, 0): camera d = (0, 0, -1) = -z, the axis-x case, angle pi: q = (1, 0, 0, ~0);
    theta_q = asin(0) = 0 so q4 = 0. h ∥ a: psi' = acos(1) = 0, q5 = 0."""
    assert wrist_q((1.0, 0.0, 0.0)) == pytest.approx((0.0, 0.0), abs=1e-7)


def test_hand_pointing_up() -> None:
    """D = (0, 0, 1): d = (0, -1, 0), axis z × d = (1, 0, 0), angle pi/2:
    q = (sin pi/4, 0, 0, cos pi/4), theta_q = asin(-2 (0 - 0)) = 0, q4 = 0.
    h ⟂ a: psi' = pi/2; h · (a × s) = 0.18 · 0.208 > 0: q5 = +pi/2."""
    assert wrist_q((0.0, 0.0, 1.0)) == pytest.approx((0.0, HALF_PI), abs=1e-12)


def test_hand_pointing_down() -> None:
    """D = (0, 0, -1): theta_q = 0 so q4 = 0; h · (a × s) < 0: q5 = -pi/2."""
    assert wrist_q((0.0, 0.0, -1.0)) == pytest.approx((0.0, -HALF_PI), abs=1e-12)


def test_hand_bent_up_by_45_degrees() -> None:
    """D = (cos 45°, 0, sin 45°): q4 = -asin(0) = 0; psi' = 45°, h·(a×s) > 0: q5 = pi/4."""
    assert wrist_q((1.0, 0.0, 1.0)) == pytest.approx((0.0, math.pi / 4), abs=1e-12)


def test_hand_pointing_up_and_30_degrees_to_the_left() -> None:
    """D = (0, sin 30°, cos 30°): atan2(D_Z, D_X) = pi/2 >= 0, q4 = -asin(0.5) = -pi/6;
    h ⟂ a, h · (a × s) > 0: q5 = +pi/2."""
    direction = (0.0, 0.5, math.sqrt(3) / 2)
    assert wrist_q(direction) == pytest.approx((-math.pi / 6, HALF_PI), abs=1e-12)


def test_hand_pointing_down_and_30_degrees_to_the_left_flips_joint4() -> None:
    """D = (0, sin 30°, -cos 30°): atan2(D_Z, D_X) = -pi/2 < 0, q4 = +asin(0.5) = +pi/6
    (eq. 4.10's second case); q5 = -pi/2."""
    direction = (0.0, 0.5, -math.sqrt(3) / 2)
    assert wrist_q(direction) == pytest.approx((math.pi / 6, -HALF_PI), abs=1e-12)


def test_hand_bent_sideways_to_the_left() -> None:
    """D = (0, 1, 0): d = (1, 0, 0), q = (0, sin pi/4, 0, cos pi/4), theta_q = asin(-1) = -pi/2,
    psi_q = atan2(0, ~0) >= 0: q4 = -pi/2. h ⟂ a and h · (a × s) = 0 >= 0: q5 = +pi/2."""
    assert wrist_q((0.0, 1.0, 0.0)) == pytest.approx((-HALF_PI, HALF_PI), abs=1e-7)


def test_hand_along_the_forearm_with_the_arm_out_to_the_side() -> None:
    """Arm to the side, hand along it: D = (0, 1, 0), q4 = -pi/2 (as above); a ∥ h: q5 = 0."""
    q4, q5 = wrist_q((0.0, 1.0, 0.0), wrist=(0.0, 0.72, 0.0))
    assert (q4, q5) == pytest.approx((-HALF_PI, 0.0), abs=1e-7)


def test_right_arm_hand_bent_up_gives_the_left_arms_joint5() -> None:
    """Right arm forward, wrist at neck + (0.52, -0.2, 0), hand up. SPEC 4: s = left_shoulder -
    right_shoulder points to the operator's left whichever arm drives, a x s points up,
    h . (a x s) > 0: q5 = +pi/2, as with the left arm."""
    q4, q5 = wrist_q((0.0, 0.0, 1.0), wrist=(0.52, -0.2, 0.0), arm="right")
    assert (q4, q5) == pytest.approx((0.0, HALF_PI), abs=1e-12)


@pytest.mark.parametrize("d_x", [0.6, -0.6])
@pytest.mark.parametrize("zero", [0.0, -0.0])
def test_joint4_boundary_zero_sign_does_not_flip_the_result(d_x: float, zero: float) -> None:
    """d = (±0.6, ±0.0, 0.8) in the camera frame (hand level, pointing away from the camera):
    qz = 0 and qx = ∓0, so the psi_q numerator is a signed zero; psi_q is taken as +pi (atan2's
    range) whatever that sign, so q4 = theta_q = -asin(d_x) in all four cases."""
    quaternion = wrist_quaternion((d_x, zero, 0.8))
    assert quaternion is not None
    assert joint4_rad(quaternion) == pytest.approx(-math.asin(d_x))


unit_component = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)


@given(unit_component, unit_component, unit_component)
def test_joint4_matches_its_closed_form(x: float, y: float, z: float) -> None:
    """q4(d) = -asin(d_x) if atan2(-d_y, -d_z) >= 0 else asin(d_x), for any camera direction d
    away from the d_y = 0 boundary where the sign switches."""
    norm = math.sqrt(x * x + y * y + z * z)
    assume(norm > 1e-3 and abs(y / norm) > 1e-6)
    d = (x / norm, y / norm, z / norm)
    quaternion = wrist_quaternion(d)
    assert quaternion is not None
    expected = -math.asin(d[0]) if math.atan2(-d[1], -d[2]) >= 0.0 else math.asin(d[0])
    assert joint4_rad(quaternion) == pytest.approx(expected, abs=1e-6)


def test_joint5_vectors_directly() -> None:
    """a = (1, 0, 0), s = (0, 1, 0), a × s = (0, 0, 1): h = (1, 0, 1) -> +pi/4, h = (1, 0, -1) ->
    -pi/4, h = (-1, 0, 0) -> pi (hand folded back)."""
    assert joint5_rad((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 1.0)) == pytest.approx(
        math.pi / 4
    )
    assert joint5_rad((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, -1.0)) == pytest.approx(
        -math.pi / 4
    )
    assert joint5_rad((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)) == pytest.approx(math.pi)
