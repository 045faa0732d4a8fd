"""A display-only pybullet world: the robot at given joint values, the scene's obstacles.

One DIRECT physics client per `RobotWorld` (no display, no stepping: joints are set with
``resetJointState``). It gives the renderer an offscreen image (TinyRenderer, software, so no
GPU or X server) and the exporter and the live view the world pose of every link.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt
import pybullet

from c5g_client.profile import RobotProfile, load_profile
from visual.errors import RunFilesError, VisualError

__all__ = ["Camera", "LinkPose", "Obstacle", "RobotWorld", "load_scene"]

Uint8Array = npt.NDArray[np.uint8]
OBSTACLE_RGBA = (0.85, 0.45, 0.10, 0.55)
BACKGROUND_RGB = (235, 236, 240)
FLOOR_RGBA = (0.80, 0.81, 0.84, 1.0)
FLOOR_HALF_EXTENTS_M = (1.6, 1.6, 0.005)


@dataclass(frozen=True, slots=True, kw_only=True)
class Obstacle:
    """One obstacle of a collision scene (issue 11's JSON), in the robot base frame (m)."""

    name: str
    kind: str
    """``box``, ``sphere`` or ``capsule``."""
    center_m: tuple[float, float, float]
    half_extents_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius_m: float = 0.0
    from_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    to_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _triple(item: dict[str, Any], key: str) -> tuple[float, float, float]:
    value = item.get(key)
    if not isinstance(value, list) or len(value) != 3:
        raise ValueError(f"{key} must be three numbers")
    x, y, z = (float(v) for v in value)
    if not all(math.isfinite(v) for v in (x, y, z)):
        raise ValueError(f"{key} must be finite")
    return (x, y, z)


def load_scene(path: str | Path) -> tuple[Obstacle, ...]:
    """The obstacles of a scene file; RunFilesError naming the obstacle and field when bad."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise RunFilesError(f"cannot read the scene {path}: {exc}") from exc
    items = data.get("obstacles") if isinstance(data, dict) else None
    if not isinstance(items, list):
        raise RunFilesError(f"{path}: no 'obstacles' list")
    obstacles = []
    for index, item in enumerate(items):
        try:
            if not isinstance(item, dict):
                raise ValueError("not an object")
            kind = item.get("type")
            name = str(item.get("name", f"{kind}_{index}"))
            if kind == "box":
                obstacles.append(
                    Obstacle(
                        name=name,
                        kind=kind,
                        center_m=_triple(item, "center_m"),
                        half_extents_m=_triple(item, "half_extents_m"),
                    )
                )
            elif kind == "sphere":
                obstacles.append(
                    Obstacle(
                        name=name,
                        kind=kind,
                        center_m=_triple(item, "center_m"),
                        radius_m=float(item["radius_m"]),
                    )
                )
            elif kind == "capsule":
                a, b = _triple(item, "from_m"), _triple(item, "to_m")
                center = tuple((p + q) / 2 for p, q in zip(a, b, strict=True))
                obstacles.append(
                    Obstacle(
                        name=name,
                        kind=kind,
                        center_m=center,  # type: ignore[arg-type]
                        from_m=a,
                        to_m=b,
                        radius_m=float(item["radius_m"]),
                    )
                )
            else:
                raise ValueError(f"unknown type {kind!r}")
        except (ValueError, KeyError, TypeError) as exc:
            raise RunFilesError(f"{path}: obstacle {index}: {exc}") from exc
    return tuple(obstacles)


@dataclass(frozen=True, slots=True, kw_only=True)
class Camera:
    """Where the renderer looks from (pybullet's yaw/pitch/distance convention)."""

    target_m: tuple[float, float, float] = (0.5, 0.0, 0.8)
    distance_m: float = 3.2
    yaw_deg: float = 50.0
    pitch_deg: float = -18.0
    fov_deg: float = 50.0


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkPose:
    """A link frame in the world: position (m) and quaternion (x, y, z, w)."""

    name: str
    parent: str
    position_m: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float]


def _capsule_orientation(
    a: Sequence[float], b: Sequence[float]
) -> tuple[float, float, float, float]:
    d = np.subtract(b, a)
    length = float(np.linalg.norm(d))
    if length == 0.0:
        return (0.0, 0.0, 0.0, 1.0)
    d /= length
    axis = np.cross((0.0, 0.0, 1.0), d)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, float(d[2]))
    if s < 1e-12:
        axis = np.array((1.0, 0.0, 0.0))
    else:
        axis /= s
    h = math.sin(angle / 2)
    return (float(axis[0] * h), float(axis[1] * h), float(axis[2] * h), math.cos(angle / 2))


