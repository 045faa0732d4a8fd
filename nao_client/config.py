"""The NAO client's configuration: the LPC's link and loop options (`LoopClientConfig`) at NAO's
own period, the NAO profile and the walk's timeout.

NAO's joint controller (its DCM) runs every 10 ms, its motion module every 20 ms: those are the
periods offered, 10 ms by default. At one packet a tick (`nao_client.cli`) the link drains 100
packets a second, three times a 30 Hz skeleton stream and its walk packets.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, ClassVar

from pydantic import Field

from lpc.config import LoopClientConfig
from teleop_cli.flags import Flag

DEFAULT_WALK_TIMEOUT_S = 2.5
"""No `w` packet for this long stops the walk: the server repeats it at least once a second."""
ALLOWED_PERIODS_MS = (10.0, 20.0)
"""NAO's DCM cycle and its motion cycle."""


class NaoClientConfig(LoopClientConfig):
    """Validated configuration of one `nao-client` run."""

    allowed_periods_ms: ClassVar[tuple[float, ...]] = ALLOWED_PERIODS_MS
    periods_of: ClassVar[str] = "of NAO's"

    period_ms: Annotated[float, Flag(choices=ALLOWED_PERIODS_MS, metavar="{10,20}")] = Field(
        default=10.0, description="loop period"
    )
    profile_path: Annotated[Path | None, Flag(name="--profile", metavar="FILE")] = Field(
        default=None, description="NAO profile JSON (default: the bundled NAO)"
    )
    walk_timeout_s: Annotated[float, Flag(metavar="S")] = Field(
        default=DEFAULT_WALK_TIMEOUT_S,
        gt=0.0,
        le=60.0,
        description="stop walking after this long without a walk packet",
    )
