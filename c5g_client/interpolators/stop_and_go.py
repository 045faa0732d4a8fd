"""``StopAndGoInterpolator``, the eORL interpolator of thesis 4.2.4: a new target aborts the
motion, the robot brakes to a standstill, then a fresh point-to-point move starts to the newest
target (Ruckig for both, with ``RuckigCore``'s position-limit guard).
"""

from __future__ import annotations

from ruckig import Result

from c5g_client.interpolators.base import FloatArray
from c5g_client.interpolators.ruckig_online import RuckigCore
from c5g_client.limits import JointLimits

# Below this speed (rad/s) and acceleration (rad/s²) the stop-and-go robot counts as standing still.
_STANDSTILL = 1e-12


class StopAndGoInterpolator(RuckigCore):
    """The eORL behaviour: a new target aborts the move; brake to a stop, then go to the newest."""

    def __init__(self, limits: JointLimits, period_s: float) -> None:
        self._pending = False
        super().__init__(limits, period_s)
        self.aborted_moves = 0
        """Moves aborted by a newer target before they were finished."""

    def set_target(self, position: FloatArray) -> None:
        """Abort a move in progress for a different target: brake, then go to the newest target."""
        values = self._take_target(position)
        if values is None:
            return
        if (self._moving_to_target or self._pending) and values == self._target_list:
            return
        self._set_target_values(values)
        if self._paused:
            self._target_waiting = True
            return
        if self._pending:
            return  # still braking: the newest target waits for the standstill
        if self._is_moving():
            if self._moving_to_target:
                self.aborted_moves += 1
            self._brake()
            self._pending = True
        else:
            self._move()

    def _is_moving(self) -> bool:
        return any(abs(v) > _STANDSTILL for v in self._s.vel.tolist()) or any(
            abs(a) > _STANDSTILL for a in self._s.acc.tolist()
        )

    def _on_reset(self) -> None:
        self._pending = False
        super()._on_reset()

    def hold(self) -> None:
        """Brake to zero velocity and stay; a waiting target is dropped."""
        self._pending = False
        self._target_waiting = False
        self._brake()

    def _go(self) -> None:
        """After a pause at 0 %: brake to a standstill first if still moving, then go."""
        if self._is_moving():
            self._brake()
            self._pending = True
        else:
            self._move()

    def step(self) -> None:
        result = self._update()
        if self._pending and result is Result.Finished and not self._paused:
            self._pending = False
            self._move()
        elif not self._moving_to_target and not self._pending and not self._target_waiting:
            self._s.target[:] = self._s.pos
