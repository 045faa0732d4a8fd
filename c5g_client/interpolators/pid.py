"""``PidInterpolator``, the thesis's ``RobotMovementPID`` (thesis 4.2.4): per-joint PID on the
position error giving a velocity, saturated to the velocity limit, to the speed from which the
acceleration limit can still stop at the target, and to the acceleration limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from c5g_client.errors import ConfigError
from c5g_client.interpolators.base import JOINT_COUNT, FloatArray, InterpolatorBase
from c5g_client.limits import JointLimits
from lpc.override import limit_scales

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


class PidInterpolator(InterpolatorBase):
    """The thesis's RobotMovementPID: per-joint PID on position, velocity and acceleration capped.

    Gains: ``PidGains`` (defaults: the ``PID_*`` module constants). No jerk limit: the
    acceleration jumps between ±limit, which is what makes it a rough baseline.
    """

    def __init__(
        self, limits: JointLimits, period_s: float, *, gains: PidGains | None = None
    ) -> None:
        super().__init__(limits, period_s)
        self.gains = gains or PidGains()
        self._vmax_full = [float(x) for x in limits.max_velocity_rad_s]
        self._amax_full = [float(x) for x in limits.max_acceleration_rad_s2]
        # The limits in force: the robot's scaled by the override (`set_override`).
        self._vmax = list(self._vmax_full)
        self._amax = list(self._amax_full)
        self._override = 1.0
        self._integral = [0.0] * JOINT_COUNT
        ki = self.gains.ki_per_s2
        self._integral_max = [
            PID_INTEGRAL_SHARE * v / ki if ki > 0 else 0.0 for v in self._vmax_full
        ]
        self._p = [0.0] * JOINT_COUNT
        self._v = [0.0] * JOINT_COUNT
        self._holding = True
        self._at_rest = False
        self.reset(np.clip(np.zeros(JOINT_COUNT), limits.position_min_rad, limits.position_max_rad))

    def _on_reset(self) -> None:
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

    def set_override(self, fraction: float) -> None:
        """Scale the velocity and acceleration caps (`lpc.override.limit_scales`); the
        target stays, so 0 % brakes to a standstill and a rising override goes on to it."""
        fraction = min(max(fraction, 0.0), 1.0)
        if fraction == self._override:
            return
        self._override = fraction
        velocity_scale, accel_scale = limit_scales(fraction)
        self._vmax = [v * velocity_scale for v in self._vmax_full]
        self._amax = [a * accel_scale for a in self._amax_full]
        self._at_rest = False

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
