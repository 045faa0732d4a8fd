"""Each robot's retargeting kit on the ROS-PC: one per name of `kits.ROBOTS`, and the
configuration's checks ask it rather than naming a robot."""

from __future__ import annotations

import pytest

from kits import ROBOTS
from teleop_server.assembly import PIPELINES
from teleop_server.config import ServerConfig
from teleop_server.errors import TeleopServerError
from teleop_server.robot_kit import all_kits, retargeting_kit


def test_every_robot_has_a_kit_and_a_pipeline() -> None:
    assert tuple(kit.name for kit in all_kits()) == ROBOTS
    assert set(PIPELINES) == set(ROBOTS)


def test_an_unknown_robot_has_no_kit() -> None:
    with pytest.raises(TeleopServerError, match="unknown robot 'ur5'"):
        retargeting_kit("ur5")


def test_a_flag_of_one_robot_is_refused_for_another() -> None:
    with pytest.raises(ValueError, match="--commands applies to --robot nao only"):
        ServerConfig(robot="comau", commands="-")
    assert ServerConfig(robot="nao", commands="-").commands == "-"


def test_ros2_joint_commands_name_the_robot_and_mode_that_take_them() -> None:
    message = "joint commands are j packets: --robot comau --mode joints"
    with pytest.raises(ValueError, match=message):
        ServerConfig(robot="nao", source="ros2:/position_controller/commands")
    with pytest.raises(ValueError, match=message):
        ServerConfig(robot="comau", mode="ik", source="ros2:/position_controller/commands")
