"""What the control loop needs of its parts (structural types): the clock and timer
(`lpc.clock`, `lpc.timer`), the link (`lpc.link.Link`), the target stage
(`c5g_client.target.JointTargetStage`), the interpolator (`c5g_client.interpolators`) and the
robot stand-in (`c5g_client.sim.RobotSim`). Tests put scripted stand-ins in their place.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, TypeAlias

import numpy as np
import numpy.typing as npt

from c5g_client.interpolators.protocol import Interpolator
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


# The interpolator interface is defined once, beside its implementations.
InterpolatorLike: TypeAlias = Interpolator


class SimLike(Protocol):
    def command(self, position_rad: FloatArray) -> None: ...

    def step(self) -> None: ...

    def read_positions(self, out: FloatArray) -> object: ...


class TargetStage(Protocol):
    """Turns a valid packet into a joint target (IK, modality, limits); see `target.py`."""

    @property
    def listening(self) -> bool:
        """True while the modality is LISTEN: packets are received but not applied."""

    @property
    def modality_name(self) -> str: ...

    ik_unreachable: int
    clamped: int

    def enter(self, held_position_rad: FloatArray) -> None:
        """Enter the configured modality from LISTEN, holding `held_position_rad`."""

    def compute(
        self,
        packet: Packet,
        current_target_rad: FloatArray,
        current_cmd_rad: FloatArray,
        out: FloatArray,
    ) -> bool:
        """Write the packet's joint target into `out`; False when it has none (unreachable)."""
