"""Online interpolators: from a joint target, this period's command (thesis 4.2.3.6 and 4.2.4).

One small interface, the thesis's ``RobotMovementInterface`` (set a move, next positions, next
velocities): ``reset()`` seeds the state, ``set_target()`` sets the move, ``hold()`` stops smoothly,
``step()`` advances one period, and ``position``/``velocity``/``acceleration`` are this period's
command (read-only (6,) views, reused every period). Three implementations:

- ``RuckigInterpolator`` (default; Reflexxes' successor, thesis 4.2.4.1): a changed target is handed
  to Ruckig at once from the current position, velocity and acceleration, no stop in between.
- ``PidInterpolator`` (the thesis's ``RobotMovementPID``): per-joint PID on the position error
  giving a velocity, saturated to the velocity limit, to the speed from which the acceleration
  limit can still stop at the target, and to the acceleration limit.
- ``StopAndGoInterpolator`` (the eORL interpolator of thesis 4.2.4): a new target aborts the motion,
  the robot brakes to a standstill, then a fresh point-to-point move starts to the newest target.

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

import math
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
import numpy.typing as npt
from ruckig import (
    ControlInterface,
    InputParameter,
    OutputParameter,
    Result,
    Ruckig,
    Synchronization,
)

from c5g_client.errors import ConfigError
from c5g_client.limits import JointLimits

FloatArray = npt.NDArray[np.float64]
InterpolatorName = Literal["ruckig", "pid", "stop-and-go"]
INTERPOLATOR_NAMES: tuple[InterpolatorName, ...] = ("ruckig", "pid", "stop-and-go")
JOINT_COUNT = 6
# Slack on the position-limit check of a Ruckig trajectory (rad): round-off only.
_LIMIT_SLACK_RAD = 1e-9
# Below this speed (rad/s) and acceleration (rad/s²) the stop-and-go robot counts as standing still.
_STANDSTILL = 1e-12

# RobotMovementPID default gains, per joint, on the position error e = target - position (rad):
# v = kp·e + ki·∫e dt − kd·v_prev, then saturated. kp = 20 /s is a 50 ms time constant near the
# target (kp·period = 0.04 at 2 ms: far from discrete instability). ki = 0: the plant here is a
# pure integrator (the command is the position), which has no steady-state error to remove, and
# any integral only adds overshoot; it is kept for plants that need it, with anti-windup
# (integrating only while unsaturated, clamped to PID_INTEGRAL_SHARE of the velocity limit).
# kd damps on the measured velocity, not on the error, so target jumps give no derivative kick.
PID_KP_PER_S = 20.0
PID_KI_PER_S2 = 0.0
PID_KD = 0.02
PID_INTEGRAL_SHARE = 0.1


@dataclass(frozen=True, slots=True, kw_only=True)
class PidGains:
    """Gains of ``PidInterpolator`` (same for every joint)."""

    kp_per_s: float = PID_KP_PER_S
    ki_per_s2: float = PID_KI_PER_S2
    kd: float = PID_KD

    def __post_init__(self) -> None:
        if not (self.kp_per_s > 0.0 and self.ki_per_s2 >= 0.0 and self.kd >= 0.0):
            raise ConfigError(f"PID gains must be kp > 0, ki >= 0, kd >= 0, got {self}")


class Interpolator(Protocol):
    """The thesis's RobotMovementInterface."""

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None: ...
    def set_target(self, position: FloatArray) -> None: ...
    def hold(self) -> None: ...
    def step(self) -> None: ...
    @property
    def position(self) -> FloatArray: ...
    @property
    def velocity(self) -> FloatArray: ...
    @property
    def acceleration(self) -> FloatArray: ...
    @property
    def target(self) -> FloatArray: ...


