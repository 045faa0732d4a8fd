"""The Comau client's configuration (pydantic): what the `c5g-client` flags and its `--config`
TOML file set, validated once (the flags are generated from the fields: `teleop_cli`). The loop's
own options, every robot's, are `lpc.config.LoopClientConfig`'s; this adds the C5G's periods, the
modality, the interpolator, its feed-forward and the robot profile.
"""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Annotated, ClassVar

from pydantic import Field, model_validator

from c5g_client.feedforward import DEFAULT_LEAD as FF_DEFAULT_LEAD
from c5g_client.feedforward import DEFAULT_OVERSHOOT_DEG as FF_DEFAULT_OVERSHOOT_DEG
from c5g_client.feedforward import DEFAULT_WINDOW as FF_DEFAULT_WINDOW
from c5g_client.feedforward import FeedForwardName
from c5g_client.interpolators.protocol import InterpolatorName
from lpc.config import LoopClientConfig
from teleop_cli.flags import Flag

# The periods the C5G Open (eORL) allows for the external PC callback, in milliseconds.
ALLOWED_PERIODS_MS = (0.4, 2.0, 4.0, 8.0, 16.0)


class ModalityName(enum.StrEnum):
    """The `--modality` choice: the C5G position modality entered from LISTEN at start."""

    ABSOLUTE = "absolute"
    RELATIVE = "relative"
    ADDITIVE = "additive"


class ClientConfig(LoopClientConfig):
    """Validated configuration of one `c5g-client` run: the loop's options at the periods the
    C5G allows, the modality, the interpolator and the robot profile."""

    allowed_periods_ms: ClassVar[tuple[float, ...]] = ALLOWED_PERIODS_MS
    periods_of: ClassVar[str] = "the C5G allows"

    period_ms: Annotated[float, Flag(choices=ALLOWED_PERIODS_MS, metavar="{0.4,2,4,8,16}")] = Field(
        default=2.0, description="loop period"
    )
    modality: ModalityName = Field(
        default=ModalityName.ABSOLUTE, description="position modality entered from LISTEN at start"
    )
    interpolator: InterpolatorName = Field(
        default=InterpolatorName.RUCKIG, description="online interpolator"
    )
    feedforward: FeedForwardName = Field(
        default="auto",
        description="velocity: give Ruckig each target's velocity, estimated from the packet "
        "stream, so that it follows a moving target (c5g_client.feedforward); auto: velocity "
        "with --interpolator ruckig, none with the others; none: the thesis's behaviour",
    )
    feedforward_window: Annotated[int, Flag(metavar="N")] = Field(
        default=FF_DEFAULT_WINDOW,
        ge=1,
        le=1000,
        description="packet intervals the velocity estimate spans",
    )
    feedforward_lead: Annotated[float, Flag(metavar="INTERVALS")] = Field(
        default=FF_DEFAULT_LEAD,
        ge=0.0,
        le=1000.0,
        description="aim this many packet intervals ahead along the velocity",
    )
    feedforward_overshoot_deg: Annotated[float, Flag(metavar="DEG")] = Field(
        default=FF_DEFAULT_OVERSHOOT_DEG,
        gt=0.0,
        le=360.0,
        description="cap the velocity so that a target that stops is overshot by at most this",
    )
    profile_path: Annotated[Path | None, Flag(name="--profile", metavar="FILE")] = Field(
        default=None, description="robot profile JSON (default: the bundled Smart5 SiX)"
    )

    @model_validator(mode="after")
    def _feedforward_needs_ruckig(self) -> ClientConfig:
        if self.feedforward == "velocity" and self.interpolator is not InterpolatorName.RUCKIG:
            raise ValueError(
                f"--feedforward {self.feedforward} needs --interpolator ruckig "
                f"(not {self.interpolator.value})"
            )
        return self
