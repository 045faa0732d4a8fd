"""Online interpolators: from a joint target, this period's command (thesis 4.2.3.6 and 4.2.4).

One small interface, the thesis's ``RobotMovementInterface`` (``protocol``), and three
implementations, a module each:

- ``RuckigInterpolator`` (``ruckig_online``; default): a changed target is handed to Ruckig at once
  from the current position, velocity and acceleration, no stop in between.
- ``PidInterpolator`` (``pid``, the thesis's ``RobotMovementPID``): per-joint PID on the position
  error, saturated to the velocity and acceleration limits.
- ``StopAndGoInterpolator`` (``stop_and_go``, the eORL interpolator): a new target aborts the
  motion, the robot brakes to a standstill, then moves to the newest target.

``make_interpolator`` (``factory``) builds one by name.
"""

from c5g_client.interpolators.factory import make_interpolator
from c5g_client.interpolators.pid import (
    PID_INTEGRAL_SHARE,
    PID_KD,
    PID_KI_PER_S2,
    PID_KP_PER_S,
    PidGains,
    PidInterpolator,
)
from c5g_client.interpolators.protocol import INTERPOLATOR_NAMES, Interpolator, InterpolatorName
from c5g_client.interpolators.ruckig_online import RuckigCore, RuckigInterpolator
from c5g_client.interpolators.stop_and_go import StopAndGoInterpolator

__all__ = [
    "INTERPOLATOR_NAMES",
    "PID_INTEGRAL_SHARE",
    "PID_KD",
    "PID_KI_PER_S2",
    "PID_KP_PER_S",
    "Interpolator",
    "InterpolatorName",
    "PidGains",
    "PidInterpolator",
    "RuckigCore",
    "RuckigInterpolator",
    "StopAndGoInterpolator",
    "make_interpolator",
]
