"""What applies to the Comau on the ROS-PC: `j` and `i` packets, ROS 2 joint commands in joints
mode, its pipeline (`teleop_server.comau.setup`)."""

from __future__ import annotations

from teleop_server.comau.setup import comau_pipeline
from teleop_server.robot_kit import RetargetingKit

KIT = RetargetingKit(
    name="comau",
    packets="j/i packets",
    joint_command_modes=frozenset({"joints"}),
    own_flags=(),
    pipeline=comau_pipeline,
)
