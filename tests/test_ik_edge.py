"""The ik mode at the workspace edge and the singularities (SPEC 6 step 2,
`comau_description.kinematics.reach` and `singular`): every finite pose gets a solution, an
unreachable one the nearest reachable (brought back along the line to the shoulder, the orientation
kept), and the solution the loop follows is continuous through the wrist singularity and near the
shoulder and the elbow's full stretch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from c5g_client.modality import Modality
from c5g_client.profile import load_profile
from c5g_client.target import JointTargetStage
from comau_description.kinematics import forward, inverse_nearest, pose_to_cartesian_values
from comau_description.kinematics.geometry import opw_constants
from comau_description.kinematics.reach import EDGE_MARGIN_M, nearest_reachable, reach_m
from comau_description.kinematics.rotations import zyz
from comau_description.kinematics.singular import WRIST_FOLLOW_SIN
from protocol import Mode, Packet

PROFILE = load_profile()
GEOMETRY = PROFILE.geometry
K = opw_constants(GEOMETRY)
INNER, OUTER = reach_m(K)
LOW, HIGH = PROFILE.position_min_rad, PROFILE.position_max_rad


def rotation_error_rad(a: np.ndarray, b: np.ndarray) -> float:
    """The angle of the rotation a^T b (atan2 of its axis part and trace: exact near 0)."""
    m = a.T @ b
    axis = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    return math.atan2(0.5 * float(np.linalg.norm(axis)), 0.5 * (float(np.trace(m)) - 1.0))


def shoulder_of(q1: float) -> np.ndarray:
    """Axis 2 for joint 1 (sign -1: theta1 = -q1)."""
    t1 = K.signs[0] * q1 + K.offsets[0]
    return np.array([K.a1 * math.cos(t1), K.a1 * math.sin(t1), K.c1])


def wrist_centre(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    return position - K.c4 * rotation[:, 2]


Pose = tuple[np.ndarray, np.ndarray]


def solve(
    position: np.ndarray, rotation: np.ndarray, current: np.ndarray
) -> tuple[np.ndarray, float]:
    """`nearest_reachable` of a pose from the current joints: the solution and the distance."""
    out = np.full(6, np.nan)
    flat = list(rotation.ravel())
    distance = nearest_reachable(list(position), flat, list(current), PROFILE, out)
    return out, distance


def follow(poses: list[Pose], start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The solutions the loop would follow, each from the previous one; and how far each pose
    was brought back (m)."""
    current = start.copy()
    solutions, brought = [], []
    for position, rotation in poses:
        current, distance = solve(position, rotation, current)
        solutions.append(current)
        brought.append(distance)
    return np.array(solutions), np.array(brought)


def wrist_path(q_arm: tuple[float, ...], offset_deg: float, count: int) -> list[np.ndarray]:
    """Joint vectors whose flange approach crosses the forearm's axis on a straight line passing
    `offset_deg` from it (joint 5 from 20° down to `offset_deg` and up again, joint 4 turning by
    180° on the way), joints 4 + 6 constant: what an operator's slowly turning hand asks."""
    rows = []
    for x in np.linspace(-20.0, 20.0, count):
        t5 = math.radians(math.hypot(x, offset_deg))
        t4 = math.atan2(offset_deg, x)
        t6 = 0.4 - t4
        q4, q5, q6 = (
            (t - o) * s for t, o, s in zip((t4, t5, t6), K.offsets[3:], K.signs[3:], strict=True)
        )
        rows.append(np.array([*q_arm, q4, q5, q6]))
    return rows


