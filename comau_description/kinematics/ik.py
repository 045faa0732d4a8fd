"""Analytical inverse kinematics of an OPW arm (Brandstötter, Angerer and Hofbaur, 2014): every
solution of a flange pose, and the one nearest the current joints within the limits.

The hot path (``inverse_nearest_values``, once per tick for ``i`` packets) is written in scalar
``math``. Nothing here raises on an unreachable pose: ``inverse_all`` returns no rows,
``inverse_nearest`` returns None.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np
import numpy.typing as npt

from comau_description.kinematics.geometry import (
    CACHE_ENTRIES_MAX,
    OpwConstants,
    OpwGeometry,
    opw_constants,
)
from comau_description.kinematics.rotations import SINGULAR_SIN, FloatArray, floats, zyz
from comau_description.kinematics.singular import (
    WRIST_FOLLOW_SIN,
    shoulder_plane,
    wrist_near_singularity,
)


class LimitedArm(Protocol):
    """What the inverse kinematics need of a robot profile: its geometry and position limits."""

    @property
    def geometry(self) -> OpwGeometry: ...
    @property
    def position_min_rad(self) -> FloatArray: ...
    @property
    def position_max_rad(self) -> FloatArray: ...


TWO_PI = 2.0 * math.pi
# The wrist centre this close to axis 1 (m) leaves joint 1 undefined: keep the current value.
SHOULDER_SINGULAR_M = 1e-9
# acos arguments this far past +-1 are rounding, not an unreachable pose (the arm fully stretched).
ACOS_SLACK = 1e-12
# Limits per profile, keyed by id() and holding the object so that its id stays unique.
_LIMITS_CACHE: dict[int, tuple[LimitedArm, tuple[float, ...], tuple[float, ...]]] = {}


def _limits(profile: LimitedArm) -> tuple[tuple[float, ...], tuple[float, ...]]:
    entry = _LIMITS_CACHE.get(id(profile))
    if entry is not None and entry[0] is profile:
        return entry[1], entry[2]
    low = tuple(profile.position_min_rad.tolist())
    high = tuple(profile.position_max_rad.tolist())
    if len(_LIMITS_CACHE) >= CACHE_ENTRIES_MAX:
        _LIMITS_CACHE.clear()
    _LIMITS_CACHE[id(profile)] = (profile, low, high)
    return low, high


def _acos(x: float) -> float:
    """acos, or nan when x is outside [-1, 1] by more than rounding."""
    if x > 1.0:
        return 0.0 if x <= 1.0 + ACOS_SLACK else math.nan
    if x < -1.0:
        return math.pi if x >= -1.0 - ACOS_SLACK else math.nan
    return math.acos(x)


def _arms(
    k: OpwConstants, cx: float, cy: float, cz: float, t1_hint: float, follow: bool = False
) -> list[tuple[float, float, float]]:
    """The arm angles (theta1, theta2, theta3) for a wrist centre: up to four (none: too far).

    ``follow``: near axis 1 (an arm with no lateral offset), the plane blended from ``t1_hint``
    (`singular.shoulder_plane`), the wrist centre reached in it."""
    plane = shoulder_plane(cx, cy, t1_hint) if follow and k.b == 0.0 else None
    if plane is not None:
        nx1 = cx * math.cos(plane) + cy * math.sin(plane) - k.a1  # signed: either side of axis 1
        t1_i, t1_ii = plane, plane - math.pi
    else:
        radial_sq = cx * cx + cy * cy - k.b * k.b
        if radial_sq < 0.0:
            return []
        nx1 = math.sqrt(radial_sq) - k.a1
        tmp2 = math.atan2(k.b, nx1 + k.a1)
        on_axis = cx * cx + cy * cy < SHOULDER_SINGULAR_M * SHOULDER_SINGULAR_M
        tmp1 = t1_hint + tmp2 if on_axis else math.atan2(cy, cx)
        t1_i = tmp1 - tmp2
        t1_ii = tmp1 + tmp2 - math.pi
    tmp3 = cz - k.c1
    tmp4 = nx1 + 2.0 * k.a1
    s1_sq = nx1 * nx1 + tmp3 * tmp3
    s2_sq = tmp4 * tmp4 + tmp3 * tmp3
    tmp9 = 2.0 * k.c2 * k.kappa
    arms: list[tuple[float, float, float]] = []
    if s1_sq > 0.0:
        acos2 = _acos((s1_sq + k.c2_sq - k.kappa_sq) / (2.0 * math.sqrt(s1_sq) * k.c2))
        acos3 = _acos((s1_sq - k.c2_sq - k.kappa_sq) / tmp9)
        if acos2 == acos2 and acos3 == acos3:  # not nan: the forward arm reaches
            base2 = math.atan2(nx1, tmp3)
            arms.append((t1_i, base2 - acos2, acos3 - k.psi3))
            arms.append((t1_i, base2 + acos2, -acos3 - k.psi3))
    if s2_sq > 0.0:
        acos2 = _acos((s2_sq + k.c2_sq - k.kappa_sq) / (2.0 * math.sqrt(s2_sq) * k.c2))
        acos3 = _acos((s2_sq - k.c2_sq - k.kappa_sq) / tmp9)
        if acos2 == acos2 and acos3 == acos3:  # the arm reaches over its back
            base2 = -math.atan2(tmp4, tmp3)
            arms.append((t1_ii, base2 - acos2, acos3 - k.psi3))
            arms.append((t1_ii, base2 + acos2, -acos3 - k.psi3))
    return arms


def _wrists(
    t1: float, t23: float, r: Sequence[float], t4_hint: float, follow: bool = False
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The two wrist solutions (theta4, theta5, theta6) for an arm solution.

    ``follow``: near the wrist singularity, joint 4 held at (or blended from) ``t4_hint`` and
    joints 5 and 6 fitted to it (`singular.wrist_near_singularity`)."""
    s1, c1, s23, c23 = math.sin(t1), math.cos(t1), math.sin(t23), math.cos(t23)
    # R_ce = R_0c^T @ R, only the elements that are needed.
    u, v, w = c1 * c23, s1 * c23, -s23
    x, y, z = c1 * s23, s1 * s23, c23
    e13 = u * r[2] + v * r[5] + w * r[8]
    e23 = -s1 * r[2] + c1 * r[5]
    e33 = x * r[2] + y * r[5] + z * r[8]
    sin5 = math.hypot(e13, e23)
    if follow and sin5 < WRIST_FOLLOW_SIN:
        rce = (
            u * r[0] + v * r[3] + w * r[6], u * r[1] + v * r[4] + w * r[7], e13,
            -s1 * r[0] + c1 * r[3], -s1 * r[1] + c1 * r[4], e23,
            0.0, 0.0, e33,
        )  # fmt: skip
        t4, t5, t6 = near = wrist_near_singularity(sin5, rce, t4_hint)
        return near, (t4 + math.pi, -t5, t6 - math.pi)
    t5 = math.atan2(sin5, e33)
    if sin5 >= SINGULAR_SIN:
        e31 = x * r[0] + y * r[3] + z * r[6]
        e32 = x * r[1] + y * r[4] + z * r[7]
        t4 = math.atan2(e23, e13)
        t6 = math.atan2(e32, -e31)
    else:
        # Axes 4 and 6 are aligned: keep axis 4 where it is and turn axis 6 alone.
        e11 = u * r[0] + v * r[3] + w * r[6]
        e12 = u * r[1] + v * r[4] + w * r[7]
        e21 = -s1 * r[0] + c1 * r[3]
        e22 = -s1 * r[1] + c1 * r[4]
        t4 = t4_hint
        if e33 > 0.0:
            t6 = math.atan2(e21 - e12, e11 + e22) - t4
        else:
            t6 = t4 - math.atan2(-(e12 + e21), e22 - e11)
    return (t4, t5, t6), (t4 + math.pi, -t5, t6 - math.pi)


