"""The robot kits by name (`kits.describe`) and what their descriptions say (`lpc.kit`)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import kits
from c5g_client.profile import load_profile
from lpc.errors import ConfigError, ProfileError
from lpc.kit import FloatingBase, Postures
from nao_client.profile import ARM_JOINTS, load_nao_profile


def test_each_name_gives_its_kit_s_robot() -> None:
    assert kits.ROBOTS == ("comau", "nao") and kits.DEFAULT_ROBOT == "comau"
    comau, nao = kits.describe("comau"), kits.describe("nao")
    profile = load_profile()
    assert (comau.kit, comau.name, comau.urdf_path) == ("comau", profile.name, profile.urdf_path)
    assert comau.joint_names == tuple(profile.joint_names)
    np.testing.assert_array_equal(comau.max_acceleration_rad_s2, profile.max_acceleration_rad_s2)
    assert comau.postures is None and comau.floating_base is None  # bolted, every joint driven
    assert (nao.kit, nao.joint_names) == ("nao", ARM_JOINTS)
    assert nao.floating_base == FloatingBase(foot_link="l_sole")
    np.testing.assert_allclose(nao.max_velocity_rad_s, load_nao_profile().arm_speed_rad_s())
    assert all(math.isinf(a) for a in nao.max_acceleration_rad_s2)  # constant speed
    postures = nao.postures
    assert postures is not None and postures.names == ("crouch", "stand")
    assert len(postures.speed_rad_s) == 42 - 6  # every other revolute joint of the URDF
    assert postures.joints_rad[1]["LKneePitch"] == pytest.approx(0.7)


def test_an_unknown_name_and_a_bad_profile_are_the_runtime_s_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="unknown robot 'kuka': one of comau, nao"):
        kits.describe("kuka")
    bad = tmp_path / "robot.json"
    bad.write_text("{")
    for name in kits.ROBOTS:
        with pytest.raises(ProfileError, match=r"robot\.json"):
            kits.describe(name, bad)


def test_a_description_refuses_what_no_robot_can_be() -> None:
    nao = kits.describe("nao")
    with pytest.raises(ProfileError, match="max velocity"):
        dataclasses.replace(nao, max_velocity_rad_s=(math.inf,) * 6)
    with pytest.raises(ProfileError, match="max_jerk_rad_s3"):
        dataclasses.replace(nao, max_jerk_rad_s3=(math.nan,) * 6)
    postures = nao.postures
    assert postures is not None
    with pytest.raises(ProfileError, match="driven joint"):
        dataclasses.replace(
            nao,
            postures=Postures(
                names=("only",), joints_rad=({"LShoulderPitch": 0.0},),
                speed_rad_s={"LShoulderPitch": 1.0},
            ),
        )  # fmt: skip
    with pytest.raises(ProfileError, match="distinct"):
        Postures(names=("a", "a"), joints_rad=({}, {}), speed_rad_s={})
    with pytest.raises(ProfileError, match="does not name"):
        Postures(names=("a",), joints_rad=({},), speed_rad_s={"HeadYaw": 1.0})
