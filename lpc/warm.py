"""A dry tick: the LPC's own work of a tick run on shadow parts just before each release, so
that the code and data the real tick needs are in the CPU's caches when it starts.

On a machine where other processes use the loop's CPU while it sleeps, every tick starts with cold
caches: a tick with a new packet cost several times what the same work costs back to back
(``benchmarks/bench_client_tick.py``, ``docs/tick.md``). The loop calls `DryTick.run` when the
timer's sleep ends, before the spin to the release (`PeriodicTimer.before_spin`), after the link's
read ahead; it decodes a packet in a shadow `PacketStream`, puts the newest real packet through a
shadow target stage (so a Comau's ``i`` packet warms the inverse kinematics), hands a shadow
interpolator a new target and one step (a new Ruckig calculation for the Comau). Nothing of the
real run changes: no counter, no target, no state.

The shadow targets follow a slow ramp (`RAMP_STEP_RAD` a pass, up and back within `RAMP_SPAN_RAD`
of the home pose), so that a shadow interpolator that estimates the target's velocity (the Comau's
feed-forward) takes the path a moving operator's packets take in the tick: an estimate, a target
with a velocity, Ruckig's calculation without synchronisation. Targets that jump back and forth
would estimate no velocity, and the feed-forward's code would be cold in every packet tick.

The shadow stage and interpolator are the robot kit's (`RobotKit.make_shadow`): the dry tick itself
knows no robot. The composition root (`lpc.assembly`) builds it for every robot.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from lpc.components import FloatArray, Interpolator, TargetStage
from protocol import Mode, Packet, PacketStream, pack, write_seq

__all__ = ["RAMP_SPAN_RAD", "RAMP_STEP_RAD", "DryTick"]

RAMP_STEP_RAD = 0.0005
"""How far the shadow target moves a pass (0.25 rad/s at 2 ms: a hand's pace)."""
RAMP_SPAN_RAD = 0.01
"""The shadow target ramps between the home pose and this much beyond it, every joint."""
# The seq of a shadow packet is written into its bytes (`protocol.write_seq`: the packets are
# packed once, at start; building and encoding a Packet each pass cost 24,000 instructions, 14 %
# of the pass).


class DryTick:
    """One dry pass per period on shadow parts (see the module docstring)."""

    __slots__ = (
        "_interp",
        "_out",
        "_packets",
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
    ) -> None:
        """`modes`: the robot's packet modes (the shadow stream decodes packets of the one with
        the highest mode byte: ``j`` for the Comau, ``w`` for the NAO)."""
        home = np.array(home_rad, dtype=np.float64)
        self._stage = stage
        stage.enter(home)
        self._interp = interpolator
        interpolator.reset(home.copy())
        steps = round(RAMP_SPAN_RAD / RAMP_STEP_RAD)
        ramp = [k * RAMP_STEP_RAD for k in range(steps)] + [
            (steps - k) * RAMP_STEP_RAD for k in range(steps)
        ]
        self._targets = tuple(home + offset for offset in ramp)
        self._position = home
        self._out = np.zeros_like(home)
        accepted = frozenset(modes)
        mode = max(accepted)
        self._packets = tuple(bytearray(pack(0, t.tolist(), mode)) for t in self._targets)
        self._stream = PacketStream(accepted)
        self._pass = 0

    def run(self, packet: Packet | None) -> None:
        """A dry pass; `packet` is the newest the real link returned (None before any)."""
        k = self._pass = self._pass + 1
        targets = self._targets
        index = k % len(targets)
        target = targets[index]
        data = self._packets[index]
        write_seq(data, k)
        stream = self._stream
        stream.feed(data)
        if stream.take() is not None:
            stream.mark_applied()
        if packet is not None:
            self._stage.compute(packet, target, self._position, self._out)
        interp = self._interp
        interp.set_target(target)
        interp.step()
