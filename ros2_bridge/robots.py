"""The robot a bridge is for: the joint names of its state stream and the URDF it publishes.

A robot is a choice (``--robot``), not code in the bridge: the runtime's kit interface gives what a
tool needs to know of a robot without running it (`lpc.kit.RobotDescription`: its name, URDF and
the six joints the loop drives, in the state stream's order). ``comau`` is ``c5g-client``'s kit,
``nao`` is ``nao-client``'s (its six arm joints; the rest of the NAO in its posture and its base
on the floor where the state stream's version 2 messages put them, in ``/tf``).
Both URDFs draw their links with primitives, so Foxglove and RViz need no mesh files.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from kits import ROBOTS as ROBOTS
from kits import RobotName
from ros2_bridge.errors import BridgeError

if TYPE_CHECKING:
    from lpc.kit import RobotDescription

__all__ = ["ROBOTS", "RobotKit", "robot_kit"]


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotKit:
    """What the bridge needs of a robot."""

    name: RobotName
    model: str
    joint_names: tuple[str, ...]
    urdf_path: Path
    description: RobotDescription

    @property
    def urdf(self) -> str:
        return self.urdf_path.read_text(encoding="utf-8")


def robot_kit(name: RobotName) -> RobotKit:
    """The kit of `name` from its client's kit description (`kits.describe`); BridgeError when
    it cannot load."""
    from kits import describe
    from lpc.errors import LpcError

    try:
        description = describe(name)
    except LpcError as exc:
        raise BridgeError(str(exc)) from exc
    return RobotKit(
        name=name,
        model=description.name,
        joint_names=tuple(description.joint_names),
        urdf_path=description.urdf_path,
        description=description,
    )
