"""The pybullet stand-in: home pose, tracking, limits, several sims, clean shutdown."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet
import pytest

from c5g_client.profile import load_profile
from c5g_client.sim import RobotSim
from comau_description.kinematics import forward
from lpc.errors import ConfigError

PROFILE = load_profile()
PERIOD_S = 0.002
# A slow, smooth, limit-respecting move must be followed to within this (rad). The servo
# follows to ~1e-6 rad (benchmarks/bench_kinematics.py); this leaves room for other machines.
TRACKING_TOL_RAD = 1e-3
# Measured positions on an in-limit command: the servo sags under gravity by ~1e-6 rad.
LIMIT_TOL_RAD = 1e-4
BULLET_LIMIT_TOL_RAD = 5e-3


def smooth_move(start: np.ndarray, goal: np.ndarray, duration_s: float, t_s: float) -> np.ndarray:
    """A cosine blend from start to goal: zero velocity at both ends."""
    s = 0.5 - 0.5 * math.cos(math.pi * min(1.0, t_s / duration_s))
    return start + (goal - start) * s


def test_starts_at_the_calibration_pose() -> None:
    out = np.full(6, np.nan)
    with RobotSim(PROFILE, PERIOD_S) as sim:
        assert sim.read_positions(out) is out
        np.testing.assert_allclose(out, PROFILE.home_rad, atol=1e-12)
        for _ in range(100):
            sim.step()
        sim.read_positions(out)
        np.testing.assert_allclose(out, PROFILE.home_rad, atol=1e-4)


def test_starts_where_initial_rad_says() -> None:
    start = np.radians([10.0, 20.0, -60.0, 5.0, 30.0, 400.0])
    out = np.zeros(6)
    with RobotSim(PROFILE, PERIOD_S, initial_rad=start) as sim:
        np.testing.assert_allclose(sim.read_positions(out), start, atol=1e-12)


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ConfigError, match="period_s"):
        RobotSim(PROFILE, 0.0)
    with pytest.raises(ConfigError, match="initial_rad"):
        RobotSim(PROFILE, PERIOD_S, initial_rad=[0.0, 1.0])
    with pytest.raises(ConfigError, match="outside the joint limits"):
        RobotSim(PROFILE, PERIOD_S, initial_rad=[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])


def test_tracks_a_slow_commanded_move_closely() -> None:
    start = PROFILE.home_rad.copy()
    goal = start + np.radians([40.0, 25.0, -30.0, 90.0, -40.0, 180.0])
    duration_s = 2.0
    out = np.zeros(6)
    errors = []
    with RobotSim(PROFILE, PERIOD_S) as sim:
        for k in range(1, int(duration_s / PERIOD_S) + 100):
            command = smooth_move(start, goal, duration_s, k * PERIOD_S)
            sim.command(command)
            sim.step()
            errors.append(np.abs(sim.read_positions(out) - command).max())
    assert max(errors) < TRACKING_TOL_RAD
    np.testing.assert_allclose(out, goal, atol=TRACKING_TOL_RAD)
    # and the arm really moved: the flange went somewhere else
    moved = np.linalg.norm(forward(out, PROFILE.geometry)[0] - forward(start, PROFILE.geometry)[0])
    assert moved > 0.3


def test_stays_within_the_limits_on_a_move_to_the_limits() -> None:
    start = PROFILE.home_rad.copy()
    goal = PROFILE.position_max_rad.copy()
    goal[5] = math.radians(540.0)  # 424 deg/s peak, under the 550 deg/s limit
    out = np.zeros(6)
    with RobotSim(PROFILE, PERIOD_S) as sim:
        for k in range(1, 1200):
            sim.command(smooth_move(start, goal, 2.0, k * PERIOD_S))
            sim.step()
            sim.read_positions(out)
            assert np.all(out <= PROFILE.position_max_rad + LIMIT_TOL_RAD)
            assert np.all(out >= PROFILE.position_min_rad - LIMIT_TOL_RAD)
    np.testing.assert_allclose(out, goal, atol=TRACKING_TOL_RAD)


def test_the_urdf_limits_stop_a_command_beyond_them() -> None:
    """The client clamps its commands; should one get through, the URDF's joint limits hold it."""
    beyond = PROFILE.position_min_rad - np.radians(20.0)
    beyond[5] = PROFILE.home_rad[5]  # joint 6 has 15 turns of stroke: leave it
    start = PROFILE.home_rad.copy()
    out = np.zeros(6)
    with RobotSim(PROFILE, PERIOD_S) as sim:
        for k in range(1, 1500):
            sim.command(smooth_move(start, beyond, 2.0, k * PERIOD_S))
            sim.step()
            sim.read_positions(out)
            # pybullet's limits are stiff constraints, not rigid: a few mrad under a full motor
            assert np.all(out >= PROFILE.position_min_rad - BULLET_LIMIT_TOL_RAD)
    np.testing.assert_allclose(out[:5], PROFILE.position_min_rad[:5], atol=BULLET_LIMIT_TOL_RAD)


