"""Kinematics of the Smart5 SiX: reference points, the URDF in pybullet, FK(IK) round trips."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet
import pytest

from c5g_client.profile import RobotProfile, load_profile
from comau_description.kinematics import (
    forward,
    inverse_all,
    inverse_nearest,
    inverse_nearest_values,
    matrix_to_zyz_deg,
    pose_from_cartesian_values,
    pose_to_cartesian_values,
    zyz_deg_to_matrix,
)

POSITION_TOL_M = 1e-6
ANGLE_TOL_RAD = 1e-6
# pybullet keeps link transforms in single precision on the way out (~1e-7 relative).
PYBULLET_TOL = 2e-6

PROFILE = load_profile()
GEOMETRY = PROFILE.geometry


def random_joints(rng: np.random.Generator, count: int) -> np.ndarray:
    """Joint vectors uniform inside the limits (joint 6 over its whole +-2700 deg)."""
    return rng.uniform(PROFILE.position_min_rad, PROFILE.position_max_rad, size=(count, 6))


def rotation_error_rad(a: np.ndarray, b: np.ndarray) -> float:
    """The angle of the rotation a^T b."""
    cos_angle = (np.trace(a.T @ b) - 1.0) / 2.0
    return float(math.acos(min(1.0, max(-1.0, cos_angle))))


@pytest.mark.parametrize(
    ("joints_deg", "expected"),
    [
        ((0, 0, 0, 0, 0, 0), (20.0, 0.0, 1782.07, 0.0, 0.0, 0.0)),
        ((0, 0, -90, 0, 90, 0), (797.07, 0.0, 1075.0, 0.0, 180.0, 0.0)),
    ],
    ids=["zero-pose", "calibration-pose"],
)
def test_forward_matches_the_reference_points(
    joints_deg: tuple[float, ...], expected: tuple[float, ...]
) -> None:
    position, rotation = forward(np.radians(joints_deg), GEOMETRY)
    values = pose_to_cartesian_values(position, rotation)
    np.testing.assert_allclose(values[:3], expected[:3], atol=1e-9)
    np.testing.assert_allclose(values[3:], expected[3:], atol=1e-9)


def test_home_is_the_calibration_pose() -> None:
    np.testing.assert_allclose(np.degrees(PROFILE.home_rad), (0, 0, -90, 0, 90, 0))


@pytest.mark.parametrize(
    ("axis", "delta_deg", "base_deg", "check"),
    [
        # joint 1 clockwise seen from above: the flange (forward of axis 1) moves to -y
        (0, 10.0, (0, 0, -90, 0, 90, 0), lambda d: d[1] < -0.05),
        # joint 2 leans the arm forward: +x
        (1, 10.0, (0, 0, 0, 0, 0, 0), lambda d: d[0] > 0.1),
        # joint 3 clockwise about Y: a negative value tilts the upright forearm forward
        (2, -10.0, (0, 0, 0, 0, 0, 0), lambda d: d[0] > 0.05),
        # joint 5 about +Y pitches the flange down (from the horizontal forearm)
        (4, 10.0, (0, 0, -90, 0, 0, 0), lambda d: d[2] < -0.01),
    ],
    ids=["joint-1", "joint-2", "joint-3", "joint-5"],
)
def test_positive_joint_directions_follow_the_robot_convention(
    axis: int, delta_deg: float, base_deg: tuple[float, ...], check: object
) -> None:
    base = np.radians(base_deg)
    moved = base.copy()
    moved[axis] += math.radians(delta_deg)
    displacement = forward(moved, GEOMETRY)[0] - forward(base, GEOMETRY)[0]
    assert callable(check)
    assert check(displacement), displacement


def test_joints_4_and_6_turn_about_minus_the_forearm_and_minus_the_flange_normal() -> None:
    # In the calibration pose the forearm points along +x and the flange normal along -z.
    base = PROFILE.home_rad
    rot0 = forward(base, GEOMETRY)[1]
    small = 1e-4
    for axis, direction in ((3, np.array([-1.0, 0, 0])), (5, np.array([0, 0, 1.0]))):
        moved = base.copy()
        moved[axis] += small
        delta = forward(moved, GEOMETRY)[1] @ rot0.T  # the rotation applied, in the base frame
        omega = np.array([delta[2, 1], delta[0, 2], delta[1, 0]]) / small
        np.testing.assert_allclose(omega, direction, atol=1e-3)


@pytest.fixture(scope="module")
def bullet() -> Iterator[tuple[int, int, list[int], int]]:
    client = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(str(PROFILE.urdf_path), useFixedBase=True, physicsClientId=client)
    names = {}
    links = {}
    for index in range(pybullet.getNumJoints(body, physicsClientId=client)):
        info = pybullet.getJointInfo(body, index, physicsClientId=client)
        names[info[1].decode()] = index
        links[info[12].decode()] = index
    yield client, body, [names[n] for n in PROFILE.joint_names], links[PROFILE.flange_link]
    pybullet.disconnect(physicsClientId=client)


def test_forward_matches_pybullet_on_random_joints(
    bullet: tuple[int, int, list[int], int],
) -> None:
    client, body, joints, flange = bullet
    rng = np.random.default_rng(7)
    for q in random_joints(rng, 300):
        for index, value in zip(joints, q, strict=True):
            pybullet.resetJointState(body, index, value, physicsClientId=client)
        state = pybullet.getLinkState(
            body, flange, computeForwardKinematics=True, physicsClientId=client
        )
        bullet_position = np.array(state[4])
        bullet_rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        position, rotation = forward(q, GEOMETRY)
        np.testing.assert_allclose(position, bullet_position, atol=PYBULLET_TOL)
        assert rotation_error_rad(rotation, bullet_rotation) < PYBULLET_TOL


def test_every_inverse_solution_reproduces_the_pose_and_the_seed_is_among_them() -> None:
    rng = np.random.default_rng(11)
    counts = []
    for q in random_joints(rng, 3000):
        position, rotation = forward(q, GEOMETRY)
        solutions = inverse_all(position, rotation, GEOMETRY)
        counts.append(len(solutions))
        assert 1 <= len(solutions) <= 8
        for solution in solutions:
            p, r = forward(solution, GEOMETRY)
            assert np.abs(p - position).max() < POSITION_TOL_M
            assert rotation_error_rad(r, rotation) < ANGLE_TOL_RAD
        wrapped = np.remainder(solutions - q + math.pi, 2 * math.pi) - math.pi
        assert np.abs(wrapped).max(axis=1).min() < ANGLE_TOL_RAD
    assert max(counts) == 8


def test_nearest_solution_is_the_seed_when_the_seed_is_current() -> None:
    rng = np.random.default_rng(12)
    out = np.zeros(6)
    for q in random_joints(rng, 3000):
        position, rotation = forward(q, GEOMETRY)
        result = inverse_nearest(position, rotation, q, PROFILE, out)
        assert result is out
        np.testing.assert_allclose(out, q, atol=ANGLE_TOL_RAD)


def test_nearest_solution_of_a_perturbed_seed_is_in_limits_reproduces_the_pose_and_is_nearest() -> (
    None
):
    rng = np.random.default_rng(13)
    for q in random_joints(rng, 1000):
        position, rotation = forward(q, GEOMETRY)
        current = np.clip(
            q + rng.normal(0.0, 0.05, 6), PROFILE.position_min_rad, PROFILE.position_max_rad
        )
        result = inverse_nearest(position, rotation, current, PROFILE)
        assert result is not None
        assert np.all(result >= PROFILE.position_min_rad)
        assert np.all(result <= PROFILE.position_max_rad)
        p, r = forward(result, GEOMETRY)
        assert np.abs(p - position).max() < POSITION_TOL_M
        assert rotation_error_rad(r, rotation) < ANGLE_TOL_RAD
        # q is a solution inside the limits: the result is at least as near the current joints
        assert np.sum((result - current) ** 2) <= np.sum((q - current) ** 2) + 1e-12


def test_joint_6_keeps_its_turns_and_joint_4_uses_its_full_stroke() -> None:
    q = np.radians([10.0, 30.0, -70.0, 200.0, 40.0, 2000.0])
    position, rotation = forward(q, GEOMETRY)
    result = inverse_nearest(position, rotation, q + 0.01, PROFILE)
    assert result is not None
    np.testing.assert_allclose(result, q, atol=1e-9)
    assert all(abs(row[5]) <= math.pi + 1e-12 for row in inverse_all(position, rotation, GEOMETRY))


def test_joint_6_near_its_limit_takes_the_turn_inside_the_limit() -> None:
    q = np.radians([0.0, 20.0, -80.0, 0.0, 50.0, 2699.0])
    position, rotation = forward(q, GEOMETRY)
    current = q.copy()
    current[5] = math.radians(2700.0)
    result = inverse_nearest(position, rotation, current, PROFILE)
    assert result is not None
    assert math.degrees(result[5]) == pytest.approx(2699.0)


def test_wrist_singularity_keeps_joint_4_and_reproduces_the_pose() -> None:
    q = np.radians([20.0, 10.0, -80.0, 35.0, 0.0, -40.0])
    position, rotation = forward(q, GEOMETRY)
    current = q.copy()
    current[3] = math.radians(50.0)  # axes 4 and 6 aligned: only q4 + q6 matters
    result = inverse_nearest(position, rotation, current, PROFILE)
    assert result is not None
    assert result[3] == pytest.approx(current[3])
    p, r = forward(result, GEOMETRY)
    assert np.abs(p - position).max() < POSITION_TOL_M
    assert rotation_error_rad(r, rotation) < ANGLE_TOL_RAD


def test_shoulder_singularity_keeps_joint_1() -> None:
    """The wrist centre on axis 1 (arm leaning back, forearm upright): joint 1 stays where it is."""
    lean = math.asin(-(GEOMETRY.a1_m + GEOMETRY.a2_m) / GEOMETRY.c2_m)  # wrist x = 0
    q = np.array([0.0, lean, lean, 0.0, math.radians(30.0), 0.0])
    position, rotation = forward(q, GEOMETRY)
    wrist = position - GEOMETRY.c4_m * rotation[:, 2]
    assert math.hypot(wrist[0], wrist[1]) < 1e-12
    current = q.copy()
    current[0] = math.radians(30.0)
    result = inverse_nearest(position, rotation, current, PROFILE)
    assert result is not None
    assert result[0] == pytest.approx(current[0])
    p, r = forward(result, GEOMETRY)
    assert np.abs(p - position).max() < POSITION_TOL_M
    assert rotation_error_rad(r, rotation) < ANGLE_TOL_RAD


def test_fully_stretched_arm_is_solved_and_a_millimetre_further_is_not() -> None:
    """At the edge of the workspace the elbow's acos argument is 1 up to rounding."""
    stretch = -math.atan2(GEOMETRY.a2_m, GEOMETRY.c3_m)  # theta3 that aligns forearm and upper arm
    q = np.array([0.3, math.radians(40.0), -stretch, 0.2, math.radians(30.0), 0.1])
    position, rotation = forward(q, GEOMETRY)
    result = inverse_nearest(position, rotation, q, PROFILE)
    assert result is not None
    np.testing.assert_allclose(result, q, atol=1e-6)
    wrist = position - GEOMETRY.c4_m * rotation[:, 2]
    shoulder = np.array(
        [GEOMETRY.a1_m * math.cos(q[0]), -GEOMETRY.a1_m * math.sin(q[0]), GEOMETRY.c1_m]
    )
    outward = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
    assert inverse_nearest(position + 1e-3 * outward, rotation, q, PROFILE) is None


