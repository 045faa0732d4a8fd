"""`teleop-view`'s configuration: one frozen pydantic model, its command line and the keys of its
``--config`` TOML file (flags generated from the fields by `teleop_cli`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from kits import DEFAULT_ROBOT, RobotName
from teleop_cli.flags import Flag
from teleop_cli.values import host_and_port

MIN_RATE_HZ = 1.0
MAX_RATE_HZ = 60.0
"""The browser draws at most ~60 frames/s: updating faster only costs."""
DEFAULT_PAGE_PORT = 8080


class ViewConfig(BaseModel):
    """Everything one live view needs."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    client: Annotated[str, Flag(metavar="HOST:PORT")] = Field(
        description="the client's state stream (c5g-client or nao-client --state-port)"
    )
    robot: RobotName = Field(
        default=DEFAULT_ROBOT, description="the robot of the state stream (its URDF and joints)"
    )
    server: Annotated[str | None, Flag(metavar="HOST:PORT")] = Field(
        default=None, description="the server's packet stream: show the operator's target"
    )
    frames: Annotated[Path | None, Flag(metavar="FILE")] = Field(
        default=None,
        description="the server's frame log (--frame-log): show the operator's skeleton",
    )
    preview: Annotated[Path | None, Flag(metavar="FILE.jpg")] = Field(
        default=None,
        description="the server's preview image (--preview): show the camera's view with its "
        "landmarks",
    )
    host: str = Field(default="127.0.0.1", min_length=1, description="address of the page")
    port: int = Field(
        default=DEFAULT_PAGE_PORT, ge=0, le=65535, description="port of the page, 0 = any"
    )
    rate_hz: float = Field(
        default=30.0, ge=MIN_RATE_HZ, le=MAX_RATE_HZ, description="scene updates per second"
    )
    arm: Literal["left", "right"] = Field(default="left", description="the operator's driving arm")
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="stop after S seconds (never)"
    )

    @field_validator("client", "server")
    @classmethod
    def _addresses(cls, value: str | None) -> str | None:
        if value is not None:
            host_and_port(value)
        return value