class RobotWorld:
    """The robot (the profile's URDF, fixed base) and the obstacles, in one DIRECT client."""

    def __init__(
        self, profile: RobotProfile | None = None, obstacles: Sequence[Obstacle] = ()
    ) -> None:
        self.profile = profile or load_profile()
        self._client = int(pybullet.connect(pybullet.DIRECT))
        if self._client < 0:
            raise VisualError("pybullet could not open a DIRECT physics client")
        c = self._client
        try:
            self._body = int(
                pybullet.loadURDF(str(self.profile.urdf_path), useFixedBase=True, physicsClientId=c)
            )
        except pybullet.error as exc:
            self.close()
            raise VisualError(f"{self.profile.urdf_path}: pybullet cannot load the URDF") from exc
        by_name: dict[str, int] = {}
        self._links: list[tuple[int, str, str]] = []
        base: str = pybullet.getBodyInfo(self._body, physicsClientId=c)[0].decode()
        names = {-1: base}
        for index in range(pybullet.getNumJoints(self._body, physicsClientId=c)):
            info = pybullet.getJointInfo(self._body, index, physicsClientId=c)
            by_name[info[1].decode()] = index
            names[index] = info[12].decode()
            self._links.append((index, info[12].decode(), names[int(info[16])]))
        self._base_name: str = base
        self._indices = [by_name[name] for name in self.profile.joint_names]
        floor = pybullet.createVisualShape(
            pybullet.GEOM_BOX,
            halfExtents=FLOOR_HALF_EXTENTS_M,
            rgbaColor=FLOOR_RGBA,
            physicsClientId=c,
        )
        pybullet.createMultiBody(
            baseMass=0.0,
            baseVisualShapeIndex=floor,
            basePosition=(0.0, 0.0, -FLOOR_HALF_EXTENTS_M[2]),
            physicsClientId=c,
        )
        for obstacle in obstacles:
            self._add_obstacle(obstacle)

    def _add_obstacle(self, obstacle: Obstacle) -> None:
        c = self._client
        orientation = (0.0, 0.0, 0.0, 1.0)
        if obstacle.kind == "box":
            shape = pybullet.createVisualShape(
                pybullet.GEOM_BOX,
                halfExtents=obstacle.half_extents_m,
                rgbaColor=OBSTACLE_RGBA,
                physicsClientId=c,
            )
        elif obstacle.kind == "sphere":
            shape = pybullet.createVisualShape(
                pybullet.GEOM_SPHERE,
                radius=obstacle.radius_m,
                rgbaColor=OBSTACLE_RGBA,
                physicsClientId=c,
            )
        else:
            length = float(np.linalg.norm(np.subtract(obstacle.to_m, obstacle.from_m)))
            shape = pybullet.createVisualShape(
                pybullet.GEOM_CAPSULE,
                radius=obstacle.radius_m,
                length=length,
                rgbaColor=OBSTACLE_RGBA,
                physicsClientId=c,
            )
            orientation = _capsule_orientation(obstacle.from_m, obstacle.to_m)
        pybullet.createMultiBody(
            baseMass=0.0,
            baseVisualShapeIndex=shape,
            basePosition=obstacle.center_m,
            baseOrientation=orientation,
            physicsClientId=c,
        )

    def set_joints(self, position_rad: Sequence[float]) -> None:
        """Put the robot at these six joint values (radians)."""
        for index, value in zip(self._indices, position_rad, strict=True):
            pybullet.resetJointState(
                self._body, index, float(value), 0.0, physicsClientId=self._client
            )

    def link_poses(self) -> list[LinkPose]:
        """Every link frame of the robot in the world, parents first (URDF order)."""
        poses = []
        for index, name, parent in self._links:
            state = pybullet.getLinkState(
                self._body, index, computeForwardKinematics=True, physicsClientId=self._client
            )
            (px, py, pz), (qx, qy, qz, qw) = state[4], state[5]
            poses.append(
                LinkPose(
                    name=name,
                    parent=parent,
                    position_m=(float(px), float(py), float(pz)),
                    quaternion_xyzw=(float(qx), float(qy), float(qz), float(qw)),
                )
            )
        return poses

    @property
    def base_name(self) -> str:
        return self._base_name

    def render(self, width: int, height: int, camera: Camera = Camera()) -> Uint8Array:
        """An RGB image (height x width x 3, uint8) of the world, by the software renderer."""
        c = self._client
        view = pybullet.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=camera.target_m,
            distance=camera.distance_m,
            yaw=camera.yaw_deg,
            pitch=camera.pitch_deg,
            roll=0.0,
            upAxisIndex=2,
        )
        projection = pybullet.computeProjectionMatrixFOV(
            fov=camera.fov_deg, aspect=width / height, nearVal=0.05, farVal=20.0
        )
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width,
            height,
            viewMatrix=view,
            projectionMatrix=projection,
            renderer=pybullet.ER_TINY_RENDERER,
            shadow=0,
            lightDirection=(1.0, -1.0, 2.0),
            flags=pybullet.ER_NO_SEGMENTATION_MASK,
            physicsClientId=c,
        )
        image = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()
        return image

    def close(self) -> None:
        if self._client >= 0:
            client, self._client = self._client, -1
            pybullet.disconnect(physicsClientId=client)

    def __enter__(self) -> RobotWorld:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
