"""What the six values of each mode mean (SPEC section 2): defined once, read by both ends.

A sender writes its values in this order and these units, a receiver reads them by the same
names; neither states the layout again. ``VALUE_LAYOUTS`` names every mode's values, with units,
for messages and files.

- ``j`` (``Mode.JOINTS``, Comau): joint angles 1..6 in radians, joint ``k`` at index ``k - 1``
  (``JOINT_VALUE_NAMES``).
- ``i`` (``Mode.CARTESIAN``, Comau): the flange pose in the robot base frame, ``x, y, z`` in
  millimetres, then the ZYZ Euler angles ``phi, theta, psi`` in degrees,
  R = Rz(phi) · Ry(theta) · Rz(psi) (``X_MM`` … ``PSI_DEG``, ``POSITION_MM``, ``ORIENTATION_DEG``).
- ``a`` (``Mode.ARM_ANGLES``, NAO): both arms' angles in radians in NAO's joint conventions, the
  left arm first (``ARM_VALUE_NAMES``, ``LEFT_ARM``, ``RIGHT_ARM``).
- ``w`` (``Mode.WALKING``, NAO): ``[vx m/s, vy m/s, omega rad/s, posture, 0, 0]`` in NAO's own
  frame (x forward, y to its left, omega counter-clockwise seen from above: turning left),
  posture 0 crouched, 1 standing (``WalkCommand``: ``to_values``/``from_values``). Speeds beyond
  ``MAX_WALK_SPEED_M_S``/``MAX_TURN_RATE_RAD_S`` are not a command NAO can obey.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from protocol.errors import InvalidValuesError
from protocol.packet import VALUE_COUNT, Mode

# -- j: joint angles ----------------------------------------------------------------------------
JOINT_VALUE_NAMES: tuple[str, ...] = tuple(f"joint_{k}" for k in range(1, VALUE_COUNT + 1))
"""The six values of a ``j`` packet, in order (radians): the robot's joints 1..6."""

# -- i: the flange pose -------------------------------------------------------------------------
X_MM, Y_MM, Z_MM, PHI_DEG, THETA_DEG, PSI_DEG = range(VALUE_COUNT)
"""Indices of an ``i`` packet's values."""
POSITION_MM = slice(X_MM, Z_MM + 1)
"""x, y, z of the flange in the robot base frame, millimetres."""
ORIENTATION_DEG = slice(PHI_DEG, PSI_DEG + 1)
"""phi, theta, psi, ZYZ Euler angles in degrees."""
CARTESIAN_VALUE_NAMES: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi")

# -- a: NAO's arm angles ------------------------------------------------------------------------
ARM_VALUE_NAMES: tuple[str, ...] = (
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowRoll",
    "RShoulderPitch",
    "RShoulderRoll",
    "RElbowRoll",
)
"""The six values of an ``a`` packet, in order (radians): NAO's joint names, as in its URDF."""
LEFT_ARM = slice(0, 3)
"""LShoulderPitch, LShoulderRoll, LElbowRoll."""
RIGHT_ARM = slice(3, 6)
"""RShoulderPitch, RShoulderRoll, RElbowRoll."""

# -- w: NAO's walk and posture ------------------------------------------------------------------
VX_M_S, VY_M_S, OMEGA_RAD_S, POSTURE = range(4)
"""Indices of a ``w`` packet's values; the last two values are unused and 0."""
CROUCHED, STANDING = 0.0, 1.0
"""The posture value."""
MAX_WALK_SPEED_M_S = 0.5
"""Beyond NAO's walk by a wide margin (it tops out near 0.1 m/s): a larger speed is an error."""
MAX_TURN_RATE_RAD_S = 2.0
"""Likewise for turning (NAO turns at up to about 1 rad/s)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class WalkCommand:
    """What one ``w`` packet says: NAO's posture and walking velocity.

    Validated on construction (``InvalidValuesError``): finite speeds within
    ``MAX_WALK_SPEED_M_S`` and ``MAX_TURN_RATE_RAD_S``.
    """

    standing: bool = False
    vx_m_s: float = 0.0
    vy_m_s: float = 0.0
    omega_rad_s: float = 0.0

    def __post_init__(self) -> None:
        for name, limit in (
            ("vx_m_s", MAX_WALK_SPEED_M_S),
            ("vy_m_s", MAX_WALK_SPEED_M_S),
            ("omega_rad_s", MAX_TURN_RATE_RAD_S),
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and abs(value) <= limit):
                raise InvalidValuesError(f"w {name} {value!r} is beyond ±{limit:g}")

    def to_values(self) -> tuple[float, float, float, float, float, float]:
        """The six values of its ``w`` packet."""
        posture = STANDING if self.standing else CROUCHED
        return (self.vx_m_s, self.vy_m_s, self.omega_rad_s, posture, 0.0, 0.0)

    @classmethod
    def from_values(cls, values: Sequence[float]) -> WalkCommand:
        """The command of a ``w`` packet's six values; ``InvalidValuesError`` for a posture
        other than 0 or 1, an unused value other than 0, or a speed beyond the limits."""
        vx, vy, omega, posture, unused_a, unused_b = values
        if posture != CROUCHED and posture != STANDING:
            raise InvalidValuesError(f"w posture {posture!r} is neither 0 nor 1")
        if unused_a != 0.0 or unused_b != 0.0:
            raise InvalidValuesError(f"w values 4 and 5 must be 0, got {unused_a!r}, {unused_b!r}")
        return cls(standing=posture == STANDING, vx_m_s=vx, vy_m_s=vy, omega_rad_s=omega)


WALK_VALUE_NAMES: tuple[str, ...] = ("vx", "vy", "omega", "posture", "unused_4", "unused_5")


@dataclass(frozen=True, slots=True, kw_only=True)
class ValueLayout:
    """The names and units of one mode's six values."""

    names: tuple[str, ...]
    units: tuple[str, ...]

    def __post_init__(self) -> None:
        if len(self.names) != VALUE_COUNT or len(self.units) != VALUE_COUNT:
            raise ValueError(f"a layout names {VALUE_COUNT} values and their units")


VALUE_LAYOUTS: Mapping[Mode, ValueLayout] = {
    Mode.JOINTS: ValueLayout(names=JOINT_VALUE_NAMES, units=("rad",) * VALUE_COUNT),
    Mode.CARTESIAN: ValueLayout(
        names=CARTESIAN_VALUE_NAMES, units=("mm", "mm", "mm", "deg", "deg", "deg")
    ),
    Mode.ARM_ANGLES: ValueLayout(names=ARM_VALUE_NAMES, units=("rad",) * VALUE_COUNT),
    Mode.WALKING: ValueLayout(
        names=WALK_VALUE_NAMES, units=("m/s", "m/s", "rad/s", "0|1", "0", "0")
    ),
}
"""Every mode's layout: a mode added to ``Mode`` without one fails the protocol's tests."""
