"""What `teleop-demo` does differently by robot: one `DemoRobot` per kit (`kits.ROBOTS`).

The demo's code asks the table, never a robot's name: which client runs against the server,
which packet modes and flags apply, what the server takes beyond the demo's own flags, and which
figures of a run are the robot's own. A third robot is a third entry (and its kit in `kits`).

- ``comau`` (`c5g_client.kit`): `c5g-client`, joints or ik mode, the server's wrist, the
  collision monitor's scene, the client's interpolator and feed-forward; the run's analysis
  recomputes the operator's joints (the lag and the arm error: `operator_reference`, `ik_run`);
- ``nao`` (`nao_client.kit`): `nao-client`, arm angles only; the server adds its spoken script
  (`nao_run.server_args`) and the run its own figures, the imitation's lag and the walk
  (`nao_run`), its plots titled by the NAO's arm joints.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kits import ROBOTS, RobotName


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotFigures:
    """A robot's own figures of a run, beside the common summary: ``summary.json``'s `key`."""

    key: str
    analyse: Callable[[str, Path, dict[str, Any], float], dict[str, Any]]
    """(the server's source, the run folder, the common analysis, the noise in mm) -> the
    summary's part; it may add arrays to the analysis for the plots (a ``walk``)."""
    format: Callable[[Mapping[str, Any]], str]
    """The lines printed under the summary table."""


@dataclass(frozen=True, slots=True, kw_only=True)
class DemoRobot:
    """What the demo runs and measures for one robot."""

    client: str
    """The console script of the robot's client."""
    modes: tuple[str, ...]
    """The packet modes (``--mode``) its stream has."""
    streams: str
    """What its packets carry, in words (for the message that refuses another mode)."""
    wrist: bool
    """``--wrist`` (the server's wrist, in joints mode) applies."""
    scene: bool
    """``--scene`` applies: `c5g-collision` watches this robot's state stream."""
    interpolator: bool
    """Its client takes ``--interpolator`` and ``--feedforward`` (``--thesis``: none)."""
    server_args: Callable[[], list[str]]
    """The flags `teleop-server` takes for this robot, beyond the demo's own."""
    operator_reference: bool
    """The analysis recomputes the operator of every packet: the lag and the arm error (joints
    mode), the flange's following (ik mode)."""
    figures: RobotFigures | None = None
    joint_names: Callable[[], tuple[str, ...]] | None = None
    """The names that title the joint plot (None: the Comau's, with its limits and Cartesian
    plot)."""


def _no_server_args() -> list[str]:
    return []


def _nao_server_args() -> list[str]:
    from measurement.demo.nao_run import server_args

    return server_args()


def _nao_analyse(
    source: str, out: Path, analysis: dict[str, Any], noise_mm: float
) -> dict[str, Any]:
    from measurement.demo.nao_run import nao_analysis

    analysis["walk"], nao = nao_analysis(source, out, analysis, noise_mm=noise_mm)
    return nao


def _nao_format(nao: Mapping[str, Any]) -> str:
    from measurement.demo.nao_run import format_nao

    return format_nao(nao)


def _nao_joint_names() -> tuple[str, ...]:
    from nao_client.profile import ARM_JOINTS

    return tuple(ARM_JOINTS)


DEMO_ROBOTS: dict[RobotName, DemoRobot] = {
    "comau": DemoRobot(
        client="c5g-client",
        modes=("joints", "ik"),
        streams="joint values or flange poses",
        wrist=True,
        scene=True,
        interpolator=True,
        server_args=_no_server_args,
        operator_reference=True,
    ),
    "nao": DemoRobot(
        client="nao-client",
        modes=("joints",),
        streams="arm angles",
        wrist=False,
        scene=False,
        interpolator=False,
        server_args=_nao_server_args,
        operator_reference=False,
        figures=RobotFigures(key="nao", analyse=_nao_analyse, format=_nao_format),
        joint_names=_nao_joint_names,
    ),
}
"""The demo's robots by the name ``--robot`` takes: every kit of `kits.ROBOTS`."""

CLIENT_OF_ROBOT = {name: robot.client for name, robot in DEMO_ROBOTS.items()}
"""The client each ``--robot`` runs against the server."""

__all__ = ["CLIENT_OF_ROBOT", "DEMO_ROBOTS", "ROBOTS", "DemoRobot", "RobotFigures"]