@pytest.mark.parametrize(
    "position_m",
    [(3.0, 0.0, 1.0), (0.0, 0.0, -2.0), (0.0, 0.0, 3.5)],
    ids=["far-ahead", "far-below", "far-above"],
)
def test_a_pose_out_of_reach_has_no_solution(position_m: tuple[float, ...]) -> None:
    rotation = zyz_deg_to_matrix(0.0, 180.0, 0.0)
    assert inverse_all(position_m, rotation, GEOMETRY).shape == (0, 6)
    assert inverse_nearest(np.array(position_m), rotation, PROFILE.home_rad, PROFILE) is None


def test_a_pose_inside_the_base_is_unreachable_within_the_limits() -> None:
    """On axis 1 inside the turret, flange down: the arm could fold there, its limits do not."""
    position = np.array([0.0, 0.0, 0.30])
    rotation = zyz_deg_to_matrix(0.0, 180.0, 0.0)
    assert len(inverse_all(position, rotation, GEOMETRY)) > 0
    assert inverse_nearest(position, rotation, PROFILE.home_rad, PROFILE) is None


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_pose_gives_none_not_an_exception(bad: float) -> None:
    position = np.array([0.8, bad, 1.0])
    assert inverse_nearest(position, np.eye(3), PROFILE.home_rad, PROFILE) is None
    rotation = np.eye(3)
    rotation[0, 1] = bad
    assert inverse_nearest(np.array([0.8, 0.0, 1.0]), rotation, PROFILE.home_rad, PROFILE) is None


