"""A display-only pybullet world: the robot of a kit's description in a given body pose, the
floor and the scene's obstacles.

`RobotWorld` is the robot's links in their world poses (`robot_body.links.RobotLinks`: one DIRECT
physics client, no display, no stepping) with the floor and the collision scene's obstacles
added to the same client. It gives the renderer an offscreen image (TinyRenderer, software, so
no GPU or X server) and the exporter and the live view the world pose of every link.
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
from lpc.bullet import pybullet
from lpc.kit import RobotDescription
from robot_body.errors import RobotBodyError
from robot_body.links import RobotLinks
from visual.errors import RunFilesError, VisualError

__all__ = ["Camera", "RobotWorld", "load_scene"]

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


def _z_onto(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) turning +z onto the direction a → b (a capsule's axis)."""
    import trimesh

    matrix = trimesh.geometry.align_vectors((0.0, 0.0, 1.0), np.subtract(b, a))  # type: ignore[no-untyped-call]
    w, x, y, z = trimesh.transformations.quaternion_from_matrix(matrix)  # type: ignore[no-untyped-call]
    return (float(x), float(y), float(z), float(w))


class RobotWorld(RobotLinks):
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
        try:
            super().__init__(description)
        except RobotBodyError as exc:
            raise VisualError(str(exc)) from exc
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
