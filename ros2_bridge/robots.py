"""The robot a bridge is for: the joint names of its state stream and the URDF it publishes.

A robot is a choice (``--robot``), not code in the bridge: its kit says what the stream's joints
are called and which URDF draws it. The Comau is the C5G client's profile (``c5g_client/robots``).
The NAO's kit is here already, and refused until ``nao-client`` streams its state (the stream is
the robot-neutral runtime's to give).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ros2_bridge.errors import BridgeError

__all__ = ["ROBOTS", "RobotKit", "robot_kit"]

RobotName = Literal["comau", "nao"]
ROBOTS: tuple[RobotName, ...] = ("comau", "nao")


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotKit:
    """What the bridge needs of a robot."""

    name: RobotName
    joint_names: tuple[str, ...]
    urdf_path: Path
    hardware_id: str

    @property
    def urdf(self) -> str:
        return self.urdf_path.read_text(encoding="utf-8")


def robot_kit(name: RobotName) -> RobotKit:
    """The kit of `name`; BridgeError when the robot cannot be bridged."""
    if name == "nao":
        raise BridgeError(
            "--robot nao: nao-client has no state stream to bridge yet (only c5g-client "
            "--state-port has one)"
        )
    from c5g_client.errors import ProfileError
    from c5g_client.profile import load_profile

    try:
        profile = load_profile()
    except ProfileError as exc:
        raise BridgeError(str(exc)) from exc
    return RobotKit(
        name=name,
        joint_names=tuple(profile.joint_names),
        urdf_path=profile.urdf_path,
        hardware_id="comau-smart5-six",
    )