class _State:
    """Preallocated command arrays and their read-only views (no allocation per period)."""

    __slots__ = ("acc", "acc_view", "pos", "pos_view", "target", "target_view", "vel", "vel_view")

    def __init__(self) -> None:
        self.pos = np.zeros(JOINT_COUNT)
        self.vel = np.zeros(JOINT_COUNT)
        self.acc = np.zeros(JOINT_COUNT)
        self.target = np.zeros(JOINT_COUNT)
        self.pos_view = _read_only(self.pos)
        self.vel_view = _read_only(self.vel)
        self.acc_view = _read_only(self.acc)
        self.target_view = _read_only(self.target)


def _read_only(array: FloatArray) -> FloatArray:
    view = array.view()
    view.flags.writeable = False
    return view


def _finite6(values: FloatArray) -> bool:
    return all(math.isfinite(values[j]) for j in range(JOINT_COUNT))


class _Base:
    """Shared state handling; subclasses implement the motion."""

    def __init__(self, limits: JointLimits, period_s: float) -> None:
        if not period_s > 0.0:
            raise ConfigError(f"period_s must be positive, got {period_s}")
        self._limits = limits
        self._period_s = period_s
        self._lower = [float(x) for x in limits.position_min_rad]
        self._upper = [float(x) for x in limits.position_max_rad]
        self._s = _State()
        self._target_list: list[float] = [0.0] * JOINT_COUNT
        self.rejected_targets = 0
        """Targets with a NaN/inf value: never used (the link rejects them first)."""

    @property
    def position(self) -> FloatArray:
        return self._s.pos_view

    @property
    def velocity(self) -> FloatArray:
        return self._s.vel_view

    @property
    def acceleration(self) -> FloatArray:
        return self._s.acc_view

    @property
    def target(self) -> FloatArray:
        """The target in force, clamped into the joint limits."""
        return self._s.target_view

    def _take_target(self, position: FloatArray) -> list[float] | None:
        """``position`` clamped into the joint limits, as floats; None when not finite."""
        raw = position.tolist() if isinstance(position, np.ndarray) else position
        values: list[float] = [float(x) for x in raw]
        isfinite = math.isfinite
        if not all(isfinite(v) for v in values):
            self.rejected_targets += 1
            return None
        lower, upper = self._lower, self._upper
        for j in range(JOINT_COUNT):
            v = values[j]
            if v < lower[j]:
                values[j] = lower[j]
            elif v > upper[j]:
                values[j] = upper[j]
        return values

    def _set_target_values(self, values: list[float]) -> None:
        self._target_list = values
        self._s.target[:] = values

    def _seed(
        self, position: FloatArray, velocity: FloatArray | None, acceleration: FloatArray | None
    ) -> None:
        s = self._s
        s.pos[:] = position
        s.vel[:] = 0.0 if velocity is None else velocity
        s.acc[:] = 0.0 if acceleration is None else acceleration
        if not (_finite6(s.pos) and _finite6(s.vel) and _finite6(s.acc)):
            raise ConfigError("reset() needs finite position, velocity and acceleration")
        np.clip(s.pos, self._limits.position_min_rad, self._limits.position_max_rad, out=s.target)
        self._target_list = [float(x) for x in s.target.tolist()]


