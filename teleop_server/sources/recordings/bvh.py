"""BVH motion capture as a skeleton source: mapping, units, virtual camera (SPEC section 3).

The file is parsed by the `bvh` library and its forward kinematics computed in `bvh_fk`; the
joints are renamed by a mapping of `bvh_mappings` (auto-detected or forced); lengths are scaled to
metres; a virtual camera in front of the performer (`camera`) turns world points into camera
optical frame points. Frame k has `t_s = k * Frame Time`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import numpy.typing as npt

from teleop_server.contracts import RECORDED
from teleop_server.errors import SourceError
from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.recordings.bvh_fk import BvhMotion, load_bvh_motion
from teleop_server.sources.recordings.bvh_mappings import choose_mapping
from teleop_server.sources.recordings.virtual_camera import (
    CameraPlacement,
    VirtualCamera,
    place_camera,
)

FloatArray = npt.NDArray[np.float64]

logger = logging.getLogger(__name__)

UNIT_SCALES_M: tuple[tuple[str, float], ...] = (
    ("m", 1.0),
    ("cm", 0.01),
    ("in", 0.0254),
    ("mm", 0.001),
)
"""Length units BVH exporters use, tried in this order."""

ADULT_HEIGHT_RANGE_M = (1.0, 2.4)
"""A rest-pose height in this range identifies the unit (children to very tall adults)."""

NOMINAL_HEIGHT_M = 1.70
"""When no unit gives a plausible height, the skeleton is scaled to this adult height."""


def detect_scale_m(rest_height_units: float) -> tuple[float, str]:
    """(metres per file unit, unit name) from the rest-pose height in file units."""
    low, high = ADULT_HEIGHT_RANGE_M
    for unit, scale in UNIT_SCALES_M:
        if low <= rest_height_units * scale <= high:
            return scale, unit
    if not (math.isfinite(rest_height_units) and rest_height_units > 0.0):
        return 1.0, "m"
    return NOMINAL_HEIGHT_M / rest_height_units, "normalised"


def _means(world: FloatArray, indices: tuple[int, ...]) -> FloatArray:
    result: FloatArray = world[:, list(indices)].mean(axis=1)
    return result


class BvhSource:
    """A BVH file seen by a virtual camera; all frames are computed at open."""

    traits = RECORDED

    def close(self) -> None:
        """Nothing to release: the frames are computed or were read at open."""

    def __init__(
        self,
        path: str | Path,
        *,
        mapping: str | None = None,
        scale_m_per_unit: float | None = None,
        camera: CameraPlacement | None = None,
    ) -> None:
        self.path = Path(path)
        self.name = f"bvh:{self.path.name}"
        where = str(self.path)
        motion = load_bvh_motion(self.path)
        self.mapping, resolved = choose_mapping(motion.names, forced=mapping, where=where)
        index = {name: i for i, name in enumerate(motion.names)}
        groups = {ours: tuple(index[p] for p in parts) for ours, parts in resolved.items()}
        self.up_axis = self._up_vector(motion, groups, where)
        if scale_m_per_unit is None:
            rest_heights = motion.rest_positions() @ self.up_axis
            self.scale_m_per_unit, self.unit = detect_scale_m(
                float(rest_heights.max() - rest_heights.min())
            )
        else:
            if not (math.isfinite(scale_m_per_unit) and scale_m_per_unit > 0.0):
                raise SourceError(f"{where}: scale must be positive, got {scale_m_per_unit}")
            self.scale_m_per_unit, self.unit = scale_m_per_unit, "given"
        logger.info(
            "%s: mapping %s, %d frames at %.6f s, %s units (%.4g m/unit)",
            where,
            self.mapping.name,
            motion.frame_count,
            motion.frame_time_s,
            self.unit,
            self.scale_m_per_unit,
        )
        world = motion.world_positions() * self.scale_m_per_unit
        points = {ours: _means(world, ids) for ours, ids in groups.items()}
        for side in ("left", "right"):
            points[f"{side}_hand"] = 0.5 * (points[f"{side}_wrist"] + points[f"{side}_fingertip"])
        self.camera = self._camera(world, points, camera or CameraPlacement(), where)
        names = list(points)
        stacked = self.camera.to_camera(np.stack([points[n] for n in names], axis=1))
        self.frame_time_s = motion.frame_time_s
        self._frames = tuple(
            SkeletonFrame(
                t_s=k * motion.frame_time_s,
                joints={name: stacked[k, j] for j, name in enumerate(names)},
            )
            for k in range(motion.frame_count)
        )

    @staticmethod
    def _up_vector(motion: BvhMotion, groups: dict[str, tuple[int, ...]], where: str) -> FloatArray:
        """The world axis closest to hips -> neck in the rest pose (BVH files are usually Y-up)."""
        rest = motion.rest_positions()
        hips = rest[list(groups["left_hip"] + groups["right_hip"])].mean(axis=0)
        trunk = rest[list(groups["neck"])].mean(axis=0) - hips
        axis = int(np.argmax(np.abs(trunk)))
        if trunk[axis] == 0.0:
            raise SourceError(f"{where}: cannot find the up direction (neck at the hips)")
        up = np.zeros(3)
        up[axis] = math.copysign(1.0, float(trunk[axis]))
        return up

    def _camera(
        self,
        world: FloatArray,
        points: dict[str, FloatArray],
        placement: CameraPlacement,
        where: str,
    ) -> VirtualCamera:
        first = {name: value[0] for name, value in points.items()}
        left_minus_right = (first["left_shoulder"] - first["right_shoulder"]) + (
            first["left_hip"] - first["right_hip"]
        )
        heights = world[0] @ self.up_axis
        floor = world[0, int(np.argmin(heights))]
        return place_camera(
            up=self.up_axis,
            left_minus_right_m=left_minus_right,
            neck_m=first["neck"],
            torso_m=first["torso"],
            floor_m=floor,
            placement=placement,
            where=where,
        )

    @property
    def frame_count(self) -> int:
        return len(self._frames)

    def frames(self) -> Iterator[SkeletonFrame]:
        return iter(self._frames)
