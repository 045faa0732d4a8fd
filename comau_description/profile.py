"""The robot profile: a data file that says everything the client needs to know about one arm.

A profile is a JSON file beside its URDF (``comau_description/robots/smart5_six.json`` is bundled):
joint names, position limits, maximum speeds and accelerations (degrees, as the manufacturer's
tables give them), the jerk choice, the home pose and the ortho-parallel (OPW) geometry of the arm.
Another Comau model is another profile file and URDF, not new code (thesis 4.2.4.1).

Loading validates everything at once and raises `comau_description.errors.ProfileError` naming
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

from comau_description.errors import ProfileError
from comau_description.kinematics.fk import forward
from comau_description.kinematics.geometry import OpwGeometry, Six

__all__ = ["BUNDLED_PROFILE", "JOINT_COUNT", "OpwGeometry", "RobotProfile", "load_profile"]

JOINT_COUNT = 6
BUNDLED_PROFILE = Path(__file__).resolve().parent / "robots" / "smart5_six.json"
# The URDF stores limits in radians with 9 decimals; the profile in degrees. Anything closer than
# this is the same limit written twice.
URDF_LIMIT_TOLERANCE_RAD = 1e-6
# The OPW geometry and the URDF's chain must put the flange at the same pose to this (m, rad):
# both are written from the same dimensions, so anything more is a different robot.
GEOMETRY_TOLERANCE = 1e-6
# Joint vectors (degrees) at which geometry and URDF are compared: the zero and calibration poses
# of ROBOT.md and two generic ones that move every axis (a sign error shows in them).
GEOMETRY_CHECK_POSES_DEG = (
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (0.0, 0.0, -90.0, 0.0, 90.0, 0.0),
    (10.0, 20.0, -30.0, 40.0, 50.0, 60.0),
    (-35.0, -15.0, -120.0, -70.0, -25.0, 200.0),
)

FloatArray = npt.NDArray[np.float64]


def _readonly(values: Any) -> FloatArray:
    array = np.array(values, dtype=np.float64)
    array.setflags(write=False)
    return array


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
        root = _check_urdf(self)
        _check_geometry(self, root)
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


def _check_urdf(profile: RobotProfile) -> ET.Element:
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
    return root


def _vector(text: str | None, default: str) -> FloatArray:
    return np.array([float(v) for v in (text or default).split()], dtype=np.float64)


def _rotation(axis: FloatArray, angle: float) -> FloatArray:
    """Rodrigues' rotation about a unit axis."""
    x, y, z = axis / np.linalg.norm(axis)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    result: FloatArray = np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)
    return result


def _rpy(rpy: FloatArray) -> FloatArray:
    roll, pitch, yaw = rpy
    ez, ey, ex = np.array([0.0, 0, 1]), np.array([0.0, 1, 0]), np.array([1.0, 0, 0])
    result: FloatArray = _rotation(ez, yaw) @ _rotation(ey, pitch) @ _rotation(ex, roll)
    return result


def _urdf_flange_pose(
    root: ET.Element, profile: RobotProfile, q_rad: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The flange pose in the URDF's root frame, by walking the joint chain (no pybullet)."""
    by_child: dict[str | None, ET.Element] = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        if child is not None:
            by_child[child.get("link")] = joint
    angles = dict(zip(profile.joint_names, q_rad.tolist(), strict=True))
    chain: list[ET.Element] = []
    link: str | None = profile.flange_link
    while link in by_child and len(chain) <= len(by_child):
        joint = by_child[link]
        chain.append(joint)
        parent = joint.find("parent")
        link = parent.get("link") if parent is not None else None
    position = np.zeros(3)
    rotation = np.eye(3)
    for joint in reversed(chain):
        origin = joint.find("origin")
        xyz = _vector(origin.get("xyz") if origin is not None else None, "0 0 0")
        rpy = _vector(origin.get("rpy") if origin is not None else None, "0 0 0")
        position = position + rotation @ xyz
        rotation = rotation @ _rpy(rpy)
        name = joint.get("name")
        if name in angles:
            axis_element = joint.find("axis")
            axis = _vector(axis_element.get("xyz") if axis_element is not None else None, "1 0 0")
            rotation = rotation @ _rotation(axis, angles[name])
    return position, rotation


def _check_geometry(profile: RobotProfile, root: ET.Element) -> None:
    """The OPW geometry and the URDF's chain must describe the same arm."""
    for pose_deg in GEOMETRY_CHECK_POSES_DEG:
        q = np.radians(pose_deg)
        urdf_position, urdf_rotation = _urdf_flange_pose(root, profile, q)
        position, rotation = forward(q, profile.geometry)
        distance_m = float(np.linalg.norm(position - urdf_position))
        cos_angle = (float(np.trace(rotation.T @ urdf_rotation)) - 1.0) / 2.0
        angle_rad = math.acos(min(1.0, max(-1.0, cos_angle)))
        if distance_m > GEOMETRY_TOLERANCE or angle_rad > GEOMETRY_TOLERANCE:
            raise ValueError(
                f"geometry disagrees with the URDF {profile.urdf} at joints {list(pose_deg)} deg: "
                f"the flange is {distance_m * 1e3:.3f} mm and {math.degrees(angle_rad):.3f} deg "
                f"away from the URDF's {profile.flange_link!r}"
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
