"""What the control loop needs of its parts (structural types): the clock and timer
(`lpc.clock`, `lpc.timer`), the link (`lpc.link.Link`), and the three parts a robot kit supplies
(`lpc.kit`): the target stage, the interpolator and the robot stand-in. A link that can read
ahead before a release is a `PrefetchingLink` too. Tests put scripted stand-ins in their place.

The interpolator interface is the thesis's ``RobotMovementInterface`` (thesis 4.2.3.6), defined
here once for every robot: ``reset()`` seeds the state, ``set_target()`` sets the move, ``hold()``
stops smoothly, ``step()`` advances one period, ``set_override()`` scales the limits by the speed
override (0..1; 0 is a smooth stop that keeps the target), and ``position``/``velocity``/
``acceleration`` are this period's command (read-only views, reused every period); ``target`` is
the target in force, clamped into the joint limits.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from protocol import Packet

FloatArray = npt.NDArray[np.float64]


class ClockLike(Protocol):
    def now_ns(self) -> int: ...


class TimerLike(Protocol):
    """What the loop's `Deadlines` need of `lpc.timer.PeriodicTimer`."""

    skipped_releases: int
    before_spin: Callable[[], object] | None

    @property
    def period_ns(self) -> int: ...

    def start(self, t0_ns: int | None = None) -> int: ...

    def wait(self) -> int: ...


class LinkCountersLike(Protocol):
    applied: int
    disconnects: int

    def as_dict(self) -> dict[str, int]: ...


class LinkLike(Protocol):
    """What the loop needs of `lpc.link.Link`."""

    @property
    def counters(self) -> LinkCountersLike: ...

    @property
    def connected(self) -> bool: ...

    def poll(self, now_ns: int) -> Packet | None: ...

    def mark_applied(self) -> None: ...

    def mark_ignored(self) -> None: ...

    def mark_rejected(self) -> None: ...


@runtime_checkable
class PrefetchingLink(Protocol):
    """A link that can read ahead before a release (`lpc.link.Link.prefetch`): it moves what
    the kernel holds into its buffer, and its next `poll` decodes it."""

    def prefetch(self) -> None: ...


class Interpolator(Protocol):
    """The thesis's RobotMovementInterface: what the control loop drives (module docstring)."""

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None: ...
    def set_target(self, position: FloatArray) -> None: ...
    def hold(self) -> None: ...
    def step(self) -> None: ...
    def set_override(self, fraction: float) -> None: ...
    @property
    def position(self) -> FloatArray: ...
    @property
    def velocity(self) -> FloatArray: ...
    @property
    def acceleration(self) -> FloatArray: ...
    @property
    def target(self) -> FloatArray: ...


class SimLike(Protocol):
    """The robot stand-in: takes the command, moves one period, gives the measured positions."""

    def command(self, position_rad: FloatArray) -> None: ...

    def step(self) -> None: ...

    def read_positions(self, out: FloatArray) -> object: ...


FLOOR_POSE_SIZE = 4
"""`FloorPoseSource.floor_pose`: x (m), y (m), yaw (rad), posture index."""


@runtime_checkable
class FloorPoseSource(Protocol):
    """A stand-in of a robot with a floating base (`lpc.kit.FloatingBase`): where it is now.

    ``floor_pose`` is a live (4,) float64 array the stand-in rewrites in `step`: the floor point
    under the robot x, y (m), its heading (rad) and the posture commanded (an index into the
    kit's `Postures.names`). The state stream sends it (`lpc.state_server.StateServer`)."""

    floor_pose: FloatArray


class TargetStage(Protocol):
    """Turns a valid packet into a joint target (a robot's IK, modality, limits, commands)."""

    @property
    def listening(self) -> bool:
        """True while the robot takes no targets (the C5G's LISTEN): packets are not applied."""

    @property
    def modality_name(self) -> str: ...

    ik_unreachable: int
    clamped: int

    def enter(self, held_position_rad: FloatArray) -> None:
        """Enter the configured modality (if the robot has one), holding `held_position_rad`."""

    def compute(
        self,
        packet: Packet,
        current_target_rad: FloatArray,
        current_cmd_rad: FloatArray,
        out: FloatArray,
    ) -> bool:
        """Write the packet's joint target into `out`; False when it has none (unreachable)."""
