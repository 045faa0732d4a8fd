"""Rotations and poses: Comau ZYZ Euler angles (``R = Rz(phi) @ Ry(theta) @ Rz(psi)``, degrees) and
the pose of an ``i`` packet (x, y, z in mm, then ZYZ angles), written in scalar ``math`` for the hot
path (numpy's per-call overhead on 3- and 6-element arrays costs more than the arithmetic)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from protocol.layouts import ORIENTATION_DEG, POSITION_MM

FloatArray = npt.NDArray[np.float64]

# Below this sin(theta) (ZYZ) or sin(theta5) (wrist) the two outer rotations share one axis and only
# their sum (or difference) is defined. 1e-8 balances the two errors: the general formula loses
# ~1e-16/sin of precision, the singular one neglects a rotation of sin; both stay below 1e-8 rad.
SINGULAR_SIN = 1e-8


def floats(values: npt.ArrayLike, count: int) -> list[float]:
    """``values`` as a flat list of Python floats (a numpy array takes the fast path)."""
    if isinstance(values, np.ndarray) and values.dtype == np.float64 and values.size == count:
        flat: list[float] = values.reshape(count).tolist()
        return flat
    if isinstance(values, tuple | list) and len(values) == count:
        return [float(v) for v in values]  # a packet's values, a flat tuple of floats
    flat = np.asarray(values, dtype=np.float64).reshape(count).tolist()
    return flat


def zyz(a: float, b: float, c: float) -> tuple[float, ...]:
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
    r = zyz(math.radians(phi_deg), math.radians(theta_deg), math.radians(psi_deg))
    return np.array(r, dtype=np.float64).reshape(3, 3)


def _matrix_tozyz(r: Sequence[float]) -> tuple[float, float, float]:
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
    r = floats(rotation, 9)
    phi, theta, psi = _matrix_tozyz(r)
    return math.degrees(phi), math.degrees(theta), math.degrees(psi)


def pose_from_cartesian_values(values: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The pose of an ``i`` packet (``protocol.layouts``): x, y, z in mm and ZYZ phi, theta, psi in
    degrees."""
    pose = floats(values, 6)
    x_mm, y_mm, z_mm = pose[POSITION_MM]
    phi, theta, psi = pose[ORIENTATION_DEG]
    position_m = np.array((x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3), dtype=np.float64)
    return position_m, zyz_deg_to_matrix(phi, theta, psi)


def pose_to_cartesian_values(position_m: npt.ArrayLike, rotation: npt.ArrayLike) -> FloatArray:
    """The inverse of :func:`pose_from_cartesian_values`: (x, y, z mm, phi, theta, psi deg)."""
    x, y, z = floats(position_m, 3)
    phi, theta, psi = matrix_to_zyz_deg(rotation)
    return np.array((x * 1e3, y * 1e3, z * 1e3, phi, theta, psi), dtype=np.float64)
