"""``make_interpolator``: the interpolator of a name (the ``--interpolator`` choice)."""

from __future__ import annotations

from collections.abc import Callable

from c5g_client.errors import ConfigError
from c5g_client.interpolators.pid import PidInterpolator
from c5g_client.interpolators.protocol import INTERPOLATOR_NAMES, Interpolator, InterpolatorName
from c5g_client.interpolators.ruckig_online import RuckigInterpolator
from c5g_client.interpolators.stop_and_go import StopAndGoInterpolator
from c5g_client.limits import JointLimits

# A new interpolator is a module of this package, a member of `InterpolatorName` and a row here.
_MAKERS: dict[InterpolatorName, Callable[[JointLimits, float], Interpolator]] = {
    InterpolatorName.RUCKIG: RuckigInterpolator,
    InterpolatorName.PID: PidInterpolator,
    InterpolatorName.STOP_AND_GO: StopAndGoInterpolator,
}


def make_interpolator(name: str, limits: JointLimits, period_s: float) -> Interpolator:
    """The interpolator called ``name`` (one of ``INTERPOLATOR_NAMES``) for ``limits``."""
    try:
        maker = _MAKERS[InterpolatorName(name)]
    except ValueError:
        raise ConfigError(
            f"unknown interpolator {name!r}: choose one of {', '.join(INTERPOLATOR_NAMES)}"
        ) from None
    return maker(limits, period_s)