class _RuckigCore(_Base):
    """A Ruckig generator with reused input/output objects and the position-limit guard."""

    def __init__(self, limits: JointLimits, period_s: float) -> None:
        super().__init__(limits, period_s)
        self._otg = Ruckig(JOINT_COUNT, period_s)
        self._inp = InputParameter(JOINT_COUNT)
        self._out = OutputParameter(JOINT_COUNT)
        inp = self._inp
        inp.max_velocity = [float(x) for x in limits.max_velocity_rad_s]
        inp.max_acceleration = [float(x) for x in limits.max_acceleration_rad_s2]
        inp.max_jerk = [float(x) for x in limits.max_jerk_rad_s3]
        self._zeros = [0.0] * JOINT_COUNT
        self._moving_to_target = False
        self.errors = 0
        """Ruckig updates that returned an error: the command then stays where it was."""
        self.limit_guards = 0
        """Trajectories that would have left the joint limits and were replaced."""
        self.reset(np.clip(np.zeros(JOINT_COUNT), limits.position_min_rad, limits.position_max_rad))

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None:
        """Seed from a (measured) state; then brake to a standstill until a target comes."""
        self._seed(position, velocity, acceleration)
        s, inp = self._s, self._inp
        inp.current_position = s.pos
        inp.current_velocity = s.vel
        inp.current_acceleration = s.acc
        self._otg.reset()
        self._brake()

    def _brake(self) -> None:
        inp = self._inp
        inp.control_interface = ControlInterface.Velocity
        inp.synchronization = Synchronization.No
        inp.target_velocity = self._zeros
        inp.target_acceleration = self._zeros
        self._moving_to_target = False

    def _move(self) -> None:
        inp = self._inp
        inp.control_interface = ControlInterface.Position
        inp.synchronization = Synchronization.Time
        inp.target_position = self._target_list
        inp.target_velocity = self._zeros
        inp.target_acceleration = self._zeros
        self._moving_to_target = True

    def _leaves_limits(self) -> bool:
        extrema = self._out.trajectory.position_extrema
        lower, upper = self._lower, self._upper
        for j in range(JOINT_COUNT):
            e = extrema[j]
            if e.min < lower[j] - _LIMIT_SLACK_RAD or e.max > upper[j] + _LIMIT_SLACK_RAD:
                return True
        return False

    def _update(self) -> Result:
        otg, inp, out = self._otg, self._inp, self._out
        result = otg.update(inp, out)
        if out.new_calculation and self._moving_to_target and self._leaves_limits():
            self.limit_guards += 1
            inp.synchronization = Synchronization.No
            result = otg.update(inp, out)
            if self._leaves_limits():
                self._brake()
                result = otg.update(inp, out)
        if result is not Result.Working and result is not Result.Finished:
            self.errors += 1
            return result
        out.pass_to_input(inp)
        s = self._s
        s.pos[:] = out.new_position
        s.vel[:] = out.new_velocity
        s.acc[:] = out.new_acceleration
        return result


class RuckigInterpolator(_RuckigCore):
    """Ruckig online trajectory generation: a changed target is taken at once, while moving."""

    def set_target(self, position: FloatArray) -> None:
        """Hand a new target to Ruckig from the current state; an unchanged one costs nothing."""
        values = self._take_target(position)
        if values is None or (self._moving_to_target and values == self._target_list):
            return
        self._set_target_values(values)
        self._move()

    def hold(self) -> None:
        """Brake to zero velocity within the limits and stay there (the target follows)."""
        if self._moving_to_target:
            self._brake()

    def step(self) -> None:
        self._update()
        if not self._moving_to_target:
            self._s.target[:] = self._s.pos


class StopAndGoInterpolator(_RuckigCore):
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

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None:
        self._pending = False
        super().reset(position, velocity, acceleration)

    def hold(self) -> None:
        """Brake to zero velocity and stay; a waiting target is dropped."""
        self._pending = False
        self._brake()

    def step(self) -> None:
        result = self._update()
        if self._pending and result is Result.Finished:
            self._pending = False
            self._move()
        elif not self._moving_to_target and not self._pending:
            self._s.target[:] = self._s.pos


