"""The monitor's pybullet world: the robot of the client's kit description (its URDF's collision
shapes, its six driven joints, `lpc.kit.RobotDescription`) and the scene's obstacles, and the
minimum distance between them.

``nearest(q)`` puts the robot in the configuration ``q`` (``resetJointState``: kinematics only,
the world is never stepped) and asks pybullet's ``getClosestPoints`` for each obstacle with the
``d_max`` threshold, so only pairs nearer than ``d_max`` cost anything. The links checked are the
moving ones (from joint 1 on, the flange included): the fixed base cannot change a distance. A
negative distance is a penetration depth. Nothing within ``d_max``: the distance is ``inf``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from collision.scene import Box, Capsule, Scene, Sphere
from lpc.bullet import PhysicsClientOwner, pybullet
from lpc.errors import ProfileError
from lpc.kit import RobotDescription

FloatArray = npt.NDArray[np.float64]
_CONTACT_DISTANCE = 8  # index of the distance in a pybullet contact point
_LINK_A = 3


@dataclass(frozen=True, slots=True, kw_only=True)
class Nearest:
    """The minimum distance of a configuration, and between what."""

    distance_m: float
    link: str = ""
    obstacle: str = ""


BEYOND = Nearest(distance_m=math.inf)


def _z_to(direction: FloatArray) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) turning +z onto the unit vector `direction`."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, direction)
    sin = float(np.linalg.norm(axis))
    cos = float(np.dot(z, direction))
    if sin < 1e-12:
        return (0.0, 0.0, 0.0, 1.0) if cos > 0 else (1.0, 0.0, 0.0, 0.0)
    angle = math.atan2(sin, cos)
    ax = axis / sin * math.sin(angle / 2)
    return (float(ax[0]), float(ax[1]), float(ax[2]), math.cos(angle / 2))


class CollisionWorld(PhysicsClientOwner):
    """The robot (fixed at its URDF's root) and the obstacles in one pybullet DIRECT client,
    kinematic only: never stepped."""

    def __init__(self, description: RobotDescription, scene: Scene, *, d_max_m: float) -> None:
        self.d_max_m = d_max_m
        self._client = int(pybullet.connect(pybullet.DIRECT))
        if self._client < 0:
            raise ProfileError("pybullet could not open a DIRECT physics client")
        urdf = description.urdf_path
        try:
            self._robot = int(
                pybullet.loadURDF(str(urdf), useFixedBase=True, physicsClientId=self._client)
            )
        except pybullet.error as exc:
            self.close()
            raise ProfileError(f"{urdf}: pybullet cannot load the URDF") from exc
        by_name = {
            pybullet.getJointInfo(self._robot, i, physicsClientId=self._client)[1].decode(): i
            for i in range(pybullet.getNumJoints(self._robot, physicsClientId=self._client))
        }
        try:
            self._joints = [by_name[name] for name in description.joint_names]
        except KeyError as exc:
            self.close()
            raise ProfileError(f"{urdf}: no joint named {exc}") from exc
        first = min(self._joints)
        count = pybullet.getNumJoints(self._robot, physicsClientId=self._client)
        self._link_names = {
            i: pybullet.getJointInfo(self._robot, i, physicsClientId=self._client)[12].decode()
            for i in range(count)
        }
        self._moving = frozenset(i for i in range(count) if i >= first)
        self._obstacles: list[tuple[int, str]] = []
        try:
            for obstacle in scene.obstacles:
                self._obstacles.append((self._add(obstacle), obstacle.name))
        except Exception:
            self.close()
            raise

    def _add(self, obstacle: Box | Sphere | Capsule) -> int:
        c = self._client
        orientation = (0.0, 0.0, 0.0, 1.0)
        if isinstance(obstacle, Box):
            shape = pybullet.createCollisionShape(
                pybullet.GEOM_BOX, halfExtents=list(obstacle.half_extents_m), physicsClientId=c
            )
            position = obstacle.center_m
        elif isinstance(obstacle, Sphere):
            shape = pybullet.createCollisionShape(
                pybullet.GEOM_SPHERE, radius=obstacle.radius_m, physicsClientId=c
            )
            position = obstacle.center_m
        else:
            start, end = np.array(obstacle.from_m), np.array(obstacle.to_m)
            shape = pybullet.createCollisionShape(
                pybullet.GEOM_CAPSULE,
                radius=obstacle.radius_m,
                height=obstacle.length_m,
                physicsClientId=c,
            )
            mid = (start + end) / 2
            position = (float(mid[0]), float(mid[1]), float(mid[2]))
            orientation = _z_to((end - start) / obstacle.length_m)
        return int(
            pybullet.createMultiBody(
                baseMass=0.0,
                baseCollisionShapeIndex=shape,
                basePosition=list(position),
                baseOrientation=list(orientation),
                physicsClientId=c,
            )
        )

    def set_joints(self, q: FloatArray | tuple[float, ...]) -> None:
        c, robot = self._client, self._robot
        for index, value in zip(self._joints, q, strict=True):
            pybullet.resetJointState(robot, index, float(value), physicsClientId=c)

    def nearest(self, q: FloatArray | tuple[float, ...]) -> Nearest:
        """The minimum distance over the moving links and the obstacles at configuration `q`."""
        self.set_joints(q)
        best = math.inf
        best_link = -1
        best_obstacle = ""
        moving = self._moving
        for body, name in self._obstacles:
            for point in pybullet.getClosestPoints(
                self._robot, body, self.d_max_m, physicsClientId=self._client
            ):
                distance = point[_CONTACT_DISTANCE]
                if distance < best and point[_LINK_A] in moving:
                    best = distance
                    best_link = point[_LINK_A]
                    best_obstacle = name
        if best_link < 0:
            return BEYOND
        return Nearest(
            distance_m=float(best), link=self._link_names[best_link], obstacle=best_obstacle
        )