def _wrap(angle: float) -> float:
    """The equivalent angle in (-pi, pi]."""
    wrapped = math.remainder(angle, TWO_PI)
    return math.pi if wrapped == -math.pi else wrapped


def _fit(q: float, current: float, low: float, high: float) -> float:
    """The equivalent q + 2 pi n nearest ``current`` inside [low, high], or nan if there is none."""
    d = current - q
    if d > math.pi or d < -math.pi:
        q += TWO_PI * round(d / TWO_PI)
    if q > high:
        q -= TWO_PI
    elif q < low:
        q += TWO_PI
    return q if low <= q <= high else math.nan


def _solutions(
    k: OpwConstants, position: Sequence[float], r: Sequence[float], hint: Sequence[float]
) -> list[tuple[float, ...]]:
    """Every OPW solution as OPW angles; ``hint`` (OPW angles) resolves the singular ones."""
    cx = position[0] - k.c4 * r[2]
    cy = position[1] - k.c4 * r[5]
    cz = position[2] - k.c4 * r[8]
    out: list[tuple[float, ...]] = []
    for t1, t2, t3 in _arms(k, cx, cy, cz, hint[0]):
        first, flipped = _wrists(t1, t2 + t3, r, hint[3])
        out.append((t1, t2, t3, *first))
        out.append((t1, t2, t3, *flipped))
    return out


