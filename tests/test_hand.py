"""Hand geometry of thesis 4.2.1: wrist quaternion and PCA hand direction from a point cloud."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st

from skeleton.axes import to_camera_frame
from teleop_server.comau.hand import (
    HandSegment,
    hand_segment_from_cloud,
    principal_direction,
    wrist_quaternion,
)
from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.errors import RetargetError
from teleop_server.skeleton import SkeletonFrame
from tests.arm_fk import angle_deg, flange_z
from tests.test_retarget import NECK, pose

HALF_PI = math.pi / 2


def rotate(quaternion: tuple[float, float, float, float], v: npt.ArrayLike) -> np.ndarray:
    """v rotated by the unit quaternion (qx, qy, qz, qw): v + 2 w (u × v) + 2 u × (u × v)."""
    qx, qy, qz, qw = quaternion
    u = np.array([qx, qy, qz])
    vec = np.asarray(v, dtype=float)
    return vec + 2.0 * qw * np.cross(u, vec) + 2.0 * np.cross(u, np.cross(u, vec))


# --- wrist quaternion ----------------------------------------------------------------------------

component = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)


@given(component, component, component)
@example(5e-324, 5e-324, -1.0)  # subnormal tilt off -z: the axis once came out of length sqrt(2)
def test_wrist_quaternion_takes_camera_z_onto_the_direction(x: float, y: float, z: float) -> None:
    norm = math.sqrt(x * x + y * y + z * z)
    assume(norm > 1e-3)
    quaternion = wrist_quaternion((x, y, z))
    assert quaternion is not None
    assert math.fsum(c * c for c in quaternion) == pytest.approx(1.0)
    np.testing.assert_allclose(rotate(quaternion, [0, 0, 1]), np.array([x, y, z]) / norm, atol=1e-9)


def test_wrist_quaternion_of_camera_z_is_the_identity() -> None:
    assert wrist_quaternion((0.0, 0.0, 2.0)) == (0.0, 0.0, 0.0, 1.0)


def test_wrist_quaternion_of_minus_z_turns_about_x() -> None:
    """z × d = 0 for d = -z: axis x, angle acos(-1) = pi: q = (1, 0, 0, cos pi/2)."""
    assert wrist_quaternion((0.0, 0.0, -1.0)) == pytest.approx((1.0, 0.0, 0.0, 0.0), abs=1e-15)


def test_wrist_quaternion_of_camera_x() -> None:
    """d = x: axis z × x = y, angle pi/2: q = (0, sin pi/4, 0, cos pi/4)."""
    s = math.sqrt(0.5)
    assert wrist_quaternion((1.0, 0.0, 0.0)) == pytest.approx((0.0, s, 0.0, s))


def test_wrist_quaternion_of_a_zero_vector_is_none() -> None:
    assert wrist_quaternion((0.0, 0.0, 0.0)) is None
    assert wrist_quaternion((1e-8, 0.0, 0.0)) is None


# --- PCA direction -------------------------------------------------------------------------------


def elongated_cloud(
    centre: npt.ArrayLike, axis: npt.ArrayLike, count: int = 300, seed: int = 3
) -> np.ndarray:
    """Points spread ±9 cm (uniform) along `axis` and 1 cm (normal) across it, around `centre`."""
    rng = np.random.default_rng(seed)
    u = np.asarray(axis, dtype=float)
    u /= np.linalg.norm(u)
    along = rng.uniform(-0.09, 0.09, size=(count, 1)) * u
    across = rng.normal(scale=0.01, size=(count, 3))
    across -= np.outer(across @ u, u)
    return np.asarray(centre, dtype=float) + along + across


CENTRE = np.array([0.2, 0.1, 2.2])
AXIS = np.array([0.6, -0.8, 0.0])


def test_pca_recovers_the_long_axis_pointing_away_from_the_elbow() -> None:
    """Elbow 30 cm behind the centroid along the axis: d · (centroid - elbow) > 0 means d ≈ +u."""
    found = principal_direction(elongated_cloud(CENTRE, AXIS), CENTRE - 0.3 * AXIS)
    assert found is not None
    centroid, direction = found
    np.testing.assert_allclose(centroid, CENTRE, atol=0.01)
    assert float(direction @ AXIS) > 0.999
    assert float(np.linalg.norm(direction)) == pytest.approx(1.0)


def test_pca_sign_follows_the_elbow_not_the_eigen_solver() -> None:
    """The same cloud with the elbow on the other side gives the opposite direction."""
    cloud = elongated_cloud(CENTRE, AXIS)
    ahead = principal_direction(cloud, CENTRE - 0.3 * AXIS)
    behind = principal_direction(cloud, CENTRE + 0.3 * AXIS)
    assert ahead is not None and behind is not None
    np.testing.assert_allclose(ahead[1], -behind[1])


def test_hand_segment_puts_wrist_and_fingertip_half_a_hand_either_side() -> None:
    """wrist = μ - 0.09 d, fingertip = μ + 0.09 d for L = 0.18 m."""
    cloud = elongated_cloud(CENTRE, AXIS)
    segment = hand_segment_from_cloud(cloud, CENTRE - 0.3 * AXIS, 0.18)
    assert segment is not None
    u = AXIS / np.linalg.norm(AXIS)
    np.testing.assert_allclose(segment.wrist, CENTRE - 0.09 * u, atol=0.01)
    np.testing.assert_allclose(segment.fingertip, CENTRE + 0.09 * u, atol=0.01)
    assert math.dist(segment.wrist, segment.fingertip) == pytest.approx(0.18)


def test_pca_has_no_direction_for_degenerate_clouds() -> None:
    elbow = CENTRE - 0.3 * AXIS
    assert principal_direction(np.zeros((0, 3)), elbow) is None
    assert principal_direction(CENTRE.reshape(1, 3), elbow) is None
    assert principal_direction(np.tile(CENTRE, (10, 1)), elbow) is None
    octahedron = CENTRE + 0.05 * np.vstack([np.eye(3), -np.eye(3)])  # Σ = (0.01/5) I: a tie
    assert principal_direction(octahedron, elbow) is None


def test_pca_without_an_elbow_or_with_a_sideways_elbow_cannot_be_signed() -> None:
    cloud = elongated_cloud(CENTRE, AXIS)
    assert principal_direction(cloud, None) is None
    centroid = cloud.mean(axis=0)
    sideways = centroid + 0.3 * np.array([0.0, 0.0, 1.0])  # perpendicular to the (planar) axis
    found = principal_direction(cloud, sideways)
    assert found is None or abs(float(found[1] @ (centroid - sideways))) >= 1e-6


def test_hand_segment_validates_its_fields() -> None:
    with pytest.raises(RetargetError):
        HandSegment(
            centroid=(0.0, 0.0, 0.0),
            direction=(2.0, 0.0, 0.0),
            wrist=(0.0, 0.0, 0.0),
            fingertip=(0.0, 0.0, 0.0),
        )
    with pytest.raises(RetargetError):
        HandSegment(
            centroid=(math.nan, 0.0, 0.0),
            direction=(1.0, 0.0, 0.0),
            wrist=(0.0, 0.0, 0.0),
            fingertip=(0.0, 0.0, 0.0),
        )


# --- the retargeter with a hand cloud ------------------------------------------------------------


def cloud_frame(axis_robot: npt.ArrayLike, *, with_elbow: bool = True) -> SkeletonFrame:
    """Arm straight forward (wrist at neck + (0.52, 0.2, 0)), the frame's own wrist/fingertip
    along the forearm, and a left-hand cloud centred 9 cm beyond the wrist along `axis_robot`."""
    axis = np.asarray(axis_robot, dtype=float)
    axis /= np.linalg.norm(axis)
    wrist = np.add(NECK, (0.52, 0.2, 0.0))
    centre = wrist + 0.09 * axis
    base = pose(
        left_hand=(0.6, 0.2, 0.0),
        left_elbow=(0.26, 0.2, 0.0) if with_elbow else None,
        left_wrist=(0.52, 0.2, 0.0),
        left_fingertip=(0.70, 0.2, 0.0),
    )
    cloud = to_camera_frame(elongated_cloud(centre, axis))
    return SkeletonFrame(t_s=0.0, joints=base.joints, hand_points={"left": cloud})


def flange_of(frame: SkeletonFrame) -> np.ndarray:
    q = Retargeter(RetargetConfig(mode="joints")).step(frame)
    assert q is not None
    return flange_z(q)


def test_a_hand_cloud_pointing_up_overrides_the_frames_wrist_points() -> None:
    """The frame's own wrist/fingertip lie along the arm (forward), the cloud points up: the
    cloud wins, the flange (full FK) points up as the hand does."""
    assert angle_deg(flange_of(cloud_frame((0.0, 0.0, 1.0))), (0.0, 0.0, 1.0)) < 1.5


def test_a_hand_cloud_pointing_down_points_the_flange_down() -> None:
    assert angle_deg(flange_of(cloud_frame((0.0, 0.0, -1.0))), (0.0, 0.0, -1.0)) < 1.5


def test_an_unsignable_cloud_falls_back_to_the_frames_points() -> None:
    """No elbow in the frame: the cloud's direction has no sign, so the frame's wrist/fingertip
    decide: the flange points forward along them."""
    flange = flange_of(cloud_frame((0, 0, 1), with_elbow=False))
    assert angle_deg(flange, (1.0, 0.0, 0.0)) < 1e-9


def test_the_other_hands_cloud_is_ignored() -> None:
    frame = cloud_frame((0.0, 0.0, 1.0))
    swapped = SkeletonFrame(
        t_s=0.0, joints=frame.joints, hand_points={"right": frame.hand_points["left"]}
    )
    assert angle_deg(flange_of(swapped), (1.0, 0.0, 0.0)) < 1e-9
