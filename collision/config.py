"""`c5g-collision`'s configuration: one frozen pydantic model, its command line and the keys of
its ``--config`` TOML file (flags generated from the fields by `teleop_cli`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from collision.law import DEFAULT_RISE_PCT_PER_S
from collision.scene import BUNDLED_SCENE
from teleop_cli.flags import Flag
from teleop_cli.values import host_and_port


class MonitorConfig(BaseModel):
    """Validated configuration of one monitor run."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    scene_path: Annotated[Path, Flag(name="--scene", metavar="FILE")] = Field(
        default=BUNDLED_SCENE, description="scene JSON (default: the bundled table and pillar)"
    )
    client: Annotated[str, Flag(metavar="HOST:PORT")] = Field(
        description="the client's state stream (c5g-client --state-port)"
    )
    d_min_m: float = Field(default=0.05, ge=0.0, description="stop distance")
    d_max_m: float = Field(default=0.30, gt=0.0, description="slow-down distance")
    rate_hz: float = Field(default=50.0, gt=0.0, le=1000.0, description="monitor cycles per second")
    state_rate_hz: float = Field(
        default=100.0,
        gt=0.0,
        le=10000.0,
        description="the client's --state-rate-hz, for the look-ahead",
    )
    rise_pct_per_s: float = Field(
        default=DEFAULT_RISE_PCT_PER_S,
        gt=0.0,
        description="how fast the override rises back when moving away",
    )
    profile_path: Annotated[Path | None, Flag(name="--profile", metavar="FILE")] = Field(
        default=None, description="the client's robot profile JSON (default: the Smart5 SiX)"
    )
    report_path: Annotated[Path | None, Flag(name="--report", metavar="FILE")] = Field(
        default=None, description="write the JSON summary here"
    )
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="stop after this many seconds (when the stream ends)"
    )
    connect_timeout_s: float = Field(
        default=10.0, ge=0.0, description="keep trying to connect this long"
    )
    status: Annotated[bool | None, Flag(negatable=True)] = Field(
        default=None, description="live line (default: on when stderr is a terminal)"
    )

    @field_validator("client")
    @classmethod
    def _an_address(cls, value: str) -> str:
        host_and_port(value)
        return value

    @model_validator(mode="after")
    def _d_min_below_d_max(self) -> MonitorConfig:
        if self.d_min_m >= self.d_max_m:
            raise ValueError(
                f"--d-min-m {self.d_min_m:g} m must be below --d-max-m {self.d_max_m:g} m"
            )
        return self

    @property
    def host(self) -> str:
        """The client's host (of ``--client``)."""
        return host_and_port(self.client)[0]

    @property
    def port(self) -> int:
        """The client's state port (of ``--client``)."""
        return host_and_port(self.client)[1]