def inverse_all(
    position_m: npt.ArrayLike, rotation: npt.ArrayLike, geometry: OpwGeometry
) -> FloatArray:
    """Every joint solution for a flange pose, shape (k, 6) with k in 0..8.

    Angles are wrapped to (-pi, pi]; the joint limits are not applied. Singular poses resolve the
    undefined joint (1 on the shoulder singularity, 4 on the wrist one) to 0.
    """
    k = opw_constants(geometry)
    p = floats(position_m, 3)
    r = floats(rotation, 9)
    zero = (0.0,) * 6
    rows = [
        [_wrap((t - o) * s) for t, o, s in zip(sol, k.offsets, k.signs, strict=True)]
        for sol in _solutions(k, p, r, zero)
    ]
    return np.array(rows, dtype=np.float64).reshape(len(rows), 6)


def inverse_nearest(
    position_m: npt.ArrayLike,
    rotation: npt.ArrayLike,
    q_current_rad: npt.ArrayLike,
    profile: LimitedArm,
    out: FloatArray | None = None,
) -> FloatArray | None:
    """The solution nearest ``q_current_rad`` inside the profile's limits, or None.

    Each joint takes the equivalent (q + 2 pi n) nearest its current value that is inside its
    limits, so joint 6 (+-2700 deg) never unwinds and joint 4 (+-210 deg) uses its full stroke.
    "Nearest" is the Euclidean distance in joint space. ``out``, if given, is filled and returned
    (no allocation). Never raises for a finite pose; None means unreachable within the limits.
    """
    return _nearest(
        floats(position_m, 3), floats(rotation, 9), floats(q_current_rad, 6), profile, out
    )


def inverse_nearest_values(
    values: npt.ArrayLike,
    q_current_rad: npt.ArrayLike,
    profile: LimitedArm,
    out: FloatArray | None = None,
) -> FloatArray | None:
    """:func:`inverse_nearest` of an ``i`` packet's values (x, y, z mm; ZYZ degrees).

    The same result as ``inverse_nearest(*pose_from_cartesian_values(values), ...)`` without the
    intermediate arrays: the form for the control loop.
    """
    x_mm, y_mm, z_mm, phi, theta, psi = floats(values, 6)
    rotation = zyz(math.radians(phi), math.radians(theta), math.radians(psi))
    position = [x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3]
    return _nearest(position, rotation, floats(q_current_rad, 6), profile, out)


def _fit_or_clamp(q: float, current: float, low: float, high: float) -> tuple[float, float]:
    """`_fit`, or when no equivalent is inside [low, high]: the equivalent nearest the limits,
    clamped; returns (value, how far it was clamped)."""
    fitted = _fit(q, current, low, high)
    if fitted == fitted:
        return fitted, 0.0
    q0 = q + TWO_PI * round((current - q) / TWO_PI)
    best_value, best_excess = q0, math.inf
    for candidate in (q0, q0 - TWO_PI, q0 + TWO_PI):
        value = min(max(candidate, low), high)
        excess = abs(candidate - value)
        if excess < best_excess:
            best_value, best_excess = value, excess
    return best_value, best_excess


CLAMP_WEIGHT = 1e6
"""With `clamp`, a radian clamped costs as much as a thousand radians of joint travel: the
solution that needs the least clamping wins, then the nearest."""