class PidInterpolator(_Base):
    """The thesis's RobotMovementPID: per-joint PID on position, velocity and acceleration capped.

    Gains: ``PidGains`` (defaults: the ``PID_*`` module constants). No jerk limit: the
    acceleration jumps between ±limit, which is what makes it a rough baseline.
    """

    def __init__(
        self, limits: JointLimits, period_s: float, *, gains: PidGains | None = None
    ) -> None:
        super().__init__(limits, period_s)
        self.gains = gains or PidGains()
        self._vmax = [float(x) for x in limits.max_velocity_rad_s]
        self._amax = [float(x) for x in limits.max_acceleration_rad_s2]
        self._integral = [0.0] * JOINT_COUNT
        ki = self.gains.ki_per_s2
        self._integral_max = [PID_INTEGRAL_SHARE * v / ki if ki > 0 else 0.0 for v in self._vmax]
        self._p = [0.0] * JOINT_COUNT
        self._v = [0.0] * JOINT_COUNT
        self._holding = True
        self._at_rest = False
        self.reset(np.clip(np.zeros(JOINT_COUNT), limits.position_min_rad, limits.position_max_rad))

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None:
        self._seed(position, velocity, acceleration)
        self._p = [float(x) for x in self._s.pos]
        self._v = [float(x) for x in self._s.vel]
        self._integral = [0.0] * JOINT_COUNT
        self._holding = True
        self._at_rest = False

    def set_target(self, position: FloatArray) -> None:
        values = self._take_target(position)
        if values is not None:
            if self._holding or values != self._target_list:
                self._at_rest = False
            self._set_target_values(values)
            self._holding = False

    def hold(self) -> None:
        self._holding = True

    def step(self) -> None:
        dt = self._period_s
        s = self._s
        target = self._target_list
        p, v = self._p, self._v
        if self._at_rest:
            s.acc.fill(0.0)
            return  # standing still where it should: the command stays as it is
        kp, ki, kd = self.gains.kp_per_s, self.gains.ki_per_s2, self.gains.kd
        for j in range(JOINT_COUNT):
            a_dt = self._amax[j] * dt
            v_prev = v[j]
            if self._holding:
                # Brake at the acceleration limit to a standstill.
                v_new = (
                    v_prev - a_dt if v_prev > a_dt else (v_prev + a_dt if v_prev < -a_dt else 0.0)
                )
            else:
                error = target[j] - p[j]
                integral = self._integral[j]
                v_des = kp * error + ki * integral - kd * v_prev
                v_cap = min(self._vmax[j], _discrete_stopping_speed(abs(error), a_dt * dt, a_dt))
                if -v_cap < v_des < v_cap:
                    # Anti-windup: integrate only while the output is not saturated.
                    bound = self._integral_max[j]
                    self._integral[j] = min(max(integral + error * dt, -bound), bound)
                else:
                    v_des = v_cap if v_des > 0.0 else -v_cap
                v_new = min(max(v_des, v_prev - a_dt), v_prev + a_dt)
            p_new = p[j] + v_new * dt
            # Backstop: never command outside the joint limits.
            p_new = min(max(p_new, self._lower[j]), self._upper[j])
            v_new = (p_new - p[j]) / dt
            s.acc[j] = (v_new - v_prev) / dt
            p[j] = p_new
            v[j] = v_new
            s.pos[j] = p_new
            s.vel[j] = v_new
        # Standing still and nothing that could change it (no integral term winding up): the next
        # steps would compute the same command, until a new target.
        self._at_rest = not any(v) and (self._holding or ki == 0.0)
        if self._holding:
            s.target[:] = s.pos


def _discrete_stopping_speed(distance: float, a_dt2: float, a_dt: float) -> float:
    """The highest speed v from which braking by a·dt per period lands exactly on ``distance``.

    Braking from v = (m + f)·a·dt (m whole, 0 <= f < 1) moves v, v - a·dt, ..., f·a·dt, 0: a
    distance of a·dt²·(m + 1)·(f + m/2), inverted here. From that speed the next period's bound is
    exactly v - a·dt, so the acceleration limit can always follow it and nothing overshoots.
    """
    u = distance / a_dt2
    m = math.floor(0.5 * (math.sqrt(1.0 + 8.0 * u) - 1.0))
    f = min(max(u / (m + 1) - 0.5 * m, 0.0), 1.0)
    return (m + f) * a_dt


def make_interpolator(name: str, limits: JointLimits, period_s: float) -> Interpolator:
    """The interpolator called ``name`` (one of ``INTERPOLATOR_NAMES``) for ``limits``."""
    if name == "ruckig":
        return RuckigInterpolator(limits, period_s)
    if name == "pid":
        return PidInterpolator(limits, period_s)
    if name == "stop-and-go":
        return StopAndGoInterpolator(limits, period_s)
    raise ConfigError(
        f"unknown interpolator {name!r}: choose one of {', '.join(INTERPOLATOR_NAMES)}"
    )