def test_calibration_packet_values_map_back_to_home() -> None:
    position, rotation = pose_from_cartesian_values([797.07, 0.0, 1075.0, 0.0, 180.0, 0.0])
    result = inverse_nearest(position, rotation, PROFILE.home_rad, PROFILE)
    assert result is not None
    np.testing.assert_allclose(result, PROFILE.home_rad, atol=1e-9)


def test_packet_values_path_equals_the_array_path() -> None:
    rng = np.random.default_rng(21)
    out = np.zeros(6)
    for q in random_joints(rng, 500):
        values = pose_to_cartesian_values(*forward(q, GEOMETRY))
        current = q + 0.01
        expected = inverse_nearest(*pose_from_cartesian_values(values), current, PROFILE)
        result = inverse_nearest_values(values, current, PROFILE, out)
        assert expected is not None
        assert result is out
        np.testing.assert_allclose(out, expected, atol=1e-12)
        np.testing.assert_allclose(out, q, atol=1e-6)


@pytest.mark.parametrize("index", range(6))
def test_packet_values_that_are_not_finite_give_none(index: int) -> None:
    values = np.array([797.07, 0.0, 1075.0, 0.0, 180.0, 0.0])
    values[index] = math.nan
    assert inverse_nearest_values(values, PROFILE.home_rad, PROFILE) is None


