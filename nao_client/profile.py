"""The NAO profile: which joints the `a` packet drives, how fast, and the two postures.

``nao_client/robots/nao.json`` beside ``nao.urdf`` (qibullet's NAO, see ``robots/README.md``).
The URDF is the source of the joint limits and maximum speeds: every revolute joint's
``<limit lower upper velocity>``. The JSON says:

- ``arm_speed_fraction``: the arms move at this constant fraction of each joint's maximum speed
  (the paper's "joint angles with speed": NAOqi's ``fractionMaxSpeed``). 0.25 gives ShoulderPitch
  2.1 rad/s and ShoulderRoll/ElbowRoll 1.8 rad/s: a human arm's deliberate gestures stay within it
  (so the robot follows with little lag) while a tracker's jump cannot throw the arm at full speed;
- ``posture_speed_fraction``: the legs go between crouch and stand at this fraction (0.1: the knee
  at 0.64 rad/s, 2.2 s to stand up, about NAO's own posture change);
- ``postures``: the joint values of ``crouch`` and ``stand`` (unnamed joints 0). ElbowYaw is ∓π/2,
  which puts ElbowRoll's axis across the arm so that the forearm bends forwards as the operator's
  does; ElbowYaw and WristYaw are not driven (the tracker does not see them) and keep these values.

Loading validates everything at once and raises `NaoProfileError` naming the file and field.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat, ValidationError

from nao_client.errors import NaoProfileError
from protocol.layouts import ARM_VALUE_NAMES

__all__ = ["ARM_JOINTS", "BUNDLED_PROFILE", "JointLimit", "NaoProfile", "load_nao_profile"]

BUNDLED_PROFILE = Path(__file__).resolve().parent / "robots" / "nao.json"
ARM_JOINTS: tuple[str, ...] = ARM_VALUE_NAMES
"""The joints of an `a` packet's six values, in order."""
POSTURES = ("crouch", "stand")
"""The two postures, by the index of a run's ``posture`` column (0 crouch, 1 stand)."""

FloatArray = npt.NDArray[np.float64]


class JointLimit(BaseModel):
    """One revolute joint of the URDF."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    lower_rad: FiniteFloat
    upper_rad: FiniteFloat
    velocity_rad_s: FiniteFloat = Field(gt=0.0)


class NaoProfile(BaseModel):
    """The NAO as the client drives it."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    urdf: Path
    arm_speed_fraction: FiniteFloat = Field(gt=0.0, le=1.0)
    posture_speed_fraction: FiniteFloat = Field(gt=0.0, le=1.0)
    sole_link: str
    postures: dict[str, dict[str, FiniteFloat]]
    joints: tuple[JointLimit, ...] = ()
    """Every revolute joint of the URDF, in its order (filled in by `load_nao_profile`)."""

    def joint(self, name: str) -> JointLimit:
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise KeyError(name)

    def posture_rad(self, posture: str) -> dict[str, float]:
        """Every joint's value in `posture` (0 for the joints it does not name)."""
        values = self.postures[posture]
        return {j.name: float(values.get(j.name, 0.0)) for j in self.joints}

    def arm_limits_rad(self) -> tuple[FloatArray, FloatArray]:
        """(lower, upper) of the six arm joints, read-only (6,) arrays."""
        lower = np.array([self.joint(n).lower_rad for n in ARM_JOINTS])
        upper = np.array([self.joint(n).upper_rad for n in ARM_JOINTS])
        lower.setflags(write=False)
        upper.setflags(write=False)
        return lower, upper

    def arm_speed_rad_s(self) -> FloatArray:
        """The arms' constant joint speeds (6,)."""
        speeds = np.array([self.joint(n).velocity_rad_s for n in ARM_JOINTS])
        speeds *= self.arm_speed_fraction
        speeds.setflags(write=False)
        return speeds


def urdf_joint_limits(path: Path) -> tuple[JointLimit, ...]:
    """The revolute joints of a URDF with their limits."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise NaoProfileError(f"{path}: cannot read the URDF: {exc}") from exc
    joints = []
    for joint in root.iter("joint"):
        if joint.get("type") != "revolute":
            continue
        limit = joint.find("limit")
        name = joint.get("name", "?")
        if limit is None:
            raise NaoProfileError(f"{path}: revolute joint {name} has no <limit>")
        try:
            joints.append(
                JointLimit(
                    name=name,
                    lower_rad=float(limit.get("lower", "nan")),
                    upper_rad=float(limit.get("upper", "nan")),
                    velocity_rad_s=float(limit.get("velocity", "nan")),
                )
            )
        except (ValueError, ValidationError) as exc:
            raise NaoProfileError(f"{path}: joint {name}: bad <limit>") from exc
    return tuple(joints)


def load_nao_profile(path: Path | None = None) -> NaoProfile:
    """The profile at `path` (default: the bundled NAO), checked against its URDF."""
    path = BUNDLED_PROFILE if path is None else path
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
        profile = NaoProfile.model_validate(raw)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise NaoProfileError(f"{path}: cannot read the profile: {exc}") from exc
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise NaoProfileError(f"{path}: {where}: {first['msg']}") from exc
    urdf = profile.urdf if profile.urdf.is_absolute() else path.parent / profile.urdf
    joints = urdf_joint_limits(urdf)
    profile = profile.model_copy(update={"urdf": urdf, "joints": joints})
    names = {j.name for j in joints}
    missing = [n for n in ARM_JOINTS if n not in names]
    if missing:
        raise NaoProfileError(f"{urdf}: no arm joints named {missing}")
    for posture in POSTURES:
        if posture not in profile.postures:
            raise NaoProfileError(f"{path}: postures: no {posture!r}")
        for name, value in profile.postures[posture].items():
            if name not in names:
                raise NaoProfileError(f"{path}: postures.{posture}: no joint {name!r}")
            joint = profile.joint(name)
            if not joint.lower_rad <= value <= joint.upper_rad:
                raise NaoProfileError(
                    f"{path}: postures.{posture}.{name} = {value} is outside "
                    f"[{joint.lower_rad}, {joint.upper_rad}]"
                )
    return profile
