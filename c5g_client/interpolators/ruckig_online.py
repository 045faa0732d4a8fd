"""Ruckig online trajectory generation (Reflexxes' successor, thesis 4.2.4.1): ``RuckigCore``, a
Ruckig generator with the position-limit guard, and ``RuckigInterpolator``, the default, which hands
a changed target to Ruckig at once from the current position, velocity and acceleration, with no
stop in between.

Limits: every target is clamped into the joint limits first. Ruckig keeps the velocity, acceleration
and jerk limits, but its community edition ignores position limits, and a position target with zero
target velocity can still overshoot when the robot arrives too fast to stop at it. Each new Ruckig
trajectory is therefore checked against the joint limits (``Trajectory.position_extrema``); one that
leaves them is recomputed per joint time-optimally (no synchronisation, which slows no joint down),
and if that still leaves them (only from a state that cannot stop inside the limits any more, e.g. a
``reset`` at speed next to a limit), the robot brakes at once instead, the shortest stop there is.
Stops (``hold``) use Ruckig's velocity interface to zero velocity, per joint time-optimal too.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from ruckig import (
    ControlInterface,
    InputParameter,
    OutputParameter,
    Result,
    Ruckig,
    Synchronization,
)

from c5g_client.interpolators.base import (
    JOINT_COUNT,
    PACK_STATE,
    FloatArray,
    InterpolatorBase,
    clamped,
)
from c5g_client.limits import JointLimits
from lpc.override import limit_scales

# Slack on the position-limit check of a Ruckig trajectory (rad): round-off only.
_LIMIT_SLACK_RAD = 1e-9
# Ruckig's enum members, looked up once: each lookup through the binding's class costs about as
# much as a setter.
_POSITION = ControlInterface.Position
_VELOCITY = ControlInterface.Velocity
_SYNC_TIME = Synchronization.Time
_SYNC_NONE = Synchronization.No
_WORKING = Result.Working
_FINISHED = Result.Finished


class RuckigCore(InterpolatorBase):
    """A Ruckig generator with reused input/output objects and the position-limit guard."""

    def __init__(self, limits: JointLimits, period_s: float) -> None:
        super().__init__(limits, period_s)
        self._otg = Ruckig(JOINT_COUNT, period_s)
        self._inp = InputParameter(JOINT_COUNT)
        self._out = OutputParameter(JOINT_COUNT)
        inp = self._inp
        self._vmax_full = [float(x) for x in limits.max_velocity_rad_s]
        self._amax_full = [float(x) for x in limits.max_acceleration_rad_s2]
        self._jmax_full = [float(x) for x in limits.max_jerk_rad_s3]
        inp.max_velocity = self._vmax_full
        inp.max_acceleration = self._amax_full
        inp.max_jerk = self._jmax_full
        # The position limits with the guard's slack (`_leaves_limits`).
        self._guard_lower = [x - _LIMIT_SLACK_RAD for x in self._lower]
        self._guard_upper = [x + _LIMIT_SLACK_RAD for x in self._upper]
        self._vmax = self._vmax_full
        """Ruckig's velocity limits in force (the override's), kept here: reading them back from
        Ruckig builds a new list each time."""
        self._vmin = [-v for v in self._vmax]
        self._zeros = [0.0] * JOINT_COUNT
        self._target_velocity = self._zeros
        self._moving_to_target = False
        # What Ruckig's input holds, kept here: a setter converts a list, so set only changes.
        self._interface = inp.control_interface
        self._synchronization = inp.synchronization
        self._target_acceleration_set = False
        self._override = 1.0
        self._paused = False
        """The override is 0: braking or standing, the target kept for when it rises."""
        self._target_waiting = False
        """A target to go to once the override rises from 0."""
        self.errors = 0
        """Ruckig updates that returned an error: the command then stays where it was."""
        self.limit_guards = 0
        """Trajectories that would have left the joint limits and were replaced."""
        self.reset(np.clip(np.zeros(JOINT_COUNT), limits.position_min_rad, limits.position_max_rad))

    def _on_reset(self) -> None:
        """Brake to a standstill from the seeded state until a target comes."""
        self._target_waiting = False
        s, inp = self._s, self._inp
        inp.current_position = s.pos
        inp.current_velocity = s.vel
        inp.current_acceleration = s.acc
        self._otg.reset()
        self._brake()

    def set_override(self, fraction: float) -> None:
        """Scale Ruckig's limits (`lpc.override.limit_scales`): from the current state,
        Ruckig brakes inside the new limits when it is faster than they allow, and the move goes
        on along its way. 0 % (below 1 %) brakes to a standstill keeping the target; a rising
        override goes on to it from the current state."""
        fraction = min(max(fraction, 0.0), 1.0)
        if fraction == self._override:
            return
        self._override = fraction
        velocity_scale, accel_scale = limit_scales(fraction)
        inp = self._inp
        inp.max_velocity = self._vmax = [v * velocity_scale for v in self._vmax_full]
        self._vmin = [-v for v in self._vmax]
        inp.max_acceleration = [a * accel_scale for a in self._amax_full]
        inp.max_jerk = [j * accel_scale for j in self._jmax_full]
        if self._target_velocity is not self._zeros:
            # A feed-forward target velocity stays within the new velocity limits.
            vmax = self._vmax
            self._target_velocity = clamped(list(self._target_velocity), self._vmin, vmax)
            if self._moving_to_target:
                inp.target_velocity = self._target_velocity
        if velocity_scale == 0.0:
            if self._moving_to_target:
                self._brake()
                self._target_waiting = True
            self._paused = True
        elif self._paused:
            self._paused = False
            if self._target_waiting:
                self._target_waiting = False
                self._go()

    def _go(self) -> None:
        """Take the kept target up again after a pause at 0 %."""
        self._move()

    def _set_mode(self, interface: ControlInterface, synchronization: Synchronization) -> None:
        """Ruckig's control interface and synchronisation, each set only when it changes."""
        inp = self._inp
        if interface is not self._interface:
            inp.control_interface = self._interface = interface
        if synchronization is not self._synchronization:
            inp.synchronization = self._synchronization = synchronization
        if not self._target_acceleration_set:
            inp.target_acceleration = self._zeros  # always zero: set once
            self._target_acceleration_set = True

    def _brake(self) -> None:
        self._set_mode(_VELOCITY, _SYNC_NONE)
        self._inp.target_velocity = self._zeros
        self._moving_to_target = False

    def _move(self) -> None:
        # A target with a velocity (feed-forward) is followed per joint time-optimally.
        sync = _SYNC_TIME if self._target_velocity is self._zeros else _SYNC_NONE
        self._set_mode(_POSITION, sync)
        inp = self._inp
        inp.target_position = self._target_list
        inp.target_velocity = self._target_velocity
        self._moving_to_target = True

    def _leaves_limits(self) -> bool:
        for e, lower, upper in zip(
            self._out.trajectory.position_extrema, self._guard_lower, self._guard_upper, strict=True
        ):
            if e.min < lower or e.max > upper:
                return True
        return False

    def _update(self) -> Result:
        otg, inp, out = self._otg, self._inp, self._out
        result = otg.update(inp, out)
        if self._moving_to_target and out.new_calculation and self._leaves_limits():
            self.limit_guards += 1
            inp.synchronization = self._synchronization = _SYNC_NONE
            result = otg.update(inp, out)
            if self._leaves_limits():
                self._brake()
                result = otg.update(inp, out)
        if result is not _WORKING and result is not _FINISHED:
            self.errors += 1
            return result
        out.pass_to_input(inp)
        PACK_STATE(self._s.state, 0, *out.new_position, *out.new_velocity, *out.new_acceleration)
        return result


