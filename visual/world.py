"""A display-only pybullet world: the robot at given joint values, the scene's obstacles.

One DIRECT physics client per `RobotWorld` (no display, no stepping: joints are set with
``resetJointState``). It gives the renderer an offscreen image (TinyRenderer, software, so no
GPU or X server) and the exporter and the live view the world pose of every link.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from c5g_client.profile import RobotProfile, load_profile
from collision.errors import SceneError
from collision.scene import Box, Capsule, Scene, Sphere
from collision.scene import load_scene as _load_scene
from lpc.bullet import PhysicsClientOwner, pybullet
from lpc.kit import RobotDescription
from visual.errors import RunFilesError, VisualError

__all__ = ["Camera", "LinkPose", "RobotWorld", "load_scene"]

Uint8Array = npt.NDArray[np.uint8]
OBSTACLE_RGBA = (0.85, 0.45, 0.10, 0.55)
BACKGROUND_RGB = (235, 236, 240)
FLOOR_RGBA = (0.80, 0.81, 0.84, 1.0)
FLOOR_HALF_EXTENTS_M = (1.6, 1.6, 0.005)


def load_scene(path: str | Path) -> Scene:
    """The collision scene file (`collision.scene`); RunFilesError naming the bad fields."""
    try:
        return _load_scene(path)
    except SceneError as exc:
        raise RunFilesError(str(exc)) from exc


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


def _z_onto(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) turning +z onto the direction a → b (a capsule's axis)."""
    import trimesh

    matrix = trimesh.geometry.align_vectors((0.0, 0.0, 1.0), np.subtract(b, a))  # type: ignore[no-untyped-call]
    w, x, y, z = trimesh.transformations.quaternion_from_matrix(matrix)  # type: ignore[no-untyped-call]
    return (float(x), float(y), float(z), float(w))


class RobotWorld(PhysicsClientOwner):
    """The robot (the profile's URDF, fixed base) and the obstacles, in one DIRECT client."""

    def __init__(
        self, profile: RobotProfile | RobotDescription | None = None, scene: Scene | None = None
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
        for obstacle in scene.obstacles if scene is not None else ():
            self._add_obstacle(obstacle)

    def _add_obstacle(self, obstacle: Box | Sphere | Capsule) -> None:
        c = self._client
        orientation = (0.0, 0.0, 0.0, 1.0)
        colour = {"rgbaColor": OBSTACLE_RGBA, "physicsClientId": c}
        if isinstance(obstacle, Box):
            shape = pybullet.createVisualShape(
                pybullet.GEOM_BOX, halfExtents=obstacle.half_extents_m, **colour
            )
            center: Sequence[float] = obstacle.center_m
        elif isinstance(obstacle, Sphere):
            shape = pybullet.createVisualShape(
                pybullet.GEOM_SPHERE, radius=obstacle.radius_m, **colour
            )
            center = obstacle.center_m
        else:
            shape = pybullet.createVisualShape(
                pybullet.GEOM_CAPSULE,
                radius=obstacle.radius_m,
                length=obstacle.length_m,
                **colour,
            )
            center = [(a + b) / 2 for a, b in zip(obstacle.from_m, obstacle.to_m, strict=True)]
            orientation = _z_onto(obstacle.from_m, obstacle.to_m)
        pybullet.createMultiBody(
            baseMass=0.0,
            baseVisualShapeIndex=shape,
            basePosition=center,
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
