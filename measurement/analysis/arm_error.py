"""How the robot follows the operator (SPEC 4's arm error), by the robot's own kinematics.

- **Reach error**: the angle between the robot's forearm axis (joint 4's) and the operator's
  reach `v = hand - neck`;
- **hand error**: the angle between the flange's z and the operator's hand `h = fingertip - wrist`;
- with `mirror` (the robot as the operator's mirror image), `v` and `h` with Y negated.

Both are in degrees, one per row of joint values (radians, as sent or as measured) with the
operator's `v` and `h` of the same row, robot-aligned (NaN rows where the frame had none: they
count for neither). The axes come from the OPW form of the Comau's description
(`comau_description`), row by row in numpy. Of the values sent the error measures the mapping; of
the measured joints, at the delay that best aligns them with the operator, the robot as the
operator sees it. Inside the singular bands it can reach twice the band; elsewhere the
mapping's is 0 up to the joint limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from comau_description.kinematics.geometry import OpwConstants, opw_constants
from comau_description.profile import RobotProfile, load_profile
from measurement.errors import InputError

__all__ = [
    "JUMP_DEG",
    "MIRROR",
    "ArmFigures",
    "ErrorFigures",
    "angle_deg",
    "arm_axes",
    "arm_figures",
    "hand_error_deg",
    "out_of_limits",
    "reach_error_deg",
    "wrist_bend_deg",
    "wrist_jumps",
]

FloatArray = npt.NDArray[np.float64]

JUMP_DEG = 45.0
"""A change of joint 4 or 5 beyond this in one frame (33 ms at 30 Hz: 1350°/s, three times joint
4's top speed) is a jump no robot follows."""
MIRROR = np.array([1.0, -1.0, 1.0])
"""The reflection through the robot's XZ plane, applied to `v` and `h` with `--mirror`."""


def _constants(profile: RobotProfile | None) -> OpwConstants:
    return opw_constants((profile or load_profile()).geometry)


def _rows(values: npt.ArrayLike, width: int = 6) -> FloatArray:
    q = np.asarray(values, dtype=np.float64)
    if q.ndim == 1:
        q = q.reshape(1, -1)
    if q.ndim != 2 or q.shape[1] < width:
        raise InputError(f"joint values (n, {width}) expected, got shape {q.shape}")
    return q


def _vectors(v: npt.ArrayLike, n: int, what: str) -> FloatArray:
    vectors = np.asarray(v, dtype=np.float64).reshape(-1, 3)
    if vectors.shape[0] != n:
        raise InputError(f"{what}: one row per joint row expected, got {vectors.shape[0]} for {n}")
    return vectors


def arm_axes(
    values: npt.ArrayLike, profile: RobotProfile | None = None
) -> tuple[FloatArray, FloatArray]:
    """(forearm axis, flange z) per row, unit, base frame (`fk.arm_axes` row by row)."""
    q = _rows(values)
    k = _constants(profile)
    signs, offsets = np.asarray(k.signs), np.asarray(k.offsets)
    t = q[:, :6] * signs + offsets
    t1, t23, t4, t5 = t[:, 0], t[:, 1] + t[:, 2], t[:, 3], t[:, 4]
    c1, s1, c23, s23 = np.cos(t1), np.sin(t1), np.cos(t23), np.sin(t23)
    forearm = np.stack((c1 * s23, s1 * s23, c23), axis=1)
    s5 = np.sin(t5)
    e13, e23, e33 = np.cos(t4) * s5, np.sin(t4) * s5, np.cos(t5)
    flange = np.stack(
        (
            c1 * c23 * e13 - s1 * e23 + c1 * s23 * e33,
            s1 * c23 * e13 + c1 * e23 + s1 * s23 * e33,
            -s23 * e13 + c23 * e33,
        ),
        axis=1,
    )
    return forearm, flange


def angle_deg(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """The angle between the rows of `a` and `b` (any lengths), degrees; NaN where either is
    NaN or zero."""
    p = np.asarray(a, dtype=np.float64).reshape(-1, 3)
    r = np.asarray(b, dtype=np.float64).reshape(-1, 3)
    cross = np.linalg.norm(np.cross(p, r), axis=1)
    dot = np.sum(p * r, axis=1)
    with np.errstate(invalid="ignore"):
        angle: FloatArray = np.degrees(np.arctan2(cross, dot))
    zero = (np.linalg.norm(p, axis=1) == 0.0) | (np.linalg.norm(r, axis=1) == 0.0)
    angle[zero] = np.nan
    return angle


FOREARM, FLANGE = 0, 1
"""The robot's axes in `arm_axes`'s pair."""


def _against_axis(
    values: npt.ArrayLike,
    operator: npt.ArrayLike,
    name: str,
    axis: int,
    *,
    mirror: bool,
    profile: RobotProfile | None,
) -> FloatArray:
    """The angle per row between one of the robot's axes (`FOREARM`, `FLANGE`) and the
    operator's vector `name` of the same row (degrees; NaN where the row has none)."""
    q = _rows(values)
    vectors = _vectors(operator, q.shape[0], name)
    robot_axis = arm_axes(q, profile)[axis]
    return angle_deg(robot_axis, vectors * MIRROR if mirror else vectors)


def reach_error_deg(
    values: npt.ArrayLike,
    reach: npt.ArrayLike,
    *,
    mirror: bool = False,
    profile: RobotProfile | None = None,
) -> FloatArray:
    """The reach error per row (degrees; NaN where the row has no reach)."""
    return _against_axis(values, reach, "reach", FOREARM, mirror=mirror, profile=profile)


def hand_error_deg(
    values: npt.ArrayLike,
    hand: npt.ArrayLike,
    *,
    mirror: bool = False,
    profile: RobotProfile | None = None,
) -> FloatArray:
    """The hand error per row (degrees; NaN where the row has no hand)."""
    return _against_axis(values, hand, "hand", FLANGE, mirror=mirror, profile=profile)


def wrist_bend_deg(
    values: npt.ArrayLike,
    hand: npt.ArrayLike,
    *,
    mirror: bool = False,
    profile: RobotProfile | None = None,
) -> FloatArray:
    """The angle between the operator's hand and the robot's forearm axis per row (degrees; NaN
    where the row has no hand): the bend the wrist must make, singular near 0."""
    return _against_axis(values, hand, "hand", FOREARM, mirror=mirror, profile=profile)


def wrist_jumps(
    values: npt.ArrayLike,
    hand: npt.ArrayLike,
    *,
    band_deg: float,
    mirror: bool = False,
    profile: RobotProfile | None = None,
) -> int:
    """Rows (after the first) where joint 4 or 5 changed by more than `JUMP_DEG` from the row
    before while the hand is more than twice the wrist band from the robot's forearm (a change
    near the straight wrist is a branch change where it costs least, not a jump)."""
    q = _rows(values)
    if q.shape[0] < 2:
        return 0
    bend = wrist_bend_deg(q, hand, mirror=mirror, profile=profile)
    step = np.degrees(np.abs(np.diff(q[:, 3:5], axis=0))).max(axis=1)
    far = bend[1:] > 2.0 * band_deg  # NaN compares false: no hand, no jump
    return int(np.count_nonzero((step > JUMP_DEG) & far))


def out_of_limits(values: npt.ArrayLike, profile: RobotProfile | None = None) -> int:
    """Rows with a joint outside the robot's position limits (the client would clamp them)."""
    q = _rows(values)
    robot = profile or load_profile()
    outside = (q[:, :6] < robot.position_min_rad - 1e-12) | (
        q[:, :6] > robot.position_max_rad + 1e-12
    )
    return int(np.count_nonzero(outside.any(axis=1)))


@dataclass(frozen=True, slots=True, kw_only=True)
class ErrorFigures:
    """One error's figures over the rows that have it (degrees)."""

    rows: int
    p50_deg: float
    p95_deg: float
    max_deg: float
    rms_deg: float

    @classmethod
    def of(cls, errors_deg: npt.ArrayLike) -> ErrorFigures | None:
        """The figures of the finite errors (None when there is none)."""
        error = np.asarray(errors_deg, dtype=np.float64).ravel()
        error = error[np.isfinite(error)]
        if error.size == 0:
            return None
        return cls(
            rows=int(error.size),
            p50_deg=float(np.percentile(error, 50.0)),
            p95_deg=float(np.percentile(error, 95.0)),
            max_deg=float(error.max()),
            rms_deg=float(np.sqrt(np.mean(error**2))),
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "rows": self.rows,
            "p50": self.p50_deg,
            "p95": self.p95_deg,
            "max": self.max_deg,
            "rms": self.rms_deg,
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class ArmFigures:
    """A stream of joint values against the operator: the arm error (reach and hand), the wrist
    jumps (count and per minute of the stream) and the rows outside the joint limits."""

    frames: int
    duration_s: float
    band_deg: float
    mirror: bool
    jumps: int
    out_of_limits: int
    reach: ErrorFigures | None
    hand: ErrorFigures | None

    @property
    def jumps_per_min(self) -> float:
        return 60.0 * self.jumps / self.duration_s if self.duration_s > 0.0 else 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "frames": self.frames,
            "duration_s": self.duration_s,
            "band_deg": self.band_deg,
            "mirror": self.mirror,
            "jumps": self.jumps,
            "jumps_per_min": self.jumps_per_min,
            "out_of_limits": self.out_of_limits,
            "reach_error_deg": None if self.reach is None else self.reach.as_dict(),
            "hand_error_deg": None if self.hand is None else self.hand.as_dict(),
        }


def arm_figures(
    values: npt.ArrayLike,
    reach: npt.ArrayLike,
    hand: npt.ArrayLike,
    *,
    duration_s: float,
    band_deg: float,
    mirror: bool = False,
    profile: RobotProfile | None = None,
) -> ArmFigures:
    """`ArmFigures` of joint values (one row per frame) and the operator's `v` and `h` of the
    same rows (robot-aligned, NaN rows where the frame had none)."""
    q = _rows(values)
    robot = profile or load_profile()
    return ArmFigures(
        frames=int(q.shape[0]),
        duration_s=duration_s,
        band_deg=band_deg,
        mirror=mirror,
        jumps=wrist_jumps(q, hand, band_deg=band_deg, mirror=mirror, profile=robot),
        out_of_limits=out_of_limits(q, robot),
        reach=ErrorFigures.of(reach_error_deg(q, reach, mirror=mirror, profile=robot)),
        hand=ErrorFigures.of(hand_error_deg(q, hand, mirror=mirror, profile=robot)),
    )
