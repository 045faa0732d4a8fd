"""What applies to the NAO on the ROS-PC: `a` and `w` packets, no ROS 2 joint command, the
spoken commands file (`--commands`) its own, its pipeline (`teleop_server.nao.setup`)."""

from __future__ import annotations

from teleop_server.nao.setup import nao_pipeline
from teleop_server.robot_kit import RetargetingKit

KIT = RetargetingKit(
    name="nao",
    packets="a (arm angles) and w (walk, posture) packets",
    joint_command_modes=frozenset(),
    own_flags=("commands",),
    pipeline=nao_pipeline,
)
