"""A robot, plugged into the runtime: the kit interface (`RobotKit`) and the values it speaks in.

Model: ros2_control, whose controller_manager runs every ``SystemInterface`` the same way (a robot
is a plugin and a URDF). Here the runtime (`lpc`) runs every robot the same way and a robot is a
kit, a small object with seven members:

- ``description``: what any tool needs to know of the robot without importing it
  (`RobotDescription`: its kit's name, its model, URDF, the six joints the loop drives, their
  limits and the home pose; the postures of the joints it does not drive (`Postures`) and, for a
  robot that walks, its floating base (`FloatingBase`) with the CSV columns that record it);
- ``link_policy``: the packet modes its link accepts and how many bytes it reads in a tick
  (`LinkPolicy`);
- ``open_sim(period, link=, gui=)``: the robot stand-in of one run, opened (a context manager: the
  composition root closes it);
- ``make_stage(sim)``: the target stage, a valid packet to a joint target (`TargetStage`);
- ``make_interpolator(period)``: the online interpolator (`Interpolator`);
- ``make_shadow(period)``: a second stage and interpolator for the dry tick (`lpc.warm`), which
  touch nothing of the run (`ShadowParts`);
- ``run_extras(sim, stage)``: what the robot adds to the report and the CSV (`RunExtras`), asked
  once after the run while its stand-in is still open.

The period reaches a kit only as the composition root's `Period` (`lpc.assembly`): a kit holds no
period of its own, so no part of a loop can run at another one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TypeVar

from lpc.components import FloatArray, Interpolator, LinkLike, SimLike, TargetStage
from lpc.errors import ConfigError, ProfileError
from lpc.link import DEFAULT_MAX_BYTES_PER_TICK
from protocol import PACKET_SIZE, Mode
from run_files.trajectory import (
    BASE_COLUMNS,
    BASE_X_COLUMN,
    BASE_Y_COLUMN,
    BASE_YAW_COLUMN,
    JOINTS,
    POSTURE_COLUMN,
)

__all__ = [
    "BASE_COLUMNS",
    "BASE_X_COLUMN",
    "BASE_YAW_COLUMN",
    "BASE_Y_COLUMN",
    "POSTURE_COLUMN",
    "FloatingBase",
    "LinkPolicy",
    "Period",
    "Postures",
    "RobotDescription",
    "RobotKit",
    "RunExtras",
    "ShadowParts",
    "SimT",
    "StageT",
]

NS_PER_S = 1_000_000_000


@dataclass(frozen=True, slots=True)
class Period:
    """The loop's period: integer nanoseconds, the one value every part of a loop is built from;
    seconds (`s`) are derived from it, never given beside it."""

    ns: int

    def __post_init__(self) -> None:
        if self.ns <= 0:
            raise ConfigError(f"the period must be positive, got {self.ns} ns")

    @property
    def s(self) -> float:
        return self.ns / NS_PER_S

    @property
    def hz(self) -> float:
        return NS_PER_S / self.ns


@dataclass(frozen=True, slots=True, kw_only=True)
class Postures:
    """The joints of the URDF the loop does not drive (the NAO's legs, head, hands): each tick they
    go towards one of the robot's postures, each joint at its own constant speed, until there.

    The robot starts in the first posture, at its values. The posture commanded in a tick is the
    run's `POSTURE_COLUMN`. A URDF joint that is neither driven nor named here stays at 0."""

    names: tuple[str, ...]
    joints_rad: tuple[Mapping[str, float], ...]
    """Per posture (in the order of `names`): each undriven joint's value."""
    speed_rad_s: Mapping[str, float]
    """How fast each undriven joint goes to the posture commanded."""

    def __post_init__(self) -> None:
        if not self.names or len(set(self.names)) != len(self.names):
            raise ProfileError(f"postures must have distinct names, got {list(self.names)}")
        if len(self.joints_rad) != len(self.names):
            raise ProfileError(f"{len(self.names)} postures but {len(self.joints_rad)} joint sets")
        joints = set(self.speed_rad_s)
        for name, values in zip(self.names, self.joints_rad, strict=True):
            if set(values) != joints:
                raise ProfileError(f"posture {name} does not name the joints that have a speed")
            if not all(math.isfinite(v) for v in values.values()):
                raise ProfileError(f"posture {name} has a value that is not finite")
        if not all(math.isfinite(v) and v > 0 for v in self.speed_rad_s.values()):
            raise ProfileError("every posture speed must be positive and finite")


@dataclass(frozen=True, slots=True, kw_only=True)
class FloatingBase:
    """A robot that stands on the floor and walks (the NAO), not one bolted to it.

    Its run records where it is in the CSV (`BASE_COLUMNS`: the floor point under it and its
    heading) and its stand-in gives the same live (`lpc.components.FloorPoseSource`). Its whole
    body is placed from that: the base so that `foot_link` stands flat on the floor
    (`lpc.floor.stand_on_floor`), beside the floor point by the foot's side offset."""

    foot_link: str
    """The link whose frame is the sole of the foot the robot stands on."""


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotDescription:
    """What a tool needs to know of a robot without importing it: which kit it is, its model and
    URDF, the six joints the loop drives (in the packet's, the CSV's and the state stream's
    order), their limits, the pose it starts in, and the rest of its body (`Postures`,
    `FloatingBase`)."""

    kit: str
    """The kit's name (``comau``, ``nao``): the tools' ``--robot`` and the report's ``robot``."""
    name: str
    """The robot's model, the report's ``profile``."""
    urdf_path: Path
    joint_names: tuple[str, ...]
    position_min_rad: tuple[float, ...]
    position_max_rad: tuple[float, ...]
    max_velocity_rad_s: tuple[float, ...]
    """The fastest the loop moves each joint."""
    max_acceleration_rad_s2: tuple[float, ...]
    """``inf``: the robot's motion starts and stops at once (the NAO's constant speed)."""
    max_jerk_rad_s3: tuple[float, ...]
    """``inf``: acceleration-limited motion."""
    home_rad: tuple[float, ...]
    postures: Postures | None = None
    """The undriven joints' postures; None: the loop drives every joint of the URDF."""
    floating_base: FloatingBase | None = None
    """None: the robot is fixed to the world at its URDF's root."""

    def __post_init__(self) -> None:
        for what, values in (
            ("joint_names", self.joint_names),
            ("position_min_rad", self.position_min_rad),
            ("position_max_rad", self.position_max_rad),
            ("max_velocity_rad_s", self.max_velocity_rad_s),
            ("max_acceleration_rad_s2", self.max_acceleration_rad_s2),
            ("max_jerk_rad_s3", self.max_jerk_rad_s3),
            ("home_rad", self.home_rad),
        ):
            if len(values) != JOINTS:
                raise ProfileError(f"{self.name}: {what} has {len(values)} values, not {JOINTS}")
        if len(set(self.joint_names)) != JOINTS:
            raise ProfileError(f"{self.name}: joint names repeat: {list(self.joint_names)}")
        rows = zip(
            self.joint_names, self.position_min_rad, self.position_max_rad, self.home_rad,
            strict=True,
        )  # fmt: skip
        for name, lower, upper, home in rows:
            if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
                raise ProfileError(f"{self.name}: joint {name} limits [{lower}, {upper}]")
            if not lower <= home <= upper:
                raise ProfileError(f"{self.name}: joint {name} home {home} is outside its limits")
        if not all(math.isfinite(v) and v > 0 for v in self.max_velocity_rad_s):
            raise ProfileError(f"{self.name}: every max velocity must be positive and finite")
        for what, values in (
            ("max_acceleration_rad_s2", self.max_acceleration_rad_s2),
            ("max_jerk_rad_s3", self.max_jerk_rad_s3),
        ):
            if not all(v > 0 for v in values):  # inf is allowed, NaN is not
                raise ProfileError(f"{self.name}: every {what} must be positive")
        if self.postures is not None and set(self.postures.speed_rad_s) & set(self.joint_names):
            raise ProfileError(f"{self.name}: a driven joint is also in the postures")


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkPolicy:
    """How a robot's link reads: the modes it accepts (any other mode byte is a bad mode that
    drops the link) and the bytes it reads in a tick at most (`PACKET_SIZE`: one packet a tick,
    each packet applied in turn; the default: a backlog drained in a few ticks, newest wins)."""

    modes: frozenset[Mode]
    max_bytes_per_tick: int = DEFAULT_MAX_BYTES_PER_TICK

    def __post_init__(self) -> None:
        if not self.modes:
            raise ConfigError("a robot's link must accept at least one mode")
        if self.max_bytes_per_tick < PACKET_SIZE:
            raise ConfigError(f"max_bytes_per_tick must be at least one packet ({PACKET_SIZE})")


@dataclass(frozen=True, slots=True, kw_only=True)
class ShadowParts:
    """The dry tick's own stage and interpolator, like the loop's but touching nothing of the run
    (no robot, no counter the report reads)."""

    stage: TargetStage
    interpolator: Interpolator


@dataclass(frozen=True, slots=True, kw_only=True)
class RunExtras:
    """What a robot adds to the runtime's report and CSV."""

    interpolator: str
    """The report's ``interpolator``: what drove the joints."""
    packets: Mapping[str, int] = field(default_factory=dict)
    """More ``packets`` counts, after SPEC's keys and the runtime's sub-counts."""
    sections: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """More report sections, after the runtime's."""
    columns: Mapping[str, FloatArray] = field(default_factory=dict)
    """More CSV columns, one value per tick (the runtime keeps the recorded ticks' of them)."""


SimT = TypeVar("SimT", bound=SimLike)
StageT = TypeVar("StageT", bound=TargetStage)


class RobotKit(Protocol[SimT, StageT]):
    """A robot the runtime can run (the module docstring says what each member is for).

    `SimT` and `StageT` are the kit's own stand-in and stage types: what `open_sim` and
    `make_stage` return is what `make_stage` and `run_extras` are given back.
    """

    @property
    def description(self) -> RobotDescription: ...

    @property
    def link_policy(self) -> LinkPolicy: ...

    def open_sim(
        self, period: Period, *, link: LinkLike, gui: bool
    ) -> AbstractContextManager[SimT]: ...

    def make_stage(self, sim: SimT) -> StageT: ...

    def make_interpolator(self, period: Period) -> Interpolator: ...

    def make_shadow(self, period: Period) -> ShadowParts: ...

    def run_extras(self, sim: SimT, stage: StageT) -> RunExtras: ...
