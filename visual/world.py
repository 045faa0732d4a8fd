"""A display-only pybullet world: the robot of a kit's description in a given body pose, the
floor and the scene's obstacles.

One DIRECT physics client per `RobotWorld` (no display, no stepping: joints are set with
``resetJointState``). The robot is the description's URDF (`lpc.kit.RobotDescription`): its six
driven joints, the undriven ones in their first posture until `set_body` moves them, and a
floating base stood on the floor (`lpc.floor.stand_on_floor`) at the floor pose it is given. It
gives the renderer an offscreen image (TinyRenderer, software, so no GPU or X server) and the
exporter, the bridge and the live view the world pose of every link.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from collision.errors import SceneError
from collision.scene import Box, Capsule, Scene, Sphere
from collision.scene import load_scene as _load_scene
from lpc.bullet import PhysicsClientOwner, pybullet
from lpc.floor import stand_on_floor
from lpc.kit import RobotDescription
from visual.body import BodyPose
from visual.errors import RunFilesError, VisualError

__all__ = ["Camera", "LinkPose", "RobotWorld", "load_scene"]

Uint8Array = npt.NDArray[np.uint8]
OBSTACLE_RGBA = (0.85, 0.45, 0.10, 0.55)
BACKGROUND_RGB = (235, 236, 240)
FLOOR_RGBA = (0.80, 0.81, 0.84, 1.0)
FLOOR_HALF_EXTENTS_M = (1.6, 1.6, 0.005)
GRID_RGBA = (0.62, 0.63, 0.67, 1.0)
GRID_TEXTURE_PX = 1024
GRID_LINE_PX = 3
GRID_TEXTURE_REPEAT = 4
"""pybullet maps a quarter of a box's texture across a face: the texture holds 4 x the cells."""
"""The floor's grid, a texture: a walking robot is seen to move over it."""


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

    @classmethod
    def framing(cls, height_m: float, path_xy: npt.NDArray[np.float64] | None = None) -> Camera:
        """A camera that shows a robot `height_m` tall from the same side as the default, and the
        whole of the floor path it walks (`path_xy`: points x, y in m)."""
        low = high = np.zeros(2)
        if path_xy is not None and path_xy.size:
            low, high = path_xy.min(axis=0), path_xy.max(axis=0)
        cx, cy = (low + high) / 2
        extent = float(np.max(high - low))
        return cls(
            target_m=(float(cx), float(cy), 0.7 * height_m),
            distance_m=max(2.8 * height_m, 1.4 * extent + 1.8 * height_m),
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkPose:
    """A link frame in the world: position (m) and quaternion (x, y, z, w); the root link's
    parent is ``""``."""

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
    """The robot of `description` (its URDF), the floor and the obstacles, in one DIRECT
    client. `floor_center_m` and `floor_half_m`: where the floor is and how far it goes (it
    covers a walking robot's path); `grid_m`: its grid's spacing (0: no grid)."""

    def __init__(
        self,
        description: RobotDescription,
        scene: Scene | None = None,
        *,
        floor_center_m: tuple[float, float] = (0.0, 0.0),
        floor_half_m: float = FLOOR_HALF_EXTENTS_M[0],
        grid_m: float = 0.0,
    ) -> None:
        self.description = description
        self._client = int(pybullet.connect(pybullet.DIRECT))
        if self._client < 0:
            raise VisualError("pybullet could not open a DIRECT physics client")
        c = self._client
        urdf = description.urdf_path
        try:
            self._body = int(pybullet.loadURDF(str(urdf), useFixedBase=True, physicsClientId=c))
        except pybullet.error as exc:
            self.close()
            raise VisualError(f"{urdf}: pybullet cannot load the URDF") from exc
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
            raise VisualError(f"{urdf}: no joint or link named {exc}") from exc
        self._floor_pose = (0.0, 0.0, 0.0)
        if postures is not None:
            first = postures.joints_rad[0]
            self._set(self._undriven, [first[name] for name in postures.speed_rad_s])
        self._set(self._indices, description.home_rad)
        self._stand()
        self._add_floor(floor_center_m, floor_half_m, grid_m)
        for obstacle in scene.obstacles if scene is not None else ():
            self._add_obstacle(obstacle)

    def _add_floor(self, center_m: tuple[float, float], half_m: float, grid_m: float) -> None:
        c = self._client
        cx, cy = center_m
        thickness = FLOOR_HALF_EXTENTS_M[2]
        floor = pybullet.createVisualShape(
            pybullet.GEOM_BOX,
            halfExtents=(half_m, half_m, thickness),
            rgbaColor=FLOOR_RGBA,
            physicsClientId=c,
        )
        body = pybullet.createMultiBody(
            baseMass=0.0,
            baseVisualShapeIndex=floor,
            basePosition=(cx, cy, -thickness),
            physicsClientId=c,
        )
        if grid_m > 0.0:
            texture = self._grid_texture(GRID_TEXTURE_REPEAT * 2 * half_m / grid_m)
            pybullet.changeVisualShape(
                body, -1, textureUniqueId=texture, rgbaColor=(1.0, 1.0, 1.0, 1.0),
                physicsClientId=c,
            )  # fmt: skip

    def _grid_texture(self, cells: float) -> int:
        """A texture of grid lines, `cells` cells across: lines drawn as geometry would cost
        TinyRenderer more than the robot (it rasterises a triangle's whole bounding box)."""
        from PIL import Image

        size = GRID_TEXTURE_PX
        image = np.empty((size, size, 3), dtype=np.uint8)
        image[:] = [round(255 * v) for v in FLOOR_RGBA[:3]]
        line = [round(255 * v) for v in GRID_RGBA[:3]]
        for k in range(round(cells) + 1):
            at = min(size - GRID_LINE_PX, round(k * size / cells))
            image[at : at + GRID_LINE_PX, :] = line
            image[:, at : at + GRID_LINE_PX] = line
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "grid.png"
            Image.fromarray(image).save(path)
            return int(pybullet.loadTexture(str(path), physicsClientId=self._client))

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
