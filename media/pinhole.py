"""A centred pinhole camera with square pixels: where a point of the camera optical frame is seen.

Its horizontal field of view ``hfov_deg`` gives the focal length ``f = (width / 2) /
tan(hfov / 2)`` pixels. The pose source places the operator through it (the distance a body's
size in the image means) and the render's video panel projects the skeleton back through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from media.errors import CameraModelError

__all__ = ["DEFAULT_HFOV_DEG", "HFOV_RANGE_DEG", "PinholeCamera"]

FloatArray = npt.NDArray[np.float64]

DEFAULT_HFOV_DEG = 60.0
"""A typical built-in laptop camera sees 55-70 degrees across (the Kinect's colour camera 62).
Placing an operator through it, it scales only the distance from the camera (steps towards and
away), never sideways steps or the body's shape."""
HFOV_RANGE_DEG = (1.0, 179.0)
"""A pinhole camera's field of view is between 0 and 180 degrees, both excluded."""


@dataclass(frozen=True, slots=True, kw_only=True)
class PinholeCamera:
    """A centred pinhole camera with square pixels and a horizontal field of view."""

    width_px: int
    height_px: int
    hfov_deg: float

    def __post_init__(self) -> None:
        if self.width_px < 1 or self.height_px < 1:
            raise CameraModelError(
                f"image size must be positive, got {self.width_px}x{self.height_px}"
            )
        low, high = HFOV_RANGE_DEG
        if not (math.isfinite(self.hfov_deg) and low <= self.hfov_deg <= high):
            raise CameraModelError(
                f"field of view must be in [{low:g}, {high:g}] degrees, got {self.hfov_deg}"
            )

    @property
    def focal_px(self) -> float:
        return (self.width_px / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)

    def project(self, point_m: FloatArray) -> tuple[float, float]:
        """The pixel (u, v) where a point of the camera optical frame is seen."""
        f = self.focal_px
        return (
            self.width_px / 2.0 + f * float(point_m[0]) / float(point_m[2]),
            self.height_px / 2.0 + f * float(point_m[1]) / float(point_m[2]),
        )
