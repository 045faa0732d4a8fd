"""The world pose of each link of a robot in a body: forward kinematics by pybullet.

One DIRECT physics client per `RobotLinks` (no display, no stepping: joints are set with
``resetJointState``). The robot is the description's URDF (`lpc.kit.RobotDescription`): its six
driven joints, the undriven ones in their first posture until `set_body` moves them, and a
floating base stood on the floor (`lpc.floor.stand_on_floor`) at the floor pose it is given.
`link_poses` gives the world pose of every link (the bridge's and the exporter's ``/tf``, the
live view's frames); the renderer's world (`visual.world.RobotWorld`) adds the floor and the
scene to the same client.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from lpc.bullet import PhysicsClientOwner, pybullet
from lpc.floor import stand_on_floor
from lpc.kit import RobotDescription
from robot_body.body import BodyPose
from robot_body.errors import RobotModelError

__all__ = ["LinkPose", "RobotLinks"]


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkPose:
    """A link frame in the world: position (m) and quaternion (x, y, z, w); the root link's
    parent is ``""``."""

    name: str
    parent: str
    position_m: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float]


class RobotLinks(PhysicsClientOwner):
    """The robot of `description` (its URDF) in one DIRECT client, at home until posed."""

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        self._client = int(pybullet.connect(pybullet.DIRECT))
        if self._client < 0:
            raise RobotModelError("pybullet could not open a DIRECT physics client")
        c = self._client
        urdf = description.urdf_path
        try:
            self._body = int(pybullet.loadURDF(str(urdf), useFixedBase=True, physicsClientId=c))
        except pybullet.error as exc:
            self.close()
            raise RobotModelError(f"{urdf}: pybullet cannot load the URDF") from exc
        by_name: dict[str, int] = {}
        links: dict[str, int] = {}
        self._links: list[tuple[int, str, str]] = []
        self.root_link: str = pybullet.getBodyInfo(self._body, physicsClientId=c)[0].decode()
        names = {-1: self.root_link}
        for index in range(pybullet.getNumJoints(self._body, physicsClientId=c)):
            info = pybullet.getJointInfo(self._body, index, physicsClientId=c)
            by_name[info[1].decode()] = index
            names[index] = info[12].decode()
            links[names[index]] = index
            self._links.append((index, info[12].decode(), names[int(info[16])]))
        # The root's URDF frame from its inertial frame (what pybullet places and reports).
        dynamics = pybullet.getDynamicsInfo(self._body, -1, physicsClientId=c)
        self._root_from_inertial = pybullet.invertTransform(dynamics[3], dynamics[4])
        try:
            self._indices = [by_name[name] for name in description.joint_names]
            postures = description.postures
            self._undriven = [by_name[name] for name in postures.speed_rad_s] if postures else []
            base = description.floating_base
            self._foot = links[base.foot_link] if base is not None else -1
        except KeyError as exc:
            self.close()
            raise RobotModelError(f"{urdf}: no joint or link named {exc}") from exc
        self._floor_pose = (0.0, 0.0, 0.0)
        if postures is not None:
            first = postures.joints_rad[0]
            self._set(self._undriven, [first[name] for name in postures.speed_rad_s])
        self._set(self._indices, description.home_rad)
        self._stand()

    def _set(self, indices: Sequence[int], values: Sequence[float]) -> None:
        for index, value in zip(indices, values, strict=True):
            pybullet.resetJointState(
                self._body, index, float(value), 0.0, physicsClientId=self._client
            )

    def _stand(self) -> None:
        if self._foot >= 0:
            x, y, yaw = self._floor_pose
            stand_on_floor(self._client, self._body, self._foot, x, y, yaw)

    @property
    def floating(self) -> bool:
        """True for a robot with a floating base (`set_body` places it on the floor)."""
        return self._foot >= 0

    @property
    def floor_pose(self) -> tuple[float, float, float]:
        """Where a floating base stands now: x (m), y (m), yaw (rad)."""
        return self._floor_pose

    def set_joints(self, position_rad: Sequence[float]) -> None:
        """Put the six driven joints at these values (radians); a floating base stays on its
        floor point, its foot flat."""
        self._set(self._indices, position_rad)
        self._stand()

    def set_body(self, body: BodyPose) -> None:
        """Put the whole robot in `body`: the driven joints, the undriven ones (when given) and a
        floating base at its floor pose (when given)."""
        self._set(self._indices, body.driven_rad)
        if body.undriven_rad is not None:
            self._set(self._undriven, body.undriven_rad.tolist())
        if body.floor is not None:
            self._floor_pose = body.floor
        self._stand()

    def height_m(self) -> float:
        """The top of the robot's bounding box now, above the floor (m)."""
        c = self._client
        tops = [
            pybullet.getAABB(self._body, index, physicsClientId=c)[1][2]
            for index in range(-1, pybullet.getNumJoints(self._body, physicsClientId=c))
        ]
        return float(max(tops))

    def root_pose(self) -> LinkPose:
        """The root link's URDF frame in the world (its parent ``""``)."""
        c = self._client
        position, orientation = pybullet.getBasePositionAndOrientation(
            self._body, physicsClientId=c
        )
        (px, py, pz), (qx, qy, qz, qw) = pybullet.multiplyTransforms(
            position, orientation, *self._root_from_inertial
        )
        return LinkPose(
            name=self.root_link,
            parent="",
            position_m=(float(px), float(py), float(pz)),
            quaternion_xyzw=(float(qx), float(qy), float(qz), float(qw)),
        )

    def link_poses(self) -> list[LinkPose]:
        """Every link frame of the robot in the world, the root first, then parents before
        their children (URDF order)."""
        poses = [self.root_pose()]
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
