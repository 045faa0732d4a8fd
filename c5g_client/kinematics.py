"""Forward and analytical inverse kinematics of an ortho-parallel arm with a spherical wrist.

The closed form is Brandstötter, Angerer and Hofbaur, "An analytical solution of the inverse
kinematics problem of industrial serial manipulators with an ortho-parallel basis and a spherical
wrist" (Austrian Robotics Workshop 2014), "OPW" for short. The robot's joint values ``q`` map to the
OPW angles as ``theta = sign * q + offset`` (:class:`~c5g_client.profile.OpwGeometry`).

The pose is the one of the flange frame (z the flange normal) in the base frame: a position in
metres and a 3x3 rotation matrix. Orientations in ``i`` packets are Comau ZYZ Euler angles in
degrees, ``R = Rz(phi) @ Ry(theta) @ Rz(psi)``.

The hot path (``inverse_nearest``, once per tick for ``i`` packets) is written in scalar ``math``:
numpy's per-call overhead on 3- and 6-element arrays would cost more than the arithmetic.
Nothing here raises on an unreachable pose: ``inverse_all`` returns no rows, ``inverse_nearest``
returns None.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from c5g_client.profile import OpwGeometry, RobotProfile

__all__ = [
    "forward",
    "inverse_all",
    "inverse_nearest",
    "inverse_nearest_values",
    "matrix_to_zyz_deg",
    "pose_from_cartesian_values",
    "pose_to_cartesian_values",
    "zyz_deg_to_matrix",
]

FloatArray = npt.NDArray[np.float64]

TWO_PI = 2.0 * math.pi
# Below this sin(theta) (ZYZ) or sin(theta5) (wrist) the two outer rotations share one axis and only
# their sum (or difference) is defined. 1e-8 balances the two errors: the general formula loses
# ~1e-16/sin of precision, the singular one neglects a rotation of sin; both stay below 1e-8 rad.
SINGULAR_SIN = 1e-8
# The wrist centre this close to axis 1 (m) leaves joint 1 undefined: keep the current value.
SHOULDER_SINGULAR_M = 1e-9
# acos arguments this far past +-1 are rounding, not an unreachable pose (the arm fully stretched).
ACOS_SLACK = 1e-12


@dataclass(frozen=True, slots=True, kw_only=True)
class _Opw:
    """The OPW parameters and the constants derived from them, as plain floats."""

    a1: float
    a2: float
    b: float
    c1: float
    c2: float
    c3: float
    c4: float
    c2_sq: float
    kappa_sq: float
    kappa: float
    psi3: float
    signs: tuple[float, ...]
    offsets: tuple[float, ...]


# Derived constants per geometry and limits per profile, keyed by id() and holding the object so
# that its id stays unique; a handful of profiles per process is the normal case.
CACHE_ENTRIES_MAX = 32
_OPW_CACHE: dict[int, tuple[OpwGeometry, _Opw]] = {}
_LIMITS_CACHE: dict[int, tuple[RobotProfile, tuple[float, ...], tuple[float, ...]]] = {}


def _floats(values: npt.ArrayLike, count: int) -> list[float]:
    """``values`` as a flat list of Python floats (a numpy array takes the fast path)."""
    if isinstance(values, np.ndarray) and values.dtype == np.float64 and values.size == count:
        flat: list[float] = values.reshape(count).tolist()
        return flat
    if isinstance(values, tuple | list) and len(values) == count:
        return [float(v) for v in values]  # a packet's values, a flat tuple of floats
    flat = np.asarray(values, dtype=np.float64).reshape(count).tolist()
    return flat


def _opw(geometry: OpwGeometry) -> _Opw:
    entry = _OPW_CACHE.get(id(geometry))
    if entry is not None and entry[0] is geometry:
        return entry[1]
    kappa_sq = geometry.a2_m**2 + geometry.c3_m**2
    opw = _Opw(
        a1=geometry.a1_m,
        a2=geometry.a2_m,
        b=geometry.b_m,
        c1=geometry.c1_m,
        c2=geometry.c2_m,
        c3=geometry.c3_m,
        c4=geometry.c4_m,
        c2_sq=geometry.c2_m**2,
        kappa_sq=kappa_sq,
        kappa=math.sqrt(kappa_sq),
        psi3=math.atan2(geometry.a2_m, geometry.c3_m),
        signs=tuple(float(s) for s in geometry.sign_corrections),
        offsets=geometry.offsets_rad,
    )
    if len(_OPW_CACHE) >= CACHE_ENTRIES_MAX:
        _OPW_CACHE.clear()
    _OPW_CACHE[id(geometry)] = (geometry, opw)
    return opw


def _limits(profile: RobotProfile) -> tuple[tuple[float, ...], tuple[float, ...]]:
    entry = _LIMITS_CACHE.get(id(profile))
    if entry is not None and entry[0] is profile:
        return entry[1], entry[2]
    low = tuple(profile.position_min_rad.tolist())
    high = tuple(profile.position_max_rad.tolist())
    if len(_LIMITS_CACHE) >= CACHE_ENTRIES_MAX:
        _LIMITS_CACHE.clear()
    _LIMITS_CACHE[id(profile)] = (profile, low, high)
    return low, high


def _zyz(a: float, b: float, c: float) -> tuple[float, ...]:
    """Rz(a) @ Ry(b) @ Rz(c), row-major."""
    ca, sa, cb, sb, cc, sc = (
        math.cos(a),
        math.sin(a),
        math.cos(b),
        math.sin(b),
        math.cos(c),
        math.sin(c),
    )
    return (
        ca * cb * cc - sa * sc,
        -ca * cb * sc - sa * cc,
        ca * sb,
        sa * cb * cc + ca * sc,
        -sa * cb * sc + ca * cc,
        sa * sb,
        -sb * cc,
        sb * sc,
        cb,
    )


def zyz_deg_to_matrix(phi_deg: float, theta_deg: float, psi_deg: float) -> FloatArray:
    """R = Rz(phi) @ Ry(theta) @ Rz(psi), angles in degrees (the Comau convention)."""
    r = _zyz(math.radians(phi_deg), math.radians(theta_deg), math.radians(psi_deg))
    return np.array(r, dtype=np.float64).reshape(3, 3)


def _matrix_to_zyz(r: Sequence[float]) -> tuple[float, float, float]:
    r13, r23, r33 = r[2], r[5], r[8]
    sin_theta = math.hypot(r13, r23)
    theta = math.atan2(sin_theta, r33)
    if sin_theta >= SINGULAR_SIN:
        return math.atan2(r23, r13), theta, math.atan2(r[7], -r[6])
    # Singular: only phi + psi (theta = 0) or phi - psi (theta = 180) is defined; phi := 0.
    if r33 > 0.0:
        return 0.0, theta, math.atan2(r[3] - r[1], r[0] + r[4])
    return 0.0, theta, math.atan2(r[1] + r[3], r[4] - r[0])


def matrix_to_zyz_deg(rotation: npt.ArrayLike) -> tuple[float, float, float]:
    """ZYZ angles (phi, theta, psi) in degrees with theta in [0, 180].

    At the singularities (theta = 0 or 180, where only phi + psi or phi - psi is defined) phi is
    set to 0 and psi carries the whole rotation about z, so the result is deterministic.
    """
    r = _floats(rotation, 9)
    phi, theta, psi = _matrix_to_zyz(r)
    return math.degrees(phi), math.degrees(theta), math.degrees(psi)


def pose_from_cartesian_values(values: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The pose of an ``i`` packet: x, y, z in mm and ZYZ phi, theta, psi in degrees."""
    x_mm, y_mm, z_mm, phi, theta, psi = _floats(values, 6)
    position_m = np.array((x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3), dtype=np.float64)
    return position_m, zyz_deg_to_matrix(phi, theta, psi)


