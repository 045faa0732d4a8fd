"""The robot kits by name: ``comau`` (`c5g_client.kit`, `c5g-client`'s arm) and ``nao``
(`nao_client.kit`, `nao-client`'s humanoid).

A tool that shows, exports, bridges or watches a robot (`visual`, `ros2_bridge`, `collision`)
needs what the robot's kit describes (`lpc.kit.RobotDescription`: the URDF, the six driven
joints and their limits, the postures of the rest of the body, the floating base), never the
robot's internals: `describe` gives it, by the name a tool's ``--robot`` takes and a run's
report records (``robot``). This is the one place that maps a name to a kit; it imports the kit
(and the runtime) only when asked, so a command line's ``--help`` can list `ROBOTS` cheaply.

Errors are the runtime's (`lpc.errors`): `ConfigError` for a name that is no kit,
`ProfileError` (the kit's own subclass) for a profile file that does not load.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal, get_args

if TYPE_CHECKING:
    from lpc.kit import RobotDescription

__all__ = ["DEFAULT_ROBOT", "ROBOTS", "RobotName", "describe"]

RobotName = Literal["comau", "nao"]
ROBOTS: tuple[RobotName, ...] = get_args(RobotName)
DEFAULT_ROBOT: RobotName = "comau"
"""The robot of a run that does not say (every run before the report named its robot)."""


def describe(name: str, profile_path: Path | None = None) -> RobotDescription:
    """The description of robot `name` (`ROBOTS`), from its profile file at `profile_path` (None:
    the kit's bundled robot)."""
    from lpc.errors import ConfigError

    if name == "comau":
        from c5g_client.kit import describe_file as describe_comau

        return describe_comau(profile_path)
    if name == "nao":
        from nao_client.kit import describe_file as describe_nao

        return describe_nao(profile_path)
    raise ConfigError(f"unknown robot {name!r}: one of {', '.join(ROBOTS)}")