def test_a_stream_leaving_the_workspace_and_coming_back_through_the_wrist_singularity() -> None:
    """The flange pushed out along the line from the shoulder to 0.4 m beyond reach and back,
    while its orientation passes 0.5° from the wrist singularity. Every pose gets a solution
    inside the limits; a pose beyond the edge has its wrist centre on the line to the shoulder
    at the edge, its orientation kept; joint 4 does not turn by the exact solution's 180°, the
    joints move by a few degrees a step, and once inside again the solution is the exact one."""
    q_arm = (0.3, math.radians(40.0), math.radians(-50.0))
    joints = wrist_path(q_arm, 0.5, 81)
    poses = [forward(q, GEOMETRY) for q in joints]
    shoulder = shoulder_of(q_arm[0])
    pushed = []
    last = len(poses) - 1
    for k, (position, rotation) in enumerate(poses):
        centre = wrist_centre(position, rotation)
        distance = float(np.linalg.norm(centre - shoulder))
        outward = (centre - shoulder) / distance
        push = (OUTER + 0.4 - distance) * math.sin(math.pi * k / last)
        pushed.append((position + push * outward, rotation))
    solutions, brought = follow(pushed, joints[0])
    assert np.all(np.isfinite(solutions))
    assert np.all(solutions >= LOW - 1e-12) and np.all(solutions <= HIGH + 1e-12)
    for q, (position, rotation), distance in zip(solutions, pushed, brought, strict=True):
        reached, reached_rotation = forward(q, GEOMETRY)
        centre = wrist_centre(reached, reached_rotation)
        asked = wrist_centre(position, rotation)
        if distance > 0.0:
            assert np.linalg.norm(centre - shoulder) == pytest.approx(OUTER, abs=1e-9)
            towards = (asked - shoulder) / np.linalg.norm(asked - shoulder)
            along = (centre - shoulder) / np.linalg.norm(centre - shoulder)
            assert np.allclose(along, towards, atol=1e-9)
            assert distance == pytest.approx(np.linalg.norm(asked - centre), abs=1e-9)
        sin5 = abs(math.sin(q[4]))
        error = rotation_error_rad(reached_rotation, rotation)
        assert error < (1e-9 if sin5 >= WRIST_FOLLOW_SIN else math.radians(5.0))
    assert brought[0] == 0.0 and brought[-1] == 0.0
    assert brought.max() == pytest.approx(0.4)
    assert 0 < np.count_nonzero(brought) < len(brought) - 2
    steps = np.degrees(np.abs(np.diff(solutions, axis=0)))
    assert steps[:, :3].max() < 15.0  # the elbow stretching to the edge, at a finite rate
    assert steps[:, 3].max() < 25.0  # joint 4 never flips
    # joints 4 and 6 do not spin against each other: their OPW sum follows the pose's
    sums = K.signs[3] * solutions[:, 3] + K.signs[5] * solutions[:, 5]
    assert np.degrees(np.abs(np.diff(sums))).max() < 25.0
    exact = [inverse_nearest(p, r, q, PROFILE) for (p, r), q in zip(poses, joints, strict=True)]
    exact_q4 = np.degrees([e[3] for e in exact if e is not None])
    # the exact solution turns joint 4 by 180° on that pass, 45° a step at its fastest
    assert np.ptp(exact_q4) > 170.0 and np.abs(np.diff(exact_q4)).max() > 40.0
    # back inside, away from the singularity: the exact solution nearest the previous one
    final = inverse_nearest(*pushed[-1], solutions[-2], PROFILE)
    assert final is not None
    np.testing.assert_allclose(solutions[-1], final, atol=1e-9)


def test_passing_exactly_through_the_wrist_singularity_keeps_joint_4() -> None:
    """Joint 5 from +20° through 0 to -20° with joints 4 and 6 fixed: the solution is the exact
    one all the way, joint 4 where it was."""
    q_arm = (0.3, math.radians(40.0), math.radians(-50.0))
    joints = [np.array([*q_arm, 0.7, math.radians(d), -0.2]) for d in np.linspace(20.0, -20.0, 41)]
    solutions, brought = follow([forward(q, GEOMETRY) for q in joints], joints[0])
    assert np.all(brought == 0.0)
    np.testing.assert_allclose(solutions, np.array(joints), atol=1e-9)