class RuckigInterpolator(RuckigCore):
    """Ruckig online trajectory generation: a changed target is taken at once, while moving."""

    def set_target(
        self, position: FloatArray | Sequence[float], velocity: Sequence[float] | None = None
    ) -> None:
        """Hand a new target to Ruckig from the current state; an unchanged one costs nothing.

        `velocity` (rad/s, default zero) is the velocity to arrive with (feed-forward,
        ``c5g_client.feedforward``), clamped to the velocity limits; Ruckig then carries on at it
        past the target until the next one. A target with a velocity is followed per joint
        time-optimally (no synchronisation): each joint tracks its own motion, and a joint that
        jumps does not slow the others down."""
        values = self._take_target(position)
        if values is None:
            return
        target_velocity = self._zeros
        if velocity is not None:
            target_velocity = clamped(list(map(float, velocity)), self._vmin, self._vmax)
        self._take(values, target_velocity)

    def set_moving_target(self, position: list[float], velocity: list[float]) -> None:
        """`set_target` for a caller that hands new lists of finite floats and a velocity within
        the velocity limits in force (`c5g_client.feedforward`, on every packet): only the
        position is clamped into the joint limits; nothing else is checked again."""
        self._take(clamped(position, self._lower, self._upper), velocity)

    def _take(self, values: list[float], target_velocity: list[float]) -> None:
        if (
            self._moving_to_target
            and values == self._target_list
            and target_velocity == self._target_velocity
        ):
            return
        self._set_target_values(values)
        self._target_velocity = target_velocity
        if self._paused:
            self._target_waiting = True
            return
        self._move()

    def hold(self) -> None:
        """Brake to zero velocity within the limits and stay there (the target follows)."""
        self._target_waiting = False
        if self._moving_to_target:
            self._brake()

    def step(self) -> None:
        self._update()
        if not self._moving_to_target and not self._target_waiting:
            self._s.target[:] = self._s.pos
