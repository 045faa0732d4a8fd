"""A robot's retargeting kit as the ROS-PC sees it, and the kits by name.

A kit is one folder, `teleop_server/<name>/`, named as the robot is in `kits.ROBOTS`; its
module `kit` holds `KIT`, a `RetargetingKit` that says what applies to the robot: the packets it
is sent, the modes in which a ROS 2 joint command is its packet as it is, the flags only it reads,
and how its pipeline is built from the server's configuration. The configuration's checks and the
composition root ask the kit (`retargeting_kit(name)`); nothing else in the server names a robot,
so a new robot is its kit folder and its description.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from kits import ROBOTS
from teleop_server.contracts import FramePipeline
from teleop_server.errors import TeleopServerError

__all__ = ["RetargetingKit", "all_kits", "flag_group", "retargeting_kit"]


@dataclass(frozen=True, slots=True, kw_only=True)
class RetargetingKit:
    """What applies to one robot on the ROS-PC."""

    name: str
    """The robot's name (`kits.ROBOTS`, `--robot`)."""
    packets: str
    """The packets it is sent, for `--robot`'s help."""
    joint_command_modes: frozenset[str]
    """The `--mode`s in which a ROS 2 joint command is this robot's packet as it is (none: a
    joint command cannot drive it)."""
    own_flags: tuple[str, ...]
    """Configuration fields only this robot reads: set for another robot, they are an error."""
    pipeline: Callable[..., FramePipeline]
    """The retargeting pipeline of a server configuration (`ServerConfig`)."""

    @property
    def flag_group(self) -> str:
        """The help section of the flags only this robot reads."""
        return flag_group(self.name)


def flag_group(name: str) -> str:
    """The help section of the flags only robot `name` reads (the configuration names it without
    importing the kit, whose setup reads the configuration)."""
    return f"--robot {name}"


def retargeting_kit(name: str) -> RetargetingKit:
    """The kit of robot `name`: `teleop_server.<name>.kit.KIT`. TeleopServerError for a name
    with no kit."""
    if name not in ROBOTS:
        raise TeleopServerError(f"unknown robot {name!r}: one of {', '.join(ROBOTS)}")
    kit = importlib.import_module(f"teleop_server.{name}.kit").KIT
    if not isinstance(kit, RetargetingKit) or kit.name != name:
        raise TeleopServerError(f"teleop_server.{name}.kit.KIT is not the kit of {name!r}")
    return kit


def all_kits() -> tuple[RetargetingKit, ...]:
    """Every robot's kit, in the order of `kits.ROBOTS`."""
    return tuple(retargeting_kit(name) for name in ROBOTS)