def solve_nearest(
    p: Sequence[float],
    r: Sequence[float],
    cur: Sequence[float],
    profile: LimitedArm,
    *,
    follow: bool = False,
    clamp: bool = False,
) -> tuple[float, ...] | None:
    """The solution nearest ``cur``: exact and inside the limits (None if there is none); with
    ``follow`` continuous near the wrist and shoulder singularities (`singular`); with ``clamp``
    the joints that have no equivalent inside their limits are clamped (the arm first, then the
    wrist solved for the clamped arm), so that any pose the arm's geometry reaches has one."""
    k = opw_constants(profile.geometry)
    low, high = _limits(profile)
    if not math.isfinite(sum(p) + sum(r) + sum(cur)):  # a nan or an inf anywhere
        return None
    signs, offsets = k.signs, k.offsets
    t1_hint = signs[0] * cur[0] + offsets[0]
    t4_hint = signs[3] * cur[3] + offsets[3]
    cx = p[0] - k.c4 * r[2]
    cy = p[1] - k.c4 * r[5]
    cz = p[2] - k.c4 * r[8]
    best: tuple[float, ...] | None = None
    best_cost = math.inf
    c1, c2, c3, c4, c5, c6 = cur
    for t1, t2, t3 in _arms(k, cx, cy, cz, t1_hint, follow):
        # The arm joints first, the elbow (the most often out of its limits) before the others:
        # a wrist is only solved for an arm inside its limits. nan compares false: out.
        if clamp:
            (q3, x3), (q2, x2), (q1, x1) = (
                _fit_or_clamp((t - offsets[j]) * signs[j], cur[j], low[j], high[j])
                for j, t in ((2, t3), (1, t2), (0, t1))
            )
            excess = x1 * x1 + x2 * x2 + x3 * x3
            if excess:  # the wrist of the arm that is there
                t1 = signs[0] * q1 + offsets[0]
                t2 = signs[1] * q2 + offsets[1]
                t3 = signs[2] * q3 + offsets[2]
        else:
            q3 = _fit((t3 - offsets[2]) * signs[2], c3, low[2], high[2])
            if q3 != q3:
                continue
            q2 = _fit((t2 - offsets[1]) * signs[1], c2, low[1], high[1])
            q1 = _fit((t1 - offsets[0]) * signs[0], c1, low[0], high[0])
            excess = 0.0
        d1, d2, d3 = q1 - c1, q2 - c2, q3 - c3
        arm_cost = d1 * d1 + d2 * d2 + d3 * d3 + CLAMP_WEIGHT * excess
        if not arm_cost < best_cost:
            continue
        for t4, t5, t6 in _wrists(t1, t2 + t3, r, t4_hint, follow):
            if clamp:
                (q4, x4), (q5, x5), (q6, x6) = (
                    _fit_or_clamp((t - offsets[j]) * signs[j], cur[j], low[j], high[j])
                    for j, t in ((3, t4), (4, t5), (5, t6))
                )
                wrist_excess = x4 * x4 + x5 * x5 + x6 * x6
            else:
                q4 = _fit((t4 - offsets[3]) * signs[3], c4, low[3], high[3])
                q5 = _fit((t5 - offsets[4]) * signs[4], c5, low[4], high[4])
                q6 = _fit((t6 - offsets[5]) * signs[5], c6, low[5], high[5])
                wrist_excess = 0.0
            d4, d5, d6 = q4 - c4, q5 - c5, q6 - c6
            cost = arm_cost + d4 * d4 + d5 * d5 + d6 * d6 + CLAMP_WEIGHT * wrist_excess
            if cost < best_cost:
                best, best_cost = (q1, q2, q3, q4, q5, q6), cost
    return best


def _nearest(
    p: Sequence[float],
    r: Sequence[float],
    cur: Sequence[float],
    profile: LimitedArm,
    out: FloatArray | None,
) -> FloatArray | None:
    best = solve_nearest(p, r, cur, profile)
    if best is None:
        return None
    if out is None:
        return np.array(best, dtype=np.float64)
    out[0], out[1], out[2], out[3], out[4], out[5] = best
    return out