def pose_to_cartesian_values(position_m: npt.ArrayLike, rotation: npt.ArrayLike) -> FloatArray:
    """The inverse of :func:`pose_from_cartesian_values`: (x, y, z mm, phi, theta, psi deg)."""
    x, y, z = _floats(position_m, 3)
    phi, theta, psi = matrix_to_zyz_deg(rotation)
    return np.array((x * 1e3, y * 1e3, z * 1e3, phi, theta, psi), dtype=np.float64)


def forward(q_rad: npt.ArrayLike, geometry: OpwGeometry) -> tuple[FloatArray, FloatArray]:
    """The flange pose for joint values ``q_rad``: (position_m (3,), rotation (3, 3))."""
    k = _opw(geometry)
    q = _floats(q_rad, 6)
    t1, t2, t3, t4, t5, t6 = (s * v + o for s, v, o in zip(k.signs, q, k.offsets, strict=True))
    s1, c1 = math.sin(t1), math.cos(t1)
    t23 = t2 + t3
    s23, c23 = math.sin(t23), math.cos(t23)
    arm_x = k.c2 * math.sin(t2) + k.kappa * math.sin(t23 + k.psi3) + k.a1
    arm_z = k.c2 * math.cos(t2) + k.kappa * math.cos(t23 + k.psi3) + k.c1
    wx, wy = arm_x * c1 - k.b * s1, arm_x * s1 + k.b * c1
    # R_0c = Rz(t1) @ Ry(t23); R = R_0c @ Rz(t4) @ Ry(t5) @ Rz(t6)
    e11, e12, e13, e21, e22, e23, e31, e32, e33 = _zyz(t4, t5, t6)
    u, v, w = c1 * c23, c1 * s23, s1 * c23
    x, y = s1 * s23, -s1
    r = (
        (u * e11 + y * e21 + v * e31, u * e12 + y * e22 + v * e32, u * e13 + y * e23 + v * e33),
        (w * e11 + c1 * e21 + x * e31, w * e12 + c1 * e22 + x * e32, w * e13 + c1 * e23 + x * e33),
        (c23 * e31 - s23 * e11, c23 * e32 - s23 * e12, c23 * e33 - s23 * e13),
    )
    c4 = k.c4
    position = np.array((wx + c4 * r[0][2], wy + c4 * r[1][2], arm_z + c4 * r[2][2]))
    return position, np.array(r, dtype=np.float64)


