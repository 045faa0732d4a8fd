"""How well any robot could follow a joint's target: the least RMS error of a path within the
joint's acceleration limit (and, when given, its speed limit), knowing the whole target in
advance and with no delay at all.

The target is sampled at its frames (times `t_s`, nearly uniform: the step `dt` is their
median). A path of the joint whose acceleration never exceeds `a_max` has, at those instants,
second differences `|x[k+1] - 2 x[k] + x[k-1]| <= a_max dt^2` (a second difference is the
acceleration integrated over a triangle of area `dt^2`), and one whose speed never exceeds
`v_max` has first differences `|x[k+1] - x[k]| <= v_max dt`. So the least RMS of `x - target` over
the sampled paths with that bound is a lower bound of the RMS error of every robot whose joint
has that acceleration limit, whatever its interpolator, filter, lead or look-ahead (the speed
and jerk limits, the delay of the chain and the not knowing the future only add to it):

    minimise  sum_{t_k >= start} (x[k] - target[k])^2
    subject to  |D2 x| <= a_max dt^2,  |D1 x| <= v_max dt
    (D2, D1: second and first differences, over the whole series: the path may start early for
    what comes after `start_s`)

a convex quadratic programme, solved by the alternating direction method of multipliers (Boyd
et al., "Distributed Optimization and Statistical Learning via the Alternating Direction Method
of Multipliers", 2011, section 6.1: the x-update a linear solve with `W + rho A^T A`
(`A = [D1; D2]`), whose
inverse is computed once; the z-update a clip), run until the constraint holds to `TOLERANCE`
of its bound: the figure is the programme's least RMS to about 0.1°. numpy only. The RMS is over
the samples from `start_s` on, as the lag figures are (`measurement.analysis.tracking.LAG_START_S`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from measurement.errors import InputError

__all__ = ["followable_path_deg", "followable_rms_deg"]

FloatArray = npt.NDArray[np.float64]

RHO = 50.0
"""ADMM's penalty (for targets in degrees and second differences of a few tenths of a degree:
converges in a few hundred iterations)."""
MAX_ITERATIONS = 5000
TOLERANCE = 1e-4
"""Stop when the constraint is met to this fraction of its bound and the path moved by less
than this (degrees) in an iteration."""
MAX_SAMPLES = 4000
"""The dense solve's size (4000 samples: 128 MB); a longer target is refused."""


def followable_rms_deg(
    target_deg: npt.ArrayLike,
    t_s: npt.ArrayLike,
    max_acceleration_deg_s2: float,
    start_s: float,
    max_velocity_deg_s: float | None = None,
) -> float:
    """The least RMS error (degrees) from `start_s` on of a path with accelerations within
    `max_acceleration_deg_s2` (and speeds within `max_velocity_deg_s`) against `target_deg`."""
    target = np.asarray(target_deg, dtype=np.float64)
    path = followable_path_deg(target, t_s, max_acceleration_deg_s2, start_s, max_velocity_deg_s)
    times = np.asarray(t_s, dtype=np.float64)
    tail = times >= times[0] + start_s
    return float(np.sqrt(np.mean((path - target)[tail] ** 2)))


def followable_path_deg(
    target_deg: npt.ArrayLike,
    t_s: npt.ArrayLike,
    max_acceleration_deg_s2: float,
    start_s: float,
    max_velocity_deg_s: float | None = None,
) -> FloatArray:
    """The path (degrees, at the target's samples) of the module docstring's programme: the
    nearest to `target_deg` from `start_s` on within the limits."""
    target = np.asarray(target_deg, dtype=np.float64)
    times = np.asarray(t_s, dtype=np.float64)
    n = target.shape[0]
    if target.ndim != 1 or times.shape != (n,) or n < 3:
        raise InputError(f"one target per time, at least 3: {target.shape}, {times.shape}")
    if n > MAX_SAMPLES:
        raise InputError(f"at most {MAX_SAMPLES} samples, got {n}")
    for name, limit in (
        ("acceleration", max_acceleration_deg_s2),
        ("speed", 1.0 if max_velocity_deg_s is None else max_velocity_deg_s),
    ):
        if not (math.isfinite(limit) and limit > 0.0):
            raise InputError(f"the {name} limit must be positive, got {limit}")
    if not (np.all(np.isfinite(target)) and np.all(np.isfinite(times))):
        raise InputError("the target and its times must be finite")
    dt = float(np.median(np.diff(times)))
    if not dt > 0.0:
        raise InputError("the times must increase")
    d2 = np.zeros((n - 2, n))
    rows = np.arange(n - 2)
    d2[rows, rows] = 1.0
    d2[rows, rows + 1] = -2.0
    d2[rows, rows + 2] = 1.0
    blocks = [d2]
    bounds = [np.full(n - 2, max_acceleration_deg_s2 * dt * dt)]
    if max_velocity_deg_s is not None:
        d1 = np.zeros((n - 1, n))
        rows = np.arange(n - 1)
        d1[rows, rows] = -1.0
        d1[rows, rows + 1] = 1.0
        blocks.append(d1)
        bounds.append(np.full(n - 1, max_velocity_deg_s * dt))
    d = np.vstack(blocks)
    bound = np.concatenate(bounds)
    tail = times >= times[0] + start_s
    if np.count_nonzero(tail) < 2:
        raise InputError(f"fewer than 2 samples after {start_s} s")
    weight = tail.astype(np.float64)
    solve = np.linalg.inv(np.diag(weight) + RHO * d.T @ d)
    x = target.copy()
    z = np.clip(d @ x, -bound, bound)
    w = np.zeros(d.shape[0])
    for _ in range(MAX_ITERATIONS):
        previous = x
        x = solve @ (weight * target + RHO * d.T @ (z - w))
        dx = d @ x
        z = np.clip(dx + w, -bound, bound)
        w += dx - z
        if np.all(np.abs(dx - z) <= TOLERANCE * bound) and np.max(np.abs(x - previous)) < TOLERANCE:
            break
    path: FloatArray = x
    return path