def test_packet_values_out_of_reach_give_none() -> None:
    values = [5000.0, 0.0, 1000.0, 0.0, 90.0, 0.0]
    assert inverse_nearest_values(values, PROFILE.home_rad, PROFILE) is None


def test_zyz_round_trips_on_random_angles() -> None:
    rng = np.random.default_rng(5)
    for phi, theta, psi in zip(
        rng.uniform(-180, 180, 2000),
        rng.uniform(0.01, 179.99, 2000),
        rng.uniform(-180, 180, 2000),
        strict=True,
    ):
        rotation = zyz_deg_to_matrix(phi, theta, psi)
        angles = matrix_to_zyz_deg(rotation)
        np.testing.assert_allclose(angles, (phi, theta, psi), atol=1e-7)
        np.testing.assert_allclose(zyz_deg_to_matrix(*angles), rotation, atol=1e-12)


def test_zyz_matrix_is_rz_ry_rz() -> None:
    def rz(a: float) -> np.ndarray:
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    def ry(a: float) -> np.ndarray:
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    phi, theta, psi = 30.0, 50.0, -70.0
    expected = rz(math.radians(phi)) @ ry(math.radians(theta)) @ rz(math.radians(psi))
    np.testing.assert_allclose(zyz_deg_to_matrix(phi, theta, psi), expected, atol=1e-15)


@pytest.mark.parametrize("theta", [0.0, 180.0, 1e-9, 180.0 - 1e-9])
@pytest.mark.parametrize(("phi", "psi"), [(30.0, 40.0), (-120.0, 75.0), (0.0, 0.0)])
def test_zyz_singularities_are_deterministic(phi: float, theta: float, psi: float) -> None:
    rotation = zyz_deg_to_matrix(phi, theta, psi)
    angles = matrix_to_zyz_deg(rotation)
    assert angles[0] == 0.0
    assert 0.0 <= angles[1] <= 180.0
    np.testing.assert_allclose(zyz_deg_to_matrix(*angles), rotation, atol=1e-9)
    assert matrix_to_zyz_deg(zyz_deg_to_matrix(*angles)) == pytest.approx(angles, abs=1e-9)


def test_pose_values_round_trip() -> None:
    values = np.array([512.5, -230.0, 1210.0, 45.0, 120.0, -60.0])
    position, rotation = pose_from_cartesian_values(values)
    np.testing.assert_allclose(position, values[:3] / 1000.0)
    np.testing.assert_allclose(pose_to_cartesian_values(position, rotation), values, atol=1e-9)


def test_inverse_accepts_plain_sequences() -> None:
    q = [0.1, 0.2, -1.0, 0.3, 0.4, 0.5]
    position, rotation = forward(q, GEOMETRY)
    result = inverse_nearest(position.tolist(), rotation.tolist(), q, PROFILE)
    assert result is not None
    np.testing.assert_allclose(result, q, atol=1e-9)


def test_the_profile_type_is_what_inverse_nearest_takes() -> None:
    assert isinstance(PROFILE, RobotProfile)