def _acos(x: float) -> float:
    """acos, or nan when x is outside [-1, 1] by more than rounding."""
    if x > 1.0:
        return 0.0 if x <= 1.0 + ACOS_SLACK else math.nan
    if x < -1.0:
        return math.pi if x >= -1.0 - ACOS_SLACK else math.nan
    return math.acos(x)


def _arms(
    k: _Opw, cx: float, cy: float, cz: float, t1_hint: float
) -> list[tuple[float, float, float]]:
    """The arm angles (theta1, theta2, theta3) for a wrist centre: up to four (none: too far)."""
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
    t1: float, t23: float, r: Sequence[float], t4_hint: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The two wrist solutions (theta4, theta5, theta6) for an arm solution."""
    s1, c1, s23, c23 = math.sin(t1), math.cos(t1), math.sin(t23), math.cos(t23)
    # R_ce = R_0c^T @ R, only the elements that are needed.
    u, v, w = c1 * c23, s1 * c23, -s23
    x, y, z = c1 * s23, s1 * s23, c23
    e13 = u * r[2] + v * r[5] + w * r[8]
    e23 = -s1 * r[2] + c1 * r[5]
    e33 = x * r[2] + y * r[5] + z * r[8]
    sin5 = math.hypot(e13, e23)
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
    k: _Opw, position: Sequence[float], r: Sequence[float], hint: Sequence[float]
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
    k = _opw(geometry)
    p = _floats(position_m, 3)
    r = _floats(rotation, 9)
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
    profile: RobotProfile,
    out: FloatArray | None = None,
) -> FloatArray | None:
    """The solution nearest ``q_current_rad`` inside the profile's limits, or None.

    Each joint takes the equivalent (q + 2 pi n) nearest its current value that is inside its
    limits, so joint 6 (+-2700 deg) never unwinds and joint 4 (+-210 deg) uses its full stroke.
    "Nearest" is the Euclidean distance in joint space. ``out``, if given, is filled and returned
    (no allocation). Never raises for a finite pose; None means unreachable within the limits.
    """
    return _nearest(
        _floats(position_m, 3), _floats(rotation, 9), _floats(q_current_rad, 6), profile, out
    )


def inverse_nearest_values(
    values: npt.ArrayLike,
    q_current_rad: npt.ArrayLike,
    profile: RobotProfile,
    out: FloatArray | None = None,
) -> FloatArray | None:
    """:func:`inverse_nearest` of an ``i`` packet's values (x, y, z mm; ZYZ degrees).

    The same result as ``inverse_nearest(*pose_from_cartesian_values(values), ...)`` without the
    intermediate arrays: the form for the control loop.
    """
    x_mm, y_mm, z_mm, phi, theta, psi = _floats(values, 6)
    rotation = _zyz(math.radians(phi), math.radians(theta), math.radians(psi))
    position = [x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3]
    return _nearest(position, rotation, _floats(q_current_rad, 6), profile, out)


def _nearest(
    p: Sequence[float],
    r: Sequence[float],
    cur: Sequence[float],
    profile: RobotProfile,
    out: FloatArray | None,
) -> FloatArray | None:
    k = _opw(profile.geometry)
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
    for t1, t2, t3 in _arms(k, cx, cy, cz, t1_hint):
        # The arm joints first, the elbow (the most often out of its limits) before the others:
        # a wrist is only solved for an arm inside its limits. nan compares false: out.
        q3 = _fit((t3 - offsets[2]) * signs[2], c3, low[2], high[2])
        if q3 != q3:
            continue
        q2 = _fit((t2 - offsets[1]) * signs[1], c2, low[1], high[1])
        q1 = _fit((t1 - offsets[0]) * signs[0], c1, low[0], high[0])
        d1, d2, d3 = q1 - c1, q2 - c2, q3 - c3
        arm_cost = d1 * d1 + d2 * d2 + d3 * d3
        if not arm_cost < best_cost:
            continue
        for t4, t5, t6 in _wrists(t1, t2 + t3, r, t4_hint):
            q4 = _fit((t4 - offsets[3]) * signs[3], c4, low[3], high[3])
            q5 = _fit((t5 - offsets[4]) * signs[4], c5, low[4], high[4])
            q6 = _fit((t6 - offsets[5]) * signs[5], c6, low[5], high[5])
            d4, d5, d6 = q4 - c4, q5 - c5, q6 - c6
            cost = arm_cost + d4 * d4 + d5 * d5 + d6 * d6
            if cost < best_cost:
                best, best_cost = (q1, q2, q3, q4, q5, q6), cost
    if best is None:
        return None
    if out is None:
        return np.array(best, dtype=np.float64)
    out[0], out[1], out[2], out[3], out[4], out[5] = best
    return out
