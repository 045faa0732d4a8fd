"""`teleop-render`'s configuration: one frozen pydantic model, its command line and the keys of
its ``--config`` TOML file (flags generated from the fields by `teleop_cli`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, field_validator

from teleop_cli.flags import Flag
from visual.run_config import RunFolderConfig

SCENE_FILE = "scene.json"
"""The collision scene a run folder may hold (drawn when there is no ``--scene``)."""
FORMATS = (".mp4", ".gif")
MAX_FPS = 240.0
MIN_SIDE_PX = 64
"""The smallest frame side that still shows the robot and its text."""


class RenderConfig(RunFolderConfig):
    """Everything one render needs."""

    out_path: Annotated[Path, Flag(name="--out", metavar="FILE")] = Field(
        description="FILE.mp4 or FILE.gif"
    )
    fps: float = Field(default=30.0, gt=0.0, le=MAX_FPS, description="frames per second")
    width_px: Annotated[int, Flag(name="--width")] = Field(
        default=960, ge=MIN_SIDE_PX, description="pixels, even"
    )
    height_px: Annotated[int, Flag(name="--height")] = Field(
        default=540, ge=MIN_SIDE_PX, description="pixels, even"
    )
    start_s: Annotated[float, Flag(name="--start", metavar="S")] = Field(
        default=0.0, ge=0.0, description="skip the run's first S seconds"
    )
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="render at most S seconds (the whole run)"
    )
    arm: Literal["left", "right"] = Field(
        default="left", description="the operator's driving arm, marked in red"
    )
    scene_path: Annotated[Path | None, Flag(name="--scene", metavar="FILE")] = Field(
        default=None, description=f"collision scene JSON (RUN_DIR/{SCENE_FILE} when present)"
    )
    video_path: Annotated[Path | None, Flag(name="--video", metavar="FILE")] = Field(
        default=None,
        description="the video or image folder the run's skeleton came from (the run's source "
        "when it is one)",
    )
    camera_hfov_deg: Annotated[float | None, Flag(metavar="DEG")] = Field(
        default=None,
        gt=0.0,
        lt=180.0,
        description="the field of view the server placed the skeleton with (the server's default)",
    )
    progress: Annotated[bool | None, Flag(negatable=True)] = Field(
        default=None, description="progress bar on stderr (default: when stderr is a terminal)"
    )

    @field_validator("out_path")
    @classmethod
    def _a_video_format(cls, value: Path) -> Path:
        if value.suffix.lower() not in FORMATS:
            raise ValueError(f"must end in .mp4 or .gif, got {str(value)!r}")
        return value

    @field_validator("width_px", "height_px")
    @classmethod
    def _even(cls, value: int) -> int:
        if value % 2:
            raise ValueError(f"must be an even number of pixels (the encoder's), got {value}")
        return value
