"""Scripted stand-ins for the loop's tests: a link whose packets and connection state a test
scripts per tick, and a robot that takes a scripted time per step on a `FakeClock`.

The link keeps the same counters as the real one (received, superseded, stale, rejected,
seq_gaps, connects, disconnects) with the same rules (SPEC section 7), so the loop's accounting
is checked; the real link is exercised against real sockets in the two-process tests.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from c5g_client.clock import FakeClock
from protocol import Packet

FloatArray = npt.NDArray[np.float64]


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
        self._last_seq = 0
        self._was_connected = False
        self.connected = False
        self.received = 0
        self.superseded = 0
        self.stale = 0
        self.rejected = 0
        self.seq_gaps = 0
        self.connects = 0
        self.disconnects = 0

    def poll(self, now_ns: int) -> Packet | None:
        tick = self._tick
        self._tick += 1
        self.connected = self._connected_at(tick)
        if self.connected and not self._was_connected:
            self.connects += 1
            self._last_seq = 0  # a new connection starts a new sequence
        elif not self.connected and self._was_connected:
            self.disconnects += 1
        self._was_connected = self.connected
        if not self.connected:
            return None
        newest: Packet | None = None
        for packet in self._script(tick):
            self.received += 1
            if packet is None:
                self.rejected += 1
                continue
            if packet.seq <= self._last_seq:
                self.stale += 1
                continue
            if packet.seq > self._last_seq + 1 and self._last_seq:
                self.seq_gaps += 1
            self._last_seq = packet.seq
            if newest is not None:
                self.superseded += 1
            newest = packet
        return newest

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

    def read_positions(self, out: FloatArray) -> None:
        out[:] = self._position
