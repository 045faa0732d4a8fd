"""The ortho-parallel (OPW) geometry of an arm with a spherical wrist, as a robot profile gives it,
and the constants the kinematics derive from it (cached per geometry object)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, field_validator

Six = Annotated[tuple[float, float, float, float, float, float], Field()]


class OpwGeometry(BaseModel):
    """Parameters of an ortho-parallel arm with a spherical wrist (Brandstötter et al., 2014).

    ``a1``: axis 1 to axis 2 offset; ``a2``: elbow offset; ``b``: lateral offset; ``c1``: axis 2
    height; ``c2``: upper arm; ``c3``: axis 3 to the wrist centre; ``c4``: wrist centre to flange.
    ``offsets_deg`` and ``sign_corrections`` map the robot's joint values to the OPW angles:
    ``theta_opw = sign * q + offset`` (so ``q = (theta_opw - offset) * sign``).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    a1_m: float
    a2_m: float
    b_m: float
    c1_m: float
    c2_m: Annotated[float, Field(gt=0.0)]
    c3_m: Annotated[float, Field(gt=0.0)]
    c4_m: Annotated[float, Field(ge=0.0)]
    offsets_deg: Six = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    sign_corrections: tuple[int, int, int, int, int, int] = (1, 1, 1, 1, 1, 1)

    @field_validator("sign_corrections")
    @classmethod
    def _signs_are_unit(cls, value: tuple[int, ...]) -> tuple[int, ...]:
        if any(sign not in (-1, 1) for sign in value):
            raise ValueError(f"every sign correction must be -1 or +1, got {list(value)}")
        return value

    @property
    def offsets_rad(self) -> tuple[float, ...]:
        return tuple(math.radians(v) for v in self.offsets_deg)


@dataclass(frozen=True, slots=True, kw_only=True)
class OpwConstants:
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


# Derived constants per geometry, keyed by id() and holding the object so that its id stays unique;
# a handful of profiles per process is the normal case.
CACHE_ENTRIES_MAX = 32
_OPW_CACHE: dict[int, tuple[OpwGeometry, OpwConstants]] = {}


def opw_constants(geometry: OpwGeometry) -> OpwConstants:
    """The derived constants of ``geometry``, computed once per geometry object."""
    entry = _OPW_CACHE.get(id(geometry))
    if entry is not None and entry[0] is geometry:
        return entry[1]
    kappa_sq = geometry.a2_m**2 + geometry.c3_m**2
    opw = OpwConstants(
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
