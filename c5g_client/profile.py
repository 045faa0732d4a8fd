"""The robot profile: a data file that says everything the client needs to know about one arm.

A profile is a JSON file beside its URDF (``c5g_client/robots/smart5_six.json`` is bundled):
joint names, position limits, maximum speeds and accelerations (degrees, as the manufacturer's
tables give them), the jerk choice, the home pose and the ortho-parallel (OPW) geometry of the arm.
Another Comau model is another profile file and URDF, not new code (thesis 4.2.4.1).

Loading validates everything at once and raises :class:`~c5g_client.errors.ProfileError` naming
the file and the field: six values everywhere, ``min < max``, positive speeds and accelerations,
the home pose inside the limits, the URDF present and its joint names and limits equal to the
profile's.

The model is frozen; the derived radian arrays are read-only numpy float64 ``(6,)`` arrays.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import numpy.typing as npt
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from c5g_client.errors import ProfileError

__all__ = ["BUNDLED_PROFILE", "JOINT_COUNT", "OpwGeometry", "RobotProfile", "load_profile"]

JOINT_COUNT = 6
BUNDLED_PROFILE = Path(__file__).resolve().parent / "robots" / "smart5_six.json"
# The URDF stores limits in radians with 9 decimals; the profile in degrees. Anything closer than
# this is the same limit written twice.
URDF_LIMIT_TOLERANCE_RAD = 1e-6

FloatArray = npt.NDArray[np.float64]
Six = Annotated[tuple[float, float, float, float, float, float], Field()]


def _readonly(values: Any) -> FloatArray:
    array = np.array(values, dtype=np.float64)
    array.setflags(write=False)
    return array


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


class RobotProfile(BaseModel):
    """One robot arm: limits, speeds, jerk choice, home pose, geometry and URDF."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    urdf: Path
    flange_link: str = "flange"
    joint_names: tuple[str, str, str, str, str, str]
    position_min_deg: Six
    position_max_deg: Six
    max_velocity_deg_s: Six
    max_acceleration_deg_s2: Six
    jerk_factor_per_s: Annotated[float, Field(gt=0.0, allow_inf_nan=False)] | None = None
    max_jerk_deg_s3: Six | None = None
    home_deg: Six
    geometry: OpwGeometry
    jerk_note: str = ""
    home_note: str = ""
    sources: str = ""

    _position_min_rad: FloatArray = PrivateAttr()
    _position_max_rad: FloatArray = PrivateAttr()
    _max_velocity_rad_s: FloatArray = PrivateAttr()
    _max_acceleration_rad_s2: FloatArray = PrivateAttr()
    _max_jerk_rad_s3: FloatArray = PrivateAttr()
    _home_rad: FloatArray = PrivateAttr()

    @field_validator("urdf")
    @classmethod
    def _urdf_relative_to_profile(cls, value: Path, info: ValidationInfo) -> Path:
        base = (info.context or {}).get("profile_dir")
        if not value.is_absolute():
            value = (Path(base) if base is not None else Path.cwd()) / value
        value = value.resolve()
        if not value.is_file():
            raise ValueError(f"URDF file {value} does not exist")
        return value

    @field_validator("position_min_deg", "position_max_deg", "home_deg")
    @classmethod
    def _finite(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        if not all(math.isfinite(v) for v in value):
            raise ValueError(f"every value must be finite, got {list(value)}")
        return value

    @field_validator("max_velocity_deg_s", "max_acceleration_deg_s2", "max_jerk_deg_s3")
    @classmethod
    def _positive(cls, value: tuple[float, ...] | None) -> tuple[float, ...] | None:
        if value is not None and not all(v > 0.0 for v in value):
            raise ValueError(f"every value must be positive, got {list(value)}")
        return value

    @model_validator(mode="after")
    def _consistent(self) -> RobotProfile:
        limits = zip(self.position_min_deg, self.position_max_deg, strict=True)
        for axis, (lo, hi) in enumerate(limits):
            if not lo < hi:
                raise ValueError(
                    f"position_min_deg[{axis}] = {lo} is not below position_max_deg[{axis}] = {hi}"
                )
        for axis, value in enumerate(self.home_deg):
            if not self.position_min_deg[axis] <= value <= self.position_max_deg[axis]:
                raise ValueError(
                    f"home_deg[{axis}] = {value} is outside [{self.position_min_deg[axis]}, "
                    f"{self.position_max_deg[axis]}]"
                )
        if self.jerk_factor_per_s is not None and self.max_jerk_deg_s3 is not None:
            raise ValueError("give either jerk_factor_per_s or max_jerk_deg_s3, not both")
        if len(set(self.joint_names)) != JOINT_COUNT:
            raise ValueError(f"joint_names must be six different names, got {self.joint_names}")
        _check_urdf(self)
        return self

    def model_post_init(self, context: Any, /) -> None:
        self._position_min_rad = _readonly(np.radians(self.position_min_deg))
        self._position_max_rad = _readonly(np.radians(self.position_max_deg))
        self._max_velocity_rad_s = _readonly(np.radians(self.max_velocity_deg_s))
        acceleration = np.radians(self.max_acceleration_deg_s2)
        self._max_acceleration_rad_s2 = _readonly(acceleration)
        if self.max_jerk_deg_s3 is not None:
            jerk = np.radians(self.max_jerk_deg_s3)
        elif self.jerk_factor_per_s is not None:
            jerk = acceleration * self.jerk_factor_per_s
        else:
            jerk = np.full(JOINT_COUNT, np.inf)
        self._max_jerk_rad_s3 = _readonly(jerk)
        self._home_rad = _readonly(np.radians(self.home_deg))

    @property
    def urdf_path(self) -> Path:
        """The URDF, absolute."""
        return self.urdf

    @property
    def position_min_rad(self) -> FloatArray:
        return self._position_min_rad

    @property
    def position_max_rad(self) -> FloatArray:
        return self._position_max_rad

    @property
    def max_velocity_rad_s(self) -> FloatArray:
        return self._max_velocity_rad_s

    @property
    def max_acceleration_rad_s2(self) -> FloatArray:
        return self._max_acceleration_rad_s2

    @property
    def max_jerk_rad_s3(self) -> FloatArray:
        """Per-axis jerk limit; ``inf`` means acceleration-limited profiles."""
        return self._max_jerk_rad_s3

    @property
    def home_rad(self) -> FloatArray:
        """The home pose the robot starts in (the calibration pose for the Smart5 SiX)."""
        return self._home_rad

    def with_jerk_factor(self, jerk_factor_per_s: float | None) -> RobotProfile:
        """The same profile with jerk = factor x acceleration per second (None: infinite jerk)."""
        data = self.model_dump()
        data["jerk_factor_per_s"] = jerk_factor_per_s
        data["max_jerk_deg_s3"] = None
        return _validate(data, context=None, source=self.urdf.parent)


def _check_urdf(profile: RobotProfile) -> None:
    """The URDF must have the profile's revolute joints, with the profile's limits."""
    try:
        root = ET.parse(profile.urdf).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ValueError(f"urdf: {profile.urdf} cannot be parsed: {exc}") from exc
    joints = {j.get("name"): j for j in root.iter("joint")}
    if profile.flange_link not in {link.get("name") for link in root.iter("link")}:
        raise ValueError(f"flange_link: {profile.urdf} has no link {profile.flange_link!r}")
    for axis, name in enumerate(profile.joint_names):
        joint = joints.get(name)
        if joint is None or joint.get("type") != "revolute":
            raise ValueError(f"joint_names[{axis}]: {profile.urdf} has no revolute joint {name!r}")
        limit = joint.find("limit")
        if limit is None:
            raise ValueError(
                f"joint_names[{axis}]: joint {name!r} in {profile.urdf} has no <limit>"
            )
        checks = (
            ("lower", "position_min_deg", profile.position_min_deg[axis]),
            ("upper", "position_max_deg", profile.position_max_deg[axis]),
            ("velocity", "max_velocity_deg_s", profile.max_velocity_deg_s[axis]),
        )
        for attribute, field, value_deg in checks:
            text = limit.get(attribute)
            try:
                urdf_value = float(text) if text is not None else math.nan
            except ValueError:
                urdf_value = math.nan
            if not abs(urdf_value - math.radians(value_deg)) <= URDF_LIMIT_TOLERANCE_RAD:
                raise ValueError(
                    f"{field}[{axis}] = {value_deg} deg disagrees with the URDF {profile.urdf}: "
                    f"joint {name!r} {attribute} = {text} rad"
                )


def _validate(data: Any, *, context: Path | None, source: Path) -> RobotProfile:
    try:
        return RobotProfile.model_validate(data, context={"profile_dir": source})
    except ValidationError as exc:
        where = context if context is not None else "robot profile"
        problems = "; ".join(
            f"{'.'.join(str(part) for part in error['loc']) or 'profile'}: {error['msg']}"
            for error in exc.errors()
        )
        raise ProfileError(f"{where}: {problems}") from exc


def load_profile(path: str | Path | None = None) -> RobotProfile:
    """Load and validate a robot profile (None: the bundled Comau Smart5 SiX).

    Raises :class:`ProfileError` naming the file and the field when anything is wrong.
    """
    file = Path(path) if path is not None else BUNDLED_PROFILE
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ProfileError(f"{file}: cannot read the robot profile: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise ProfileError(f"{file}: not valid JSON: {exc}") from exc
    return _validate(data, context=file, source=file.resolve().parent)
