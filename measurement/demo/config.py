"""The demo's configuration (pydantic): what the `teleop-demo` flags and its `--config` TOML file
set, validated once (the flags are generated from the fields: `teleop_cli`).

Field names are the flags with dashes turned into underscores, but for ``--duration``
(``duration_s``) and the two switches that turn a part off (``--no-plots``: ``plots``,
``--no-video``: ``video``). What applies to which robot is the robot's entry in
`measurement.demo.robots`; the checks that need the file system (a source, a scene) are here too,
so that a bad run is refused before anything starts.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from kits import DEFAULT_ROBOT, RobotName
from measurement.demo.camera_run import is_camera, is_media_source
from measurement.demo.robots import DEMO_ROBOTS
from teleop_cli.flags import Flag

DEFAULT_DURATION_S = 20.0
BUNDLED_MOCAP = "bundled-mocap"
"""`--source` name of the bundled motion capture."""
VIDEO = "run.mp4"
VIDEO_S = 10.0
"""The demo's video: the run's first seconds (the whole run when shorter), at teleop-render's
defaults; `teleop-render` makes any other."""


def source_spec(source: str) -> str:
    """The server's `--source` for the demo's (`bundled-mocap` is the bundled recording)."""
    from teleop_server.sources import DEFAULT_BVH_PATH

    return str(DEFAULT_BVH_PATH) if source == BUNDLED_MOCAP else source


class DemoConfig(BaseModel):
    """Everything a demo run needs: the `teleop-demo` flags and its `--config` file."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    robot: RobotName = Field(
        default=DEFAULT_ROBOT,
        description="comau: teleop-server and c5g-client; nao: teleop-server --robot nao and "
        "nao-client",
    )
    source: str = Field(
        default="synthetic",
        min_length=1,
        description="skeleton source: synthetic, FILE.jsonl, FILE.bvh, bundled-mocap (the "
        "bundled motion capture), camera, camera:N, a video file or a folder of images",
    )
    noise_mm: Annotated[float, Flag(metavar="SIGMA")] = Field(
        default=0.0, ge=0.0, description="the synthetic operator's sensor noise"
    )
    thesis: bool = Field(
        default=False,
        description="the thesis's settings: --filter moving-average on the server, "
        "--feedforward none on the client",
    )
    mode: Literal["joints", "ik"] = Field(default="joints", description="packet mode")
    filter: Literal["moving-average", "one-euro", "none"] | None = Field(
        default=None, description="the server's filter (default: the server's own)"
    )
    wrist: Literal["continuous", "thesis"] | None = Field(
        default=None, description="the server's wrist, joints mode (default: the server's own)"
    )
    mirror: bool = Field(default=False, description="the robot as the operator's mirror image")
    duration_s: Annotated[float, Flag(name="--duration", metavar="S")] = Field(
        default=DEFAULT_DURATION_S, gt=0.0, description="client run time in seconds"
    )
    out: Annotated[Path | None, Flag(metavar="DIR")] = Field(
        default=None, description="output folder (default: runs/<timestamp>)"
    )
    interpolator: Literal["ruckig", "pid", "stop-and-go"] = Field(
        default="ruckig", description="client interpolator"
    )
    realtime: Annotated[bool, Flag(negatable=True)] = Field(
        default=True,
        description="the client's real-time set-up (degrades without privileges)",
    )
    scene: Annotated[Path | None, Flag(metavar="FILE")] = Field(
        default=None, description="run c5g-collision with this scene against the client (off)"
    )
    plots: Annotated[bool, Flag(name="--no-plots")] = Field(
        default=True, description="skip the PNG plots"
    )
    video: Annotated[bool, Flag(name="--no-video")] = Field(
        default=True, description=f"skip the video ({VIDEO}, the first {VIDEO_S:g} s)"
    )
    progress: Annotated[bool | None, Flag(negatable=True)] = Field(
        default=None, description="progress bar on stderr (default: when stderr is a terminal)"
    )

    @model_validator(mode="after")
    def _files_exist(self) -> DemoConfig:
        from teleop_server.sources import SYNTHETIC_SPEC

        source = self.source
        if is_media_source(source):
            if not is_camera(source) and not Path(source).exists():
                raise ValueError(f"--source {source}: no such file or folder")
        elif source != SYNTHETIC_SPEC and not Path(source_spec(source)).is_file():
            raise ValueError(f"--source {source}: no such file")
        if self.scene is not None and not self.scene.is_file():
            raise ValueError(f"--scene {self.scene}: no such file")
        return self

    @model_validator(mode="after")
    def _applies_to_the_robot(self) -> DemoConfig:
        robot = DEMO_ROBOTS[self.robot]
        if self.mode not in robot.modes:
            raise ValueError(f"--robot {self.robot} streams {robot.streams}: --mode does not apply")
        if self.scene is not None and not robot.scene:
            raise ValueError(
                f"--scene watches the Comau: it does not apply to --robot {self.robot}"
            )
        if self.thesis and self.filter is not None:
            raise ValueError("--thesis sets the filter (the moving average): drop --filter")
        if self.wrist is not None and (self.mode != "joints" or not robot.wrist):
            raise ValueError("--wrist is the Comau's joints mode's: it does not apply here")
        return self


def demo_config(given: DemoConfig | argparse.Namespace) -> DemoConfig:
    """The configuration of `given`: itself, or of the flags a parsed command line holds (the
    demo's parser leaves only the flags given: the others take the model's defaults)."""
    if isinstance(given, DemoConfig):
        return given
    return DemoConfig.model_validate(vars(given))
