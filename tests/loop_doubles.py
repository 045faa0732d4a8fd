"""Scripted stand-ins for the loop's tests: a link whose packets and connection state a test
scripts per tick, and a robot that takes a scripted time per step on a `FakeClock`.

The link feeds the scripted packets' bytes to the real `protocol.PacketStream`, which keeps the
real link's counters (`LinkCounters`) by the one set of rules (SPEC section 7), so the loop's
accounting is checked; the real link is exercised against real sockets in the two-process tests.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from lpc.clock import FakeClock
from lpc.link_state import LinkCounters
from protocol import Mode, Packet, PacketStream, encode, pack

FloatArray = npt.NDArray[np.float64]
# What the script's None stands for on the wire: a packet the stream rejects (a NaN value).
_INVALID = pack(0, (float("nan"),) * 6, Mode.JOINTS)


class ScriptedLink:
    """`script(tick)` returns the packets (or None for "not valid") arriving before that tick."""

    def __init__(
        self,
        script: Callable[[int], list[Packet | None]],
        *,
        connected: Callable[[int], bool] = lambda tick: True,
    ) -> None:
        self._script = script
        self._connected_at = connected
        self._tick = 0
        self._was_connected = False
        self.connected = False
        self.counters = LinkCounters()
        self._stream = PacketStream(counters=self.counters)

    def poll(self, now_ns: int) -> Packet | None:
        c = self.counters
        tick = self._tick
        self._tick += 1
        self.connected = self._connected_at(tick)
        if self.connected and not self._was_connected:
            c.connects += 1
            self._stream.reset()  # a new connection starts a new sequence
        elif not self.connected and self._was_connected:
            c.disconnects += 1
        self._was_connected = self.connected
        if not self.connected:
            return None
        for packet in self._script(tick):
            self._stream.feed(_INVALID if packet is None else encode(packet))
        return self._stream.take()

    def mark_applied(self) -> None:
        self._stream.mark_applied()

    def mark_ignored(self) -> None:
        self._stream.mark_ignored()

    def mark_rejected(self) -> None:
        self._stream.mark_rejected()

    def close(self) -> None:
        self.connected = False


class TimedSim:
    """A robot that follows its command exactly and whose step takes `exec_ns(tick)` on `clock`."""

    def __init__(self, clock: FakeClock, exec_ns: Callable[[int], int], initial: FloatArray):
        self._clock = clock
        self._exec_ns = exec_ns
        self._position = np.array(initial, dtype=np.float64)
        self._tick = 0

    def command(self, position_rad: FloatArray) -> None:
        self._position[:] = position_rad

    def step(self) -> None:
        self._clock.advance(self._exec_ns(self._tick))
        self._tick += 1

    def read_positions(self, out: FloatArray) -> FloatArray:
        out[:] = self._position
        return out
