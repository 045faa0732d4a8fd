"""The NAO stand-in: the bundled URDF, the profile, the constant-speed arms, posture and walk."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from nao_client.errors import NaoConfigError, NaoProfileError
from nao_client.motion import ConstantSpeedInterpolator
from nao_client.profile import ARM_JOINTS, BUNDLED_PROFILE, load_nao_profile
from nao_client.sim import NaoSim

PERIOD_S = 0.01
PROFILE = load_nao_profile()


def test_bundled_urdf_has_naos_42_revolute_joints_and_no_meshes() -> None:
    root = ET.parse(PROFILE.urdf).getroot()
    revolute = [j for j in root.iter("joint") if j.get("type") == "revolute"]
    assert len(revolute) == 42
    assert not list(root.iter("mesh"))
    assert len(PROFILE.joints) == 42


def test_arm_limits_are_naos() -> None:
    lower, upper = PROFILE.arm_limits_rad()
    assert ARM_JOINTS[:3] == ("LShoulderPitch", "LShoulderRoll", "LElbowRoll")
    assert lower == pytest.approx([-2.08567, -0.314159, -1.54462, -2.08567, -1.32645, 0.0349066])
    assert upper == pytest.approx([2.08567, 1.32645, -0.0349066, 2.08567, 0.314159, 1.54462])


def test_arm_speed_is_a_fraction_of_the_urdf_maximum() -> None:
    speeds = PROFILE.arm_speed_rad_s()
    maxima = [PROFILE.joint(n).velocity_rad_s for n in ARM_JOINTS]
    assert speeds == pytest.approx(np.multiply(maxima, PROFILE.arm_speed_fraction))


def test_a_posture_outside_the_limits_is_refused(tmp_path: Path) -> None:
    raw = json.loads(BUNDLED_PROFILE.read_text())
    raw["urdf"] = str(PROFILE.urdf)
    raw["postures"]["stand"]["LKneePitch"] = 3.0
    path = tmp_path / "nao.json"
    path.write_text(json.dumps(raw))
    with pytest.raises(NaoProfileError, match=r"postures\.stand\.LKneePitch = 3.0 is outside"):
        load_nao_profile(path)


def test_an_unknown_joint_or_a_bad_file_is_one_line(tmp_path: Path) -> None:
    raw = json.loads(BUNDLED_PROFILE.read_text())
    raw["urdf"] = str(PROFILE.urdf)
    raw["postures"]["crouch"]["Tail"] = 0.0
    path = tmp_path / "nao.json"
    path.write_text(json.dumps(raw))
    with pytest.raises(NaoProfileError, match="no joint 'Tail'"):
        load_nao_profile(path)
    path.write_text("{")
    with pytest.raises(NaoProfileError, match="cannot read the profile"):
        load_nao_profile(path)


def test_constant_speed_moves_each_joint_at_its_speed_and_lands_on_target() -> None:
    interp = ConstantSpeedInterpolator(
        speed_rad_s=[1.0, 2.0], lower_rad=[-3, -3], upper_rad=[3, 3], period_s=PERIOD_S
    )
    interp.reset(np.array([0.0, 0.0]))
    interp.set_target(np.array([0.5, -0.05]))
    interp.step()
    assert interp.position == pytest.approx([0.01, -0.02])
    assert interp.velocity == pytest.approx([1.0, -2.0])
    for _ in range(100):
        interp.step()
    assert interp.position == pytest.approx([0.5, -0.05])
    assert interp.velocity == pytest.approx([0.0, 0.0])


def test_constant_speed_clamps_targets_and_holds_where_it_is() -> None:
    interp = ConstantSpeedInterpolator(
        speed_rad_s=[1.0], lower_rad=[-0.2], upper_rad=[0.2], period_s=PERIOD_S
    )
    interp.reset(np.array([0.0]))
    interp.set_target(np.array([5.0]))
    assert interp.target == pytest.approx([0.2])
    interp.step()
    interp.hold()
    interp.step()
    assert interp.position == pytest.approx([0.01])


def test_constant_speed_refuses_a_bad_speed() -> None:
    with pytest.raises(NaoConfigError, match="positive"):
        ConstantSpeedInterpolator(speed_rad_s=[0.0], lower_rad=[0], upper_rad=[1], period_s=0.01)


@pytest.fixture
def sim() -> NaoSim:
    with NaoSim(PROFILE, PERIOD_S) as nao:
        yield nao


def _run(sim: NaoSim, arms: np.ndarray, seconds: float) -> None:
    for _ in range(round(seconds / PERIOD_S)):
        sim.command(arms)
        sim.step()


def test_nao_starts_crouched_and_stands_up_taller(sim: NaoSim) -> None:
    out = np.zeros(6)
    sim.read_positions(out)
    crouch = PROFILE.posture_rad("crouch")
    assert out == pytest.approx([crouch[n] for n in ARM_JOINTS], abs=1e-6)
    crouched_z = sim.torso_height_m()
    sim.set_walk(0.0, 0.0, 0.0, True)
    _run(sim, out.copy(), 4.0)
    assert sim.standing
    assert sim.torso_height_m() > crouched_z + 0.05


def test_arms_follow_the_constant_speed_command(sim: NaoSim) -> None:
    lower, upper = PROFILE.arm_limits_rad()
    interp = ConstantSpeedInterpolator(
        speed_rad_s=PROFILE.arm_speed_rad_s(), lower_rad=lower, upper_rad=upper, period_s=PERIOD_S
    )
    out = np.zeros(6)
    interp.reset(sim.read_positions(out))
    goal = np.array([0.0, 1.0, -1.0, 0.2, -1.0, 1.0])
    interp.set_target(goal)
    worst = 0.0
    for _ in range(150):
        interp.step()
        sim.command(interp.position)
        sim.step()
        worst = max(worst, float(np.abs(sim.read_positions(out) - interp.position).max()))
    assert out == pytest.approx(goal, abs=1e-3)
    assert worst < 0.01


def test_a_crouched_nao_does_not_walk(sim: NaoSim) -> None:
    sim.set_walk(0.1, 0.0, 0.0, False)
    _run(sim, np.zeros(6), 1.0)
    assert (sim.x_m, sim.y_m, sim.yaw_rad) == (0.0, 0.0, 0.0)


def test_standing_it_walks_by_the_velocity_in_its_heading(sim: NaoSim) -> None:
    sim.set_walk(0.0, 0.0, 0.0, True)
    _run(sim, np.zeros(6), 4.0)
    sim.set_walk(0.0, 0.0, math.pi / 2, True)  # a quarter turn in one second
    _run(sim, np.zeros(6), 1.0)
    assert sim.yaw_rad == pytest.approx(math.pi / 2)
    sim.set_walk(0.1, 0.0, 0.0, True)  # then forwards: along +y of the floor
    _run(sim, np.zeros(6), 1.0)
    assert (sim.x_m, sim.y_m) == pytest.approx((0.0, 0.1), abs=1e-9)
    record = sim.base_record().columns
    assert record["base_y"][-1] == pytest.approx(0.1)
    assert set(record["posture"]) == {1.0}


def test_without_walk_packets_the_walk_stops(sim: NaoSim) -> None:
    sim.set_walk(0.0, 0.0, 0.0, True)
    _run(sim, np.zeros(6), 4.0)
    sim.set_walk(0.1, 0.0, 0.0, True)
    _run(sim, np.zeros(6), 5.0)
    assert sim.walk_timeouts == 1
    assert sim.x_m == pytest.approx(0.25, abs=0.011)  # 2.5 s of walking, then still
