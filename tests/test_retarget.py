"""Direct joint remapping and IK target on poses worked out by hand (SPEC section 4).

Every pose is written in the robot-aligned frame (X towards the camera, Y to the operator's left,
Z up) as offsets from the neck, and turned into camera-frame points with `to_camera_frame`, so the
tests read like the formulas. The operator stands 2.5 m in front of the camera, shoulders 0.2 m
either side of the neck, arm 0.6 m from shoulder to hand.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pydantic
import pytest

from skeleton.axes import CAMERA_TO_ROBOT, AxesError, to_camera_frame, to_robot_frame
from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.skeleton import SkeletonFrame
from tests.arm_fk import angle_deg, elevation_deg, forearm_axis

NECK = (-2.5, 0.0, 0.35)
"""Robot-aligned neck of the calibration pose: 2.5 m from the camera, 0.35 m above its axis."""

HALF_PI = math.pi / 2
JOINTS = RetargetConfig(mode="joints")


def pose(
    neck_shift: Sequence[float] = (0.0, 0.0, 0.0),
    t_s: float = 0.0,
    **offsets: Sequence[float] | None,
) -> SkeletonFrame:
    """A frame from robot-aligned offsets from the (shifted) neck; None drops a point.

    Shoulders default to 0.2 m either side of the neck.
    """
    base = np.add(NECK, neck_shift)
    points: dict[str, Sequence[float] | None] = {
        "neck": (0.0, 0.0, 0.0),
        "left_shoulder": (0.0, 0.2, 0.0),
        "right_shoulder": (0.0, -0.2, 0.0),
    }
    points.update(offsets)
    joints = {
        name: to_camera_frame(base + np.asarray(offset))
        for name, offset in points.items()
        if offset is not None
    }
    return SkeletonFrame(t_s=t_s, joints=joints)


def joints_of(frame: SkeletonFrame, config: RetargetConfig = JOINTS) -> tuple[float, ...]:
    values = Retargeter(config).step(frame)
    if values is None:
        pytest.fail("a valid frame gave no values")
    return values


# --- change of frame -----------------------------------------------------------------------------


def test_camera_axes_map_to_the_robot_aligned_axes() -> None:
    """X = -z, Y = x, Z = -y: image right is the operator's left, image down is down, the
    camera's forward axis points away from the robot-aligned X (towards the camera)."""
    np.testing.assert_array_equal(to_robot_frame([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(to_robot_frame([0.0, 1.0, 0.0]), [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(to_robot_frame([0.0, 0.0, 1.0]), [-1.0, 0.0, 0.0])


def test_change_of_frame_is_a_proper_rotation() -> None:
    assert np.linalg.det(CAMERA_TO_ROBOT) == pytest.approx(1.0)
    np.testing.assert_allclose(CAMERA_TO_ROBOT @ CAMERA_TO_ROBOT.T, np.eye(3))


def test_to_camera_frame_inverts_to_robot_frame_for_many_points() -> None:
    points = np.random.default_rng(7).normal(size=(50, 3))
    np.testing.assert_allclose(to_camera_frame(to_robot_frame(points)), points)
    np.testing.assert_allclose(to_robot_frame(to_camera_frame(points)), points)


def test_a_point_without_three_coordinates_is_rejected() -> None:
    with pytest.raises(AxesError):
        to_robot_frame([1.0, 2.0])
    with pytest.raises(AxesError):
        to_camera_frame(3.0)


# --- configuration -------------------------------------------------------------------------------


def test_config_defaults_are_the_thesis_values() -> None:
    config = RetargetConfig(mode="ik")
    assert config.arm == "left"
    assert config.hand_length_m == 0.18
    assert config.axis2_length_m == 0.59
    assert config.ik_scale_mm_per_m == 1000.0
    assert config.ik_offset_mm == (2000.0, 0.0, 1200.0)
    assert config.ik_orientation_deg == (0.0, 135.0, 0.0)


@pytest.mark.parametrize(
    "bad",
    [
        {"mode": "both"},
        {"mode": "joints", "arm": "middle"},
        {"mode": "joints", "hand_length_m": 0.0},
        {"mode": "joints", "axis2_length_m": -0.59},
        {"mode": "joints", "axis2_length_m": math.nan},
        {"mode": "ik", "ik_offset_mm": (0.0, math.inf, 0.0)},
        {"mode": "ik", "ik_scale_mm_per_m": 0.0},
        {"mode": "joints", "filter": 3},
    ],
)
def test_config_rejects_values_that_cannot_work(bad: dict[str, object]) -> None:
    with pytest.raises(pydantic.ValidationError):
        RetargetConfig.model_validate(bad)


def test_config_is_frozen() -> None:
    with pytest.raises(pydantic.ValidationError):
        JOINTS.arm = "right"  # type: ignore[misc]


# --- arm poses -----------------------------------------------------------------------------------


def points_along(q: tuple[float, ...], v: Sequence[float]) -> bool:
    """The robot's forearm (full FK) points along `v` to 1e-9 degrees."""
    return angle_deg(forearm_axis(q), v) < 1e-9


def test_left_arm_straight_out_to_the_side() -> None:
    """Hand 0.8 m to the left of the neck: v = (0, 0.8, 0).

    q1 = -atan2(0.8, 0) = -pi/2 (joint 1 turns clockwise for positive angles: the forearm turns
    to the robot's left, +y); first frame, so s = 0 and q2 = 0; rho = |v| so phi' = 0 and
    q3 = 0 - pi/2 + 0 = -pi/2; no wrist/fingertip: q4 = q5 = 0.
    """
    q = joints_of(pose(left_hand=(0.0, 0.8, 0.0)))
    assert q == pytest.approx((-HALF_PI, 0.0, -HALF_PI, 0.0, 0.0, 0.0), abs=1e-12)
    assert points_along(q, (0.0, 1.0, 0.0))


def test_left_arm_straight_forward_towards_the_camera() -> None:
    """The straight arm reaches 0.6 m towards the camera from the shoulder: v = (0.6, 0.2, 0).

    q1 = -atan2(0.2, 0.6) = -atan(1/3) (the formula measures from the neck, not the shoulder);
    v is level: phi' = 0, q3 = -pi/2: the forearm forward, a little to the left.
    """
    q = joints_of(pose(left_hand=(0.6, 0.2, 0.0)))
    assert q == pytest.approx((-math.atan(1 / 3), 0.0, -HALF_PI, 0.0, 0.0, 0.0), abs=1e-12)
    assert points_along(q, (0.6, 0.2, 0.0))


def test_hand_straight_ahead_of_the_neck_gives_joint1_zero() -> None:
    """v = (0.6, 0, 0): q1 = 0, q3 = -pi/2 (the calibration forearm): the forearm forward."""
    q = joints_of(pose(left_hand=(0.6, 0.0, 0.0)))
    assert q == pytest.approx((0.0, 0.0, -HALF_PI, 0.0, 0.0, 0.0), abs=1e-12)
    assert points_along(q, (1.0, 0.0, 0.0))


def test_left_arm_raised() -> None:
    """Hand 0.6 m above the shoulder: v = (0, 0.2, 0.6), rho = 0.2, |v| = sqrt(0.4): 71.6° up,
    outside the 10° shoulder band. q1 = -pi/2; phi' = acos(0.2 / sqrt(0.4)) = atan(3), v_z > 0;
    q3 = -pi/2 + atan(3) ≈ -0.3218: the forearm up and to the left, as the operator's arm."""
    q = joints_of(pose(left_hand=(0.0, 0.2, 0.6)))
    assert q == pytest.approx((-HALF_PI, 0.0, -HALF_PI + math.atan(3.0), 0.0, 0.0, 0.0), abs=1e-12)
    assert points_along(q, (0.0, 0.2, 0.6))
    assert elevation_deg(forearm_axis(q)) > 70.0


def test_left_arm_hanging() -> None:
    """Hand 0.6 m below the shoulder: v = (0, 0.2, -0.6); phi' = -atan(3) (v_z < 0);
    q3 = -pi/2 - atan(3) ≈ -161.6°, inside joint 3's limit (-170°): the forearm down."""
    q = joints_of(pose(left_hand=(0.0, 0.2, -0.6)))
    assert q == pytest.approx((-HALF_PI, 0.0, -HALF_PI - math.atan(3.0), 0.0, 0.0, 0.0), abs=1e-12)
    assert points_along(q, (0.0, 0.2, -0.6))
    assert elevation_deg(forearm_axis(q)) < -70.0
    assert math.degrees(q[2]) > -170.0


def test_arm_pointing_forward_and_up_at_45_degrees() -> None:
    """v = (0.4, 0, 0.4): q1 = 0, phi' = acos(0.4 / (0.4 sqrt 2)) = pi/4, q3 = -pi/4: the
    forearm 45° up."""
    q = joints_of(pose(left_hand=(0.4, 0.0, 0.4)))
    assert q[:3] == pytest.approx((0.0, 0.0, -math.pi / 4), abs=1e-12)
    assert elevation_deg(forearm_axis(q)) == pytest.approx(45.0, abs=1e-9)
    assert points_along(q, (1.0, 0.0, 1.0))


def test_arm_pointing_to_the_operators_right_across_the_body() -> None:
    """v = (0, -0.3, 0): q1 = -atan2(-0.3, 0) = pi/2: the forearm to the robot's right (-y)."""
    q = joints_of(pose(left_hand=(0.0, -0.3, 0.0)))
    assert q[0] == pytest.approx(HALF_PI)
    assert points_along(q, (0.0, -1.0, 0.0))


def test_right_arm_driving_follows_the_right_hand() -> None:
    """arm="right": the right hand drives, the left hand is ignored.

    Right arm out to the right: v = (0, -0.8, 0), q1 = pi/2, q3 = -pi/2; the left hand (raised)
    changes nothing.
    """
    right = RetargetConfig(mode="joints", arm="right")
    frame = pose(right_hand=(0.0, -0.8, 0.0), left_hand=(0.0, 0.2, 0.6))
    q = joints_of(frame, right)
    assert q == pytest.approx((HALF_PI, 0.0, -HALF_PI, 0.0, 0.0, 0.0))
    assert points_along(q, (0.0, -1.0, 0.0))


def test_right_arm_driving_needs_the_right_hand() -> None:
    right = Retargeter(RetargetConfig(mode="joints", arm="right"))
    assert right.step(pose(left_hand=(0.0, 0.8, 0.0))) is None


def test_right_arm_step_towards_the_camera_turns_joint2_as_the_left_arm_does() -> None:
    """SPEC 4: w = left_shoulder - right_shoulder whichever arm drives. w points to the operator's
    left (a = 0, b = 1), Rz^-1 = I: a step of 0.1 m towards the camera gives
    q2 = asin(0.1/0.59) > 0 with either arm."""
    for arm, hand in (("left", "left_hand"), ("right", "right_hand")):
        retargeter = Retargeter(RetargetConfig(mode="joints", arm=arm))
        retargeter.step(pose(**{hand: (0.6, 0.0, 0.0)}))
        q = retargeter.step(pose(neck_shift=(0.1, 0.0, 0.0), **{hand: (0.6, 0.0, 0.0)}))
        assert q is not None
        assert q[1] == pytest.approx(math.asin(0.1 / 0.59)), arm


# --- joint 2: stepping ---------------------------------------------------------------------------


def step_q(shift: Sequence[float], **calibration: Sequence[float] | None) -> tuple[float, ...]:
    """Calibrate on the side pose, then move the whole body by `shift` (robot-aligned)."""
    retargeter = Retargeter(JOINTS)
    retargeter.step(pose(left_hand=(0.0, 0.8, 0.0), **calibration))
    q = retargeter.step(pose(neck_shift=shift, left_hand=(0.0, 0.8, 0.0), **calibration))
    assert q is not None
    return q


def test_step_towards_the_camera_raises_joint2() -> None:
    """Shoulders along +Y: a = 0, b = 1, Rz^-1 = I, s = (0.1, 0, 0);
    q2 = pi/2 - acos(0.1/0.59) = asin(0.1/0.59) ≈ 0.1703; q3 = q2 - pi/2 - 0 follows it."""
    q = step_q((0.1, 0.0, 0.0))
    assert q[1] == pytest.approx(math.asin(0.1 / 0.59))
    assert q[2] == pytest.approx(math.asin(0.1 / 0.59) - HALF_PI)
    assert q[0] == pytest.approx(-HALF_PI)
    assert points_along(q, (0.0, 1.0, 0.0))  # the lean does not tilt the forearm


def test_step_away_from_the_camera_lowers_joint2() -> None:
    assert step_q((-0.1, 0.0, 0.0))[1] == pytest.approx(-math.asin(0.1 / 0.59))


def test_step_sideways_or_up_leaves_joint2_at_zero() -> None:
    """s = (0, 0.3, 0) or (0, 0, 0.1): s_x = 0, q2 = pi/2 - acos(0) = 0."""
    assert step_q((0.0, 0.3, 0.0))[1] == pytest.approx(0.0, abs=1e-12)
    assert step_q((0.0, 0.0, 0.1))[1] == pytest.approx(0.0, abs=1e-12)


def test_step_beyond_the_axis2_length_is_clipped() -> None:
    """s_x / 0.59 = 0.7 / 0.59 > 1 is clipped to 1: q2 = pi/2 - acos(1) = pi/2; and -pi/2 back."""
    assert step_q((0.7, 0.0, 0.0))[1] == pytest.approx(HALF_PI)
    assert step_q((-0.7, 0.0, 0.0))[1] == pytest.approx(-HALF_PI)


def test_step_of_a_turned_operator_is_measured_along_his_facing_direction() -> None:
    """The operator has turned 90° to his left: left shoulder at -X, right at +X, so
    w = (-0.4, 0, 0), a = -1, b = 0 and Rz^-1 = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]. He now faces +Y;
    a step of 0.1 m that way is s' = (0, 0.1, 0), s = (0.1, 0, 0), q2 = asin(0.1/0.59)."""
    turned = {"left_shoulder": (-0.2, 0.0, 0.0), "right_shoulder": (0.2, 0.0, 0.0)}
    assert step_q((0.0, 0.1, 0.0), **turned)[1] == pytest.approx(math.asin(0.1 / 0.59))
    assert step_q((0.1, 0.0, 0.0), **turned)[1] == pytest.approx(0.0, abs=1e-12)


def test_tilted_shoulders_divide_by_a2_plus_b2_as_eq_4_5_states() -> None:
    """w = (0, 0.3, 0.4), |w| = 0.5: a = 0, b = 0.6, a^2 + b^2 = 0.36 (the z row stays 1).
    s' = (0.05, 0, 0): s_x = (b 0.05 - a 0) / 0.36 = 0.0833.., q2 = asin(0.0833.. / 0.59)."""
    tilted = {"left_shoulder": (0.0, 0.15, 0.2), "right_shoulder": (0.0, -0.15, -0.2)}
    assert step_q((0.05, 0.0, 0.0), **tilted)[1] == pytest.approx(math.asin(0.05 / 0.6 / 0.59))


def test_calibration_neck_is_the_first_valid_frame_not_the_first_frame() -> None:
    """An invalid first frame (no left hand) at another place sets nothing: the first valid frame
    is the calibration, so its q2 is 0 and a later 0.1 m step gives asin(0.1/0.59)."""
    retargeter = Retargeter(JOINTS)
    assert retargeter.step(pose(neck_shift=(0.3, 0.0, 0.0))) is None
    q = retargeter.step(pose(left_hand=(0.0, 0.8, 0.0)))
    assert q is not None and q[1] == 0.0
    q = retargeter.step(pose(neck_shift=(0.1, 0.0, 0.0), left_hand=(0.0, 0.8, 0.0)))
    assert q is not None and q[1] == pytest.approx(math.asin(0.1 / 0.59))


def test_reset_takes_a_new_calibration_neck() -> None:
    retargeter = Retargeter(JOINTS)
    retargeter.step(pose(left_hand=(0.0, 0.8, 0.0)))
    retargeter.reset()
    q = retargeter.step(pose(neck_shift=(0.2, 0.0, 0.0), left_hand=(0.0, 0.8, 0.0)))
    assert q is not None and q[1] == 0.0


# --- IK target -----------------------------------------------------------------------------------


def test_ik_target_scales_and_offsets_the_robot_aligned_hand() -> None:
    """Hand at robot-aligned p = (-1.5, 0.3, 0.2) m (camera (0.3, -0.2, 1.5)):
    x = 1000 (-1.5) + 2000 = 500, y = 1000 (0.3) = 300 (same heading: the operator's left is
    the robot's left), z = 1000 (0.2) + 1200 = 1400 mm; orientation (0, 135, 0) degrees."""
    frame = SkeletonFrame(
        t_s=0.0,
        joints={
            "neck": to_camera_frame(NECK),
            "left_shoulder": to_camera_frame((-2.5, 0.2, 0.35)),
            "right_shoulder": to_camera_frame((-2.5, -0.2, 0.35)),
            "left_hand": [0.3, -0.2, 1.5],
        },
    )
    target = joints_of(frame, RetargetConfig(mode="ik"))
    assert target == pytest.approx((500.0, 300.0, 1400.0, 0.0, 135.0, 0.0))


def test_ik_target_of_the_spec_example_hand() -> None:
    """SPEC's sample left hand, camera (0.1, 0.06, 2.3) -> robot (-2.3, 0.1, -0.06):
    x = -2300 + 2000 = -300, y = 100, z = -60 + 1200 = 1140."""
    frame = SkeletonFrame(
        t_s=0.033,
        joints={
            "neck": [0.0, -0.35, 2.5],
            "left_shoulder": [0.2, -0.35, 2.5],
            "right_shoulder": [-0.2, -0.35, 2.5],
            "left_hand": [0.1, 0.06, 2.3],
        },
    )
    target = joints_of(frame, RetargetConfig(mode="ik"))
    assert target == pytest.approx((-300.0, 100.0, 1140.0, 0.0, 135.0, 0.0))


def test_ik_target_uses_the_configured_scale_offsets_and_orientation_and_arm() -> None:
    """Right hand at p = NECK + (0.5, -0.4, 0.1) = (-2.0, -0.4, 0.45); k = 500 mm/m, offsets
    (1000, 10, 800): x = -1000 + 1000 = 0, y = -200 + 10 = -190, z = 225 + 800 = 1025."""
    config = RetargetConfig(
        mode="ik",
        arm="right",
        ik_scale_mm_per_m=500.0,
        ik_offset_mm=(1000.0, 10.0, 800.0),
        ik_orientation_deg=(10.0, 90.0, -5.0),
    )
    target = joints_of(pose(right_hand=(0.5, -0.4, 0.1), left_hand=(0.0, 0.8, 0.0)), config)
    assert target == pytest.approx((0.0, -190.0, 1025.0, 10.0, 90.0, -5.0))


def test_ik_mode_also_needs_a_valid_frame() -> None:
    assert Retargeter(RetargetConfig(mode="ik")).step(pose(left_hand=None)) is None