def test_a_target_sliding_along_the_edge_moves_the_arm_smoothly() -> None:
    """The wrist centre asked 0.2 m beyond reach, sweeping 60° about axis 1 and 40° up: brought
    back to the edge (the elbow bent a few degrees, not stretched), joints 1-3 moving a degree a
    step at most, joint 3 off the full stretch."""
    rotation = np.array(zyz(0.0, math.radians(135.0), 0.0)).reshape(3, 3)
    poses = []
    for k in range(61):
        bearing, elevation = math.radians(-30.0 + k), math.radians(-10.0 + 40.0 * k / 60)
        shoulder = shoulder_of(-bearing)
        c, s = math.cos(elevation), math.sin(elevation)
        ray = np.array([c * math.cos(bearing), c * math.sin(bearing), s])
        centre = shoulder + (OUTER + 0.2) * ray
        poses.append((centre + K.c4 * rotation[:, 2], rotation))
    inside = poses[0][0] - 0.25 * poses[0][0] / np.linalg.norm(poses[0][0])
    start = inverse_nearest(inside, rotation, PROFILE.home_rad, PROFILE)
    assert start is not None
    solutions, brought = follow(poses, start)
    assert np.all(brought[1:] == pytest.approx(0.2, abs=1e-9))
    assert np.degrees(np.abs(np.diff(solutions[1:, :3], axis=0))).max() < 1.5
    stretch = math.degrees(math.atan2(K.a2, K.c3)) * K.signs[2] * -1.0  # q3 of the full stretch
    assert np.all(np.abs(np.degrees(solutions[1:, 2]) - stretch) > 3.0)


def test_passing_near_axis_1_keeps_joint_1_continuous() -> None:
    """The wrist centre passing 5 mm from axis 1 (the arm leaning back over its base): the exact
    joint 1 swings by nearly 180° on the way, into its limit; the followed one holds joint 1
    within 10 mm of the axis and leans the arm over instead, joint 1 moving by at most 40° in
    all (25° a step at most, as it catches up leaving the hold), the flange within the hold's
    10 mm of the pose asked."""
    # Joint 2 leaning back 30°, joint 3 such that the wrist centre is on axis 1:
    # c2 sin θ2 + κ sin(θ2 + θ3 + ψ3) + a1 = 0.
    t2 = math.radians(-30.0)
    t3 = math.asin(-(K.c2 * math.sin(t2) + K.a1) / K.kappa) - K.psi3 - t2
    base = np.array([0.0, t2 * K.signs[1], t3 * K.signs[2], 0.0, math.radians(30.0), 0.0])
    position, rotation = forward(base, GEOMETRY)
    poses = [(position + np.array([x, 0.005, 0.0]), rotation) for x in np.linspace(-0.06, 0.06, 61)]
    start = inverse_nearest(*poses[0], base, PROFILE)
    assert start is not None
    solutions, brought = follow(poses, start)
    assert np.all(brought == 0.0)
    assert np.degrees(np.abs(np.diff(solutions, axis=0))).max() < 25.0
    assert np.degrees(np.ptp(solutions[:, 0])) < 40.0
    for q, (p, _) in zip(solutions, poses, strict=True):
        reached, _ = forward(q, GEOMETRY)
        assert np.linalg.norm(reached - p) < 0.01 + 1e-9
    exact = [inverse_nearest(p, r, start, PROFILE) for p, r in poses]
    assert np.degrees(np.ptp([e[0] for e in exact if e is not None])) > 150.0


def test_a_pose_behind_the_base_is_clamped_into_joint_1s_limit() -> None:
    """Joint 1 would need 178° (its limit is 170°): joint 1 at 170°, the rest solved for the arm
    that is there, the orientation kept; the distance brought back is the flange's, by FK."""
    q = np.radians([178.0, 30.0, -70.0, 10.0, 50.0, 0.0])
    position, rotation = forward(q, GEOMETRY)
    start = np.radians([165.0, 30.0, -70.0, 10.0, 50.0, 0.0])
    out, distance = solve(position, rotation, start)
    assert math.degrees(out[0]) == pytest.approx(170.0)
    reached, reached_rotation = forward(out, GEOMETRY)
    assert distance == pytest.approx(float(np.linalg.norm(reached - position)), abs=1e-12)
    assert 0.0 < distance < 0.2
    assert rotation_error_rad(reached_rotation, rotation) < 1e-9


