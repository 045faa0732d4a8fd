"""A dry tick: the LPC's own work of a tick run on shadow parts just before each release, so
that the code and data the real tick needs are in the CPU's caches when it starts.

On a machine where other processes use the loop's CPU while it sleeps, every tick starts with cold
caches: a tick with a new packet cost several times what the same work costs back to back
(``benchmarks/bench_client_tick.py``). The timer calls `DryTick.run` when its sleep ends, before
the spin to the release (`PeriodicTimer.before_spin`); it decodes a packet in a shadow
`PacketStream`, puts the newest real packet through a shadow target stage (so a Comau's ``i``
packet warms the inverse kinematics), hands a shadow interpolator a new target and one step (a
new Ruckig calculation for the Comau) and asks the real link's socket whether it has data
(``Link.warm``: nothing is read). Nothing of the real run changes: no counter, no target, no state.

The shadow stage and interpolator are the robot kit's (`RobotKit.make_shadow`): the dry tick itself
knows no robot. The composition root (`lpc.assembly`) builds it for every robot.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol, runtime_checkable

import numpy as np

from lpc.components import FloatArray, Interpolator, TargetStage
from protocol import Mode, Packet, PacketStream, encode

__all__ = ["DryTick", "WarmableLink"]

# The two targets the shadow interpolator alternates between (rad, added to the home pose):
# a new one every pass, so that every pass is a new trajectory calculation.
_SWING_RAD = 0.01


@runtime_checkable
class WarmableLink(Protocol):
    """A link that can be warmed between ticks without reading (`lpc.link.Link`)."""

    def warm(self) -> None: ...


class DryTick:
    """One dry pass per period on shadow parts (see the module docstring)."""

    __slots__ = (
        "_interp",
        "_link_warm",
        "_mode",
        "_out",
        "_pass",
        "_position",
        "_stage",
        "_stream",
        "_targets",
    )

    def __init__(
        self,
        *,
        stage: TargetStage,
        interpolator: Interpolator,
        home_rad: FloatArray | Iterable[float],
        modes: Iterable[Mode],
        link: object = None,
    ) -> None:
        """`modes`: the robot's packet modes (the shadow stream decodes packets of the one with
        the highest mode byte: ``j`` for the Comau, ``w`` for the NAO); `link`: the real link,
        when it can be warmed (a `WarmableLink`: its socket is asked whether it has data,
        nothing is read); any other object is left alone."""
        home = np.array(home_rad, dtype=np.float64)
        self._stage = stage
        stage.enter(home)
        self._interp = interpolator
        interpolator.reset(home.copy())
        self._targets = (home + _SWING_RAD, home - _SWING_RAD)
        self._position = home
        self._out = np.zeros_like(home)
        accepted = frozenset(modes)
        self._mode = max(accepted)
        self._stream = PacketStream(accepted)
        self._pass = 0
        self._link_warm = link.warm if isinstance(link, WarmableLink) else None

    def run(self, packet: Packet | None) -> None:
        """A dry pass; `packet` is the newest the real link returned (None before any)."""
        k = self._pass = self._pass + 1
        target = self._targets[k & 1]
        stream = self._stream
        stream.feed(encode(Packet(seq=k, values=tuple(target.tolist()), mode=self._mode)))
        if stream.take() is not None:
            stream.mark_applied()
        if packet is not None:
            self._stage.compute(packet, target, self._position, self._out)
        interp = self._interp
        interp.set_target(target)
        interp.step()
        if self._link_warm is not None:
            self._link_warm()
