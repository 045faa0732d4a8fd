"""How a camera, a video or a folder of images becomes an operator: one configuration model, the
``camera and video sources`` flags of `teleop-server` and its ``[camera]`` table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from media.pinhole import DEFAULT_HFOV_DEG, HFOV_RANGE_DEG
from teleop_cli.flags import Flag

__all__ = ["DEFAULT_MIN_VISIBILITY", "CameraSettings"]

DEFAULT_MIN_VISIBILITY = 0.5
"""The pose model's visibility is its probability that a landmark is in view and not hidden: 0.5
is its decision boundary, the threshold MediaPipe's own drawing uses."""


class CameraSettings(BaseModel):
    """The camera's field of view, the visibility below which a landmark is missing, the
    stillness that makes the calibration pose, and the preview image for `teleop-view`."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    hfov_deg: Annotated[float, Flag(name="--camera-hfov-deg", metavar="DEG")] = Field(
        default=DEFAULT_HFOV_DEG,
        ge=HFOV_RANGE_DEG[0],
        le=HFOV_RANGE_DEG[1],
        description="the camera's horizontal field of view: sets the distance a body's size "
        "in the image means",
    )
    min_visibility: Annotated[float, Flag(metavar="P")] = Field(
        default=DEFAULT_MIN_VISIBILITY,
        ge=0.0,
        le=1.0,
        description="a landmark less visible than this (0..1) is missing",
    )
    calibrate_s: Annotated[float, Flag(metavar="S")] = Field(
        default=0.0,
        ge=0.0,
        le=600.0,
        description="wait until the operator has stood still S seconds; that frame is the "
        "calibration pose (0: the first valid frame)",
    )
    preview: Annotated[Path | None, Flag(metavar="FILE.jpg")] = Field(
        default=None,
        description="keep FILE the newest image with its landmarks drawn (teleop-view "
        "--preview shows it)",
    )
