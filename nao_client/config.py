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
DEFAULT_NAO_SPIN_US = 600.0
"""The NAO's spin before each release. The loop's dry tick (`lpc.warm`) runs at the start of the
spin and the NAO's takes longer than the Comau's: after 10 ms asleep its caches are colder,
and the constant-speed step alone (many small numpy operations) took 111 us median cold
against 39 us for the whole pass warm; the whole pass 137 us median, 191 us p99, more with a
packet's arm stage. With the Comau's 200 us the spin was over before the dry tick was, and the
median wake-up latency was 128 us; with 400 us 4.6 us (p99 112 us), with 600 us 2.5 us (p99
5.5 us), with 1000 us no better (nao-client on synthetic packets, 8 s each, one after the
other). 600 us is 6 % of a core at 10 ms."""


class NaoClientConfig(LoopClientConfig):
    """Validated configuration of one `nao-client` run."""

    allowed_periods_ms: ClassVar[tuple[float, ...]] = ALLOWED_PERIODS_MS
    periods_of: ClassVar[str] = "of NAO's"

    period_ms: Annotated[float, Flag(choices=ALLOWED_PERIODS_MS, metavar="{10,20}")] = Field(
        default=10.0, description="loop period"
    )
    spin_us: Annotated[float, Flag(metavar="US")] = Field(
        default=DEFAULT_NAO_SPIN_US,
        ge=0.0,
        description="spin this long before each release instead of sleeping",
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
