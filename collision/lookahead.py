"""The look-ahead: where the robot would stop if the monitor sent 0 % now.

The override acts late: the state the monitor sees is up to one state period old, the monitor
decides once per cycle, and the client takes overrides in once per state period. Over that
latency ``t_L`` the robot may still speed up at its current limits; then, at 0 %, the client's
interpolator brakes every joint at the braking limits (`c5g_client.override.limit_scales(0)`:
half the robot's acceleration and jerk). Per joint, from speed ``u`` with acceleration ``a_now``
allowed now, braking deceleration ``a`` and jerk ``j``, the distance travelled before standstill
is bounded by::

    u·t_L + a_now·t_L²/2                      (latency, still accelerating)
    + (u1 + a_now²/(2j))·(a_now + a)/j         (the jerk ramp from +a_now to -a)
    + u1²/(2a)                                 (braking), u1 = min(u + a_now·t_L, v_now)

in the direction of the joint's velocity (towards the target when it stands still). The law
checks the distance at the stopping configuration and half-way to it, beside the current one.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from c5g_client.limits import JointLimits
from c5g_client.override import limit_scales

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

    def __init__(self, limits: JointLimits, latency_s: float) -> None:
        self._vmax = np.asarray(limits.max_velocity_rad_s, dtype=float)
        self._amax = np.asarray(limits.max_acceleration_rad_s2, dtype=float)
        self._jmax = np.asarray(limits.max_jerk_rad_s3, dtype=float)
        self._lower = np.asarray(limits.position_min_rad, dtype=float)
        self._upper = np.asarray(limits.position_max_rad, dtype=float)
        self.latency_s = latency_s
        _, brake_scale = limit_scales(0.0)
        self._a_brake = self._amax * brake_scale
        self._j_brake = self._jmax * brake_scale

    def stopping_distance_rad(self, speed_rad_s: FloatArray, fraction: float) -> FloatArray:
        """Per joint, the bound of the module docstring at override `fraction`."""
        velocity_scale, accel_scale = limit_scales(fraction)
        t = self.latency_s
        u = np.abs(speed_rad_s)
        a_now = self._amax * accel_scale
        v_now = np.maximum(self._vmax * velocity_scale, u)
        a, j = self._a_brake, self._j_brake
        u1 = np.minimum(u + a_now * t, v_now)
        with np.errstate(divide="ignore", invalid="ignore"):
            ramp = np.where(np.isfinite(j), (u1 + a_now**2 / (2 * j)) * (a_now + a) / j, 0.0)
        return u * t + a_now * t * t / 2 + ramp + u1**2 / (2 * a)

    def stop_configuration(
        self,
        position_rad: FloatArray,
        velocity_rad_s: FloatArray,
        target_rad: FloatArray,
        fraction: float,
    ) -> FloatArray:
        """Where the robot would stand after braking from this state, inside the joint limits."""
        direction = np.sign(velocity_rad_s)
        still = np.abs(velocity_rad_s) < STANDSTILL_RAD_S
        direction[still] = np.sign(target_rad - position_rad)[still]
        reach = self.stopping_distance_rad(velocity_rad_s, fraction)
        # Never past the target for a joint at rest (it would not move beyond it).
        gap = np.abs(target_rad - position_rad)
        reach = np.where(still, np.minimum(reach, gap), reach)
        stop: FloatArray = np.clip(position_rad + direction * reach, self._lower, self._upper)
        return stop
