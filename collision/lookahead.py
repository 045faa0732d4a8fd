"""The look-ahead: where the robot would stop if the monitor sent 0 % now.

The override acts late: the state the monitor sees is up to one state period old, the monitor
decides once per cycle, and the client takes overrides in once per state period. Over that
latency ``t_L`` (`latency_s`) the robot may still speed up at its current limits; then, at 0 %,
the client's interpolator brakes every joint at the braking limits
(`lpc.override.limit_scales(0)`: half the robot's acceleration ``a_b`` and jerk ``j_b``, from
its kit's description, `lpc.kit.RobotDescription`).
Per joint, in its direction of motion, with speed ``u``, acceleration ``a0`` (estimated from two
states) and the limits in force now (``v_now``, ``a_now``, ``j_now``), the distance travelled
before standstill is bounded by::

    a1 = clip(a0 + j_now·t_L, 0, a_now)             acceleration when the stop begins
    u1 = min(v_now, u + max(a0, 0)·t_L + j_now·t_L²/2)
    u1·t_L                                          the latency
    + u2·a1/j_b,  u2 = u1 + a1²/(2·j_b)             the jerk ramp from a1 down to 0
    + u2²/(2·a_b) + u2·a_b/(2·j_b)                  Ruckig's jerk-limited brake from (u2, 0)

A joint without an acceleration limit (a robot that moves at constant speed and stops at once)
travels only over the latency, at most at its speed: ``v_now·t_L``. A joint at rest goes that
way towards its target (never past it). The law checks the distance at the stopping
configuration and half-way to it, beside the current one.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lpc.kit import RobotDescription
from lpc.override import limit_scales

FloatArray = npt.NDArray[np.float64]
# Below this joint speed (rad/s) a joint counts as standing still.
STANDSTILL_RAD_S = 1e-3
# Added to the computed latency: scheduling of three processes on a shared machine.
LATENCY_MARGIN_S = 0.01


def latency_s(rate_hz: float, state_rate_hz: float) -> float:
    """The look-ahead's latency: one monitor cycle, a state's age and the client's intake."""
    return 1.0 / rate_hz + 2.0 / state_rate_hz + LATENCY_MARGIN_S


class LookAhead:
    """Stopping configurations from a state (joint positions, velocities, target, override)."""

    def __init__(self, robot: RobotDescription, latency_s: float) -> None:
        self._vmax = np.asarray(robot.max_velocity_rad_s, dtype=float)
        self._amax = np.asarray(robot.max_acceleration_rad_s2, dtype=float)
        self._jmax = np.asarray(robot.max_jerk_rad_s3, dtype=float)
        self._lower = np.asarray(robot.position_min_rad, dtype=float)
        self._upper = np.asarray(robot.position_max_rad, dtype=float)
        self._instant = ~np.isfinite(self._amax)
        self.latency_s = latency_s
        _, brake_scale = limit_scales(0.0)
        self._a_brake = self._amax * brake_scale
        self._j_brake = self._jmax * brake_scale

    def stopping_distance_rad(
        self, speed_rad_s: FloatArray, accel_rad_s2: FloatArray, fraction: float
    ) -> FloatArray:
        """Per joint, the bound of the module docstring at override `fraction`; the speed and
        the acceleration are taken in the direction of motion (``accel < 0``: slowing)."""
        velocity_scale, accel_scale = limit_scales(fraction)
        t = self.latency_s
        u = np.abs(speed_rad_s)
        a0 = accel_rad_s2
        v_now = np.maximum(self._vmax * velocity_scale, u)
        a_now = self._amax * accel_scale
        j_now = self._jmax * accel_scale
        a_b, j_b = self._a_brake, self._j_brake
        with np.errstate(invalid="ignore"):  # an infinite jerk limit: no ramps
            a1 = np.clip(a0 + j_now * t, 0.0, a_now)
            u1 = np.minimum(v_now, u + np.maximum(a0, 0.0) * t + j_now * t * t / 2)
            u1 = np.where(np.isfinite(u1), u1, np.minimum(v_now, u + a_now * t))
            u2 = u1 + a1 * a1 / (2 * j_b)
            ramps = u2 * a1 / j_b + u2 * a_b / (2 * j_b)
            braking: FloatArray = u1 * t + np.nan_to_num(ramps, nan=0.0) + u2 * u2 / (2 * a_b)
        instant = self._instant
        if not instant.any():
            return braking
        # No acceleration limit: over the latency it may go at its full speed, then it stops.
        reach: FloatArray = np.where(instant, v_now * t, braking)
        return reach

    def stop_configuration(
        self,
        position_rad: FloatArray,
        velocity_rad_s: FloatArray,
        accel_rad_s2: FloatArray,
        target_rad: FloatArray,
        fraction: float,
    ) -> FloatArray:
        """Where the robot would stand after braking from this state, inside the joint limits."""
        direction = np.sign(velocity_rad_s)
        still = np.abs(velocity_rad_s) < STANDSTILL_RAD_S
        direction[still] = np.sign(target_rad - position_rad)[still]
        reach = self.stopping_distance_rad(velocity_rad_s, accel_rad_s2 * direction, fraction)
        gap = np.abs(target_rad - position_rad)
        reach = np.where(still, np.minimum(reach, gap), reach)
        stop: FloatArray = np.clip(position_rad + direction * reach, self._lower, self._upper)
        return stop