positions = st.tuples(*(st.floats(min_value=-3.0, max_value=3.0) for _ in range(3)))
angles = st.tuples(*(st.floats(min_value=-math.pi, max_value=math.pi) for _ in range(3)))


@settings(max_examples=200, deadline=None)
@given(positions, angles, st.integers(min_value=0, max_value=2**32 - 1))
def test_every_finite_pose_gets_a_solution_inside_the_limits(
    position: tuple[float, float, float], euler: tuple[float, float, float], seed: int
) -> None:
    """Any pose, any current joints: a finite solution inside the limits; the flange it reaches
    is no further from the pose asked than the distance reported, plus the wrist's follow band
    (c4 sin 5°) and the shoulder band (20 mm) near those singularities; a reachable pose away from
    them is reached exactly (0 reported)."""
    rng = np.random.default_rng(seed)
    current = rng.uniform(LOW, HIGH)
    rotation = np.array(zyz(*euler)).reshape(3, 3)
    out, distance = solve(np.array(position), rotation, current)
    assert math.isfinite(distance) and distance >= 0.0
    assert np.all(out >= LOW - 1e-12) and np.all(out <= HIGH + 1e-12)
    reached, _ = forward(out, GEOMETRY)
    slack = K.c4 * WRIST_FOLLOW_SIN + 0.02 + 1e-9
    assert np.linalg.norm(reached - np.array(position)) <= distance + slack


def packet(seq: int, values: list[float]) -> Packet:
    return Packet(seq=seq, values=tuple(values), mode=Mode.CARTESIAN)


def test_the_stage_counts_poses_brought_back_by_distance() -> None:
    """Reachable, 5 mm, 50 mm, 0.5 m and 3 m beyond the edge: all applied, four clamped and
    brought back, one in each bin, the furthest reported."""
    stage = JointTargetStage(PROFILE, Modality.CRCOPEN_POS_ABSOLUTE)
    stage.enter(PROFILE.home_rad)
    down = np.array(zyz(0.0, math.pi, 0.0)).reshape(3, 3)
    shoulder = shoulder_of(0.0)
    direction = np.array([math.cos(0.3), 0.0, math.sin(0.3)])
    target, out = PROFILE.home_rad.copy(), np.zeros(6)
    for seq, beyond in enumerate((-0.1, 0.005, 0.05, 0.5, 3.0), start=1):
        centre = shoulder + (OUTER + EDGE_MARGIN_M + beyond) * direction
        values = pose_to_cartesian_values(centre + K.c4 * down[:, 2], down)
        assert stage.compute(packet(seq, list(values)), target, PROFILE.home_rad, out)
    assert stage.clamped == stage.brought_back == 4
    assert stage.ik_unreachable == 0
    assert stage.brought_back_by_mm == [0, 1, 1, 1, 1]
    section = stage.report_section()
    assert section["max_mm"] == pytest.approx(3001.0, abs=1e-6)
    assert section["count_by_mm"] == {"<1": 0, "1-10": 1, "10-100": 1, "100-1000": 1, ">=1000": 1}


def test_an_i_packet_outside_the_absolute_modality_is_still_unreachable() -> None:
    stage = JointTargetStage(PROFILE, Modality.CRCOPEN_POS_RELATIVE)
    stage.enter(PROFILE.home_rad)
    values = list(pose_to_cartesian_values(*forward(PROFILE.home_rad, GEOMETRY)))
    assert not stage.compute(packet(1, values), PROFILE.home_rad, PROFILE.home_rad, np.zeros(6))
    assert (stage.ik_unreachable, stage.clamped) == (1, 0)