def test_two_sims_coexist_independently() -> None:
    a_out = np.zeros(6)
    b_out = np.zeros(6)
    with RobotSim(PROFILE, PERIOD_S) as a, RobotSim(PROFILE, 0.004) as b:
        assert a.client_id != b.client_id
        start = PROFILE.home_rad.copy()
        goal = start + np.radians([30.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        for k in range(1, 600):
            a.command(smooth_move(start, goal, 1.0, k * PERIOD_S))
            a.step()
            b.command(start)
            b.step()
        np.testing.assert_allclose(a.read_positions(a_out), goal, atol=TRACKING_TOL_RAD)
        np.testing.assert_allclose(b.read_positions(b_out), start, atol=TRACKING_TOL_RAD)
        assert pybullet.getPhysicsEngineParameters(physicsClientId=b.client_id)[
            "fixedTimeStep"
        ] == pytest.approx(0.004)


def test_gui_without_a_display_is_a_config_error_not_an_exit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(ConfigError, match="display"):
        RobotSim(PROFILE, PERIOD_S, gui=True)


def test_close_is_idempotent_and_disconnects() -> None:
    sim = RobotSim(PROFILE, PERIOD_S)
    client = sim.client_id
    assert pybullet.isConnected(physicsClientId=client)
    sim.close()
    sim.close()
    assert sim.client_id == -1
    assert not pybullet.isConnected(physicsClientId=client)


def test_context_manager_closes_on_error() -> None:
    with pytest.raises(RuntimeError, match="boom"), RobotSim(PROFILE, PERIOD_S) as sim:
        client = sim.client_id
        raise RuntimeError("boom")
    assert not pybullet.isConnected(physicsClientId=client)


def _primitive_inertia(mass: float, geometry: ET.Element, rpy: str) -> np.ndarray:
    """Diagonal inertia of a solid box or cylinder about its centre, in the link frame."""
    box = geometry.find("box")
    if box is not None:
        sx, sy, sz = (float(v) for v in box.get("size", "").split())
        return mass / 12.0 * np.array([sy * sy + sz * sz, sx * sx + sz * sz, sx * sx + sy * sy])
    cylinder = geometry.find("cylinder")
    assert cylinder is not None
    radius, length = float(cylinder.get("radius", "")), float(cylinder.get("length", ""))
    axial, radial = mass * radius**2 / 2.0, mass * (3 * radius**2 + length**2) / 12.0
    along = {"0 0 0": 2, "0 1.5707963267948966 0": 0, "1.5707963267948966 0 0": 1}[rpy]
    inertia = np.full(3, radial)
    inertia[along] = axial
    return inertia


def test_urdf_masses_and_inertias_are_those_of_its_primitives() -> None:
    root = ET.parse(PROFILE.urdf_path).getroot()
    total_kg = 0.0
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if link.get("name") == "world":
            assert inertial is None  # the fixed world frame carries nothing
            continue
        assert inertial is not None, link.get("name")
        mass = float(inertial.find("mass").get("value", ""))  # type: ignore[union-attr]
        total_kg += mass
        tensor = inertial.find("inertia")
        assert tensor is not None
        diagonal = np.array([float(tensor.get(k, "")) for k in ("ixx", "iyy", "izz")])
        assert all(float(tensor.get(k, "")) == 0.0 for k in ("ixy", "ixz", "iyz"))
        collision = link.find("collision")
        assert collision is not None
        origin = collision.find("origin")
        assert origin is not None
        geometry = collision.find("geometry")
        assert geometry is not None
        expected = _primitive_inertia(mass, geometry, origin.get("rpy", ""))
        np.testing.assert_allclose(diagonal, expected, rtol=1e-4, atol=1e-6)
        assert diagonal[0] + diagonal[1] >= diagonal[2]  # a physical inertia tensor
        centre = inertial.find("origin")
        assert centre is not None
        assert centre.get("xyz") == origin.get("xyz")
    assert total_kg == pytest.approx(160.0)  # the data sheet's weight


def test_pybullet_uses_the_urdf_masses() -> None:
    with RobotSim(PROFILE, PERIOD_S) as sim:
        links = range(-1, pybullet.getNumJoints(sim.body_id, physicsClientId=sim.client_id))
        masses = [
            pybullet.getDynamicsInfo(sim.body_id, link, physicsClientId=sim.client_id)[0]
            for link in links
        ]
        joint_2 = next(
            link
            for link in links[1:]
            if pybullet.getJointInfo(sim.body_id, link, physicsClientId=sim.client_id)[1]
            == PROFILE.joint_names[1].encode()
        )
        inertia = pybullet.getDynamicsInfo(sim.body_id, joint_2, physicsClientId=sim.client_id)[2]
    assert sum(masses) == pytest.approx(160.0)
    assert min(inertia) > 0.0
