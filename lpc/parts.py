"""What a `ControlLoop` is made of: the parts the composition root (`lpc.assembly`) builds for
one loop, handed to the loop as one value and kept by the root's `Assembled` (the timer's clock
is the loop's clock)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generic

from lpc.components import Interpolator, LinkLike
from lpc.kit import SimT, StageT
from lpc.state_server import StateServer
from lpc.timer import PeriodicTimer
from lpc.warm import DryTick

__all__ = ["LoopParts"]


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopParts(Generic[SimT, StageT]):
    """The parts of one loop, each built once from the one period (`lpc.assembly`)."""

    timer: PeriodicTimer
    link: LinkLike
    stage: StageT
    interpolator: Interpolator
    sim: SimT
    state: StateServer | None = None
    """The state stream (``--state-port``), opened; None when off."""
    dry_tick: DryTick | None = None
    """Shadow parts run before each release to keep the caches warm (`lpc.warm`)."""
