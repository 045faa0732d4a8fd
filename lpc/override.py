"""The speed override in force on the LPC (issue: thesis 5.2.2), and its fail-safe.

Observers of the state stream may send override messages (percent 0..100). The override in force:

- 100 % while no observer has sent one (a client without a collision monitor runs at full speed);
- otherwise the lowest of the newest valid values of the observers that send overrides;
- **fail-safe**: an observer that has sent overrides and then is silent for the timeout
  (``--override-timeout-ms``, 200) or disconnects makes it 0 (a smooth stop), latched until a new
  valid override comes from any observer. The timeout and the disconnect are counted.

A message whose ``seq`` does not increase on its connection is ``stale`` (not applied, and it
does not count as a sign of life); an invalid one (out of range, NaN) is ``rejected``.

How the interpolators use it (`limit_scales`): the velocity limit is scaled by the override;
the acceleration and jerk limits too, but never below ``BRAKE_SCALE_MIN`` of the robot's, so
that 0 % still brakes briskly and the braking distance a collision monitor computes from the
robot's limits stays true at every override. Below 1 % (``STOP_BELOW_FRACTION``) and at 0 % the
interpolator brakes to a standstill and
keeps its target; a rising override takes it up again from the current state (no jump).

Nothing here allocates, formats or blocks: it runs inside the tick.
"""

from __future__ import annotations

from dataclasses import dataclass

# The acceleration and jerk limits are scaled by the override but never below this share of the
# robot's: at 0 % the robot must still stop within a short, known distance.
BRAKE_SCALE_MIN = 0.5
# Below 1 % the robot stops (as at 0 %): a move at a thousandth of the speed limits would last
# hours, longer than Ruckig's trajectories may (and is a stop to anyone watching).
STOP_BELOW_FRACTION = 0.01
FULL_PCT = 100.0


def limit_scales(fraction: float) -> tuple[float, float]:
    """(velocity scale, acceleration and jerk scale) for an override of `fraction` (0..1); the
    velocity scale is 0 (a stop) below `STOP_BELOW_FRACTION`."""
    fraction = min(max(fraction, 0.0), 1.0)
    velocity_scale = fraction if fraction >= STOP_BELOW_FRACTION else 0.0
    return velocity_scale, max(fraction, BRAKE_SCALE_MIN)


@dataclass(frozen=True, slots=True, kw_only=True)
class OverrideSummary:
    """The report's ``override`` section."""

    updates: int
    stale: int
    rejected: int
    timeouts: int
    disconnects: int
    time_below_100_s: float
    min_pct: float
    final_pct: float

    def as_dict(self) -> dict[str, float | int]:
        return {
            "updates": self.updates,
            "stale": self.stale,
            "rejected": self.rejected,
            "timeouts": self.timeouts,
            "disconnects": self.disconnects,
            "time_below_100_s": round(self.time_below_100_s, 6),
            "min_pct": self.min_pct,
            "final_pct": self.final_pct,
        }


class OverrideInForce:
    """The override in force, from the observers' messages; `pct` and `fraction` are live.

    Observers are identified by small integer keys the state server gives them.
    """

    __slots__ = (
        "_below_since_ns",
        "_below_total_ns",
        "_last_ns",
        "_latched",
        "_seq",
        "_timeout_ns",
        "_values",
        "disconnects",
        "fraction",
        "min_pct",
        "pct",
        "rejected",
        "stale",
        "timeouts",
        "updates",
    )

    def __init__(self, timeout_ms: float) -> None:
        if not timeout_ms > 0.0:
            raise ValueError("the override timeout must be positive")
        self._timeout_ns = round(timeout_ms * 1e6)
        self._values: dict[int, float] = {}
        self._last_ns: dict[int, int] = {}
        self._seq: dict[int, int] = {}
        self._latched = False
        self._below_since_ns: int | None = None
        self._below_total_ns = 0
        self.pct = FULL_PCT
        self.fraction = 1.0
        self.min_pct = FULL_PCT
        self.updates = 0
        self.stale = 0
        self.rejected = 0
        self.timeouts = 0
        self.disconnects = 0

    def receive(self, observer: int, seq: int, pct: float, now_ns: int) -> None:
        """A valid override message from `observer` (decoded, 0..100)."""
        last = self._seq.get(observer)
        if last is not None and seq <= last:
            self.stale += 1
            return
        self._seq[observer] = seq
        self._values[observer] = pct
        self._last_ns[observer] = now_ns
        self._latched = False
        self.updates += 1
        self._settle(now_ns)

    def reject(self) -> None:
        """An invalid override message (counted, not applied)."""
        self.rejected += 1

    def gone(self, observer: int, now_ns: int) -> None:
        """`observer` disconnected (or was dropped): the fail-safe if it was sending overrides."""
        self._seq.pop(observer, None)
        if self._values.pop(observer, None) is not None:
            del self._last_ns[observer]
            self.disconnects += 1
            self._latched = True
            self._settle(now_ns)

    def check(self, now_ns: int) -> None:
        """The timeout: a source silent for longer than the timeout is dropped, fail-safe on."""
        if not self._last_ns:
            return
        limit = now_ns - self._timeout_ns
        if min(self._last_ns.values()) >= limit:
            return
        expired = [key for key, t in self._last_ns.items() if t < limit]
        if expired:
            for key in expired:
                del self._last_ns[key]
                del self._values[key]
                self.timeouts += 1
            self._latched = True
            self._settle(now_ns)

    def _settle(self, now_ns: int) -> None:
        if self._latched:
            pct = 0.0
        elif self._values:
            pct = min(self._values.values())
        else:
            pct = FULL_PCT
        if pct < self.min_pct:
            self.min_pct = pct
        if pct < FULL_PCT and self._below_since_ns is None:
            self._below_since_ns = now_ns
        elif pct >= FULL_PCT and self._below_since_ns is not None:
            self._below_total_ns += now_ns - self._below_since_ns
            self._below_since_ns = None
        self.pct = pct
        self.fraction = pct / FULL_PCT

    def summary(self, end_ns: int) -> OverrideSummary:
        below_ns = self._below_total_ns
        if self._below_since_ns is not None:
            below_ns += max(0, end_ns - self._below_since_ns)
        return OverrideSummary(
            updates=self.updates,
            stale=self.stale,
            rejected=self.rejected,
            timeouts=self.timeouts,
            disconnects=self.disconnects,
            time_below_100_s=below_ns / 1e9,
            min_pct=self.min_pct,
            final_pct=self.pct,
        )
